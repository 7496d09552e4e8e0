/* tests/pil/loop_bits/host_main.c - stream.c on the host: one line per
 * airframe file and rate, "NAME RATE HASH STATE". */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "tests/pil/loop_bits/stream.h"

int main(int argc, char **argv)
{
    static const float rates[] = {1000.0f, 8000.0f};
    static loop_t lp;
    for (int a = 1; a < argc; a++) {
        FILE *f = fopen(argv[a], "rb");
        if (!f) { fprintf(stderr, "cannot open %s\n", argv[a]); return 1; }
        static char text[8192];
        size_t len = fread(text, 1, sizeof text - 1, f);
        fclose(f);
        text[len] = 0;
        static airframe_t af;
        af_error_t err;
        if (airframe_parse(text, len, &af, &err)) { fprintf(stderr, "%s refused\n", argv[a]); return 1; }
        for (int r = 0; r < 2; r++) {
            int state = -1;
            uint32_t h = loop_bits_run(&lp, &af, rates[r], (int)(LOOP_BITS_SECONDS * rates[r]), &state);
            printf("%s %d %08x %d\n", af.name, (int)rates[r], (unsigned)h, state);
        }
    }
    return 0;
}
