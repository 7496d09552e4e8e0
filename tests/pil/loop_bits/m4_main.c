/* tests/pil/loop_bits/m4_main.c - stream.c on the Cortex-M4 in QEMU: the same
 * lines as host_main.c, on semihosting (airframe texts embedded by the script). */
#include <stdint.h>
#include <string.h>
#include "tests/pil/loop_bits/stream.h"
#include "loop_bits_airframes.h"   /* generated: AF_QUAD_X, AF_OCTO_X */
void sh_puts(const char *s);

static void put_line(const char *name, uint32_t rate, uint32_t h, int state)
{
    char b[96];
    int n = 0;
    while (*name && n < 40) b[n++] = *name++;
    b[n++] = ' ';
    char t[12];
    int k = 0;
    do { t[k++] = (char)('0' + rate % 10); rate /= 10; } while (rate);
    while (k) b[n++] = t[--k];
    b[n++] = ' ';
    for (int i = 7; i >= 0; i--) b[n++] = "0123456789abcdef"[(h >> (4 * i)) & 0xFu];
    b[n++] = ' ';
    b[n++] = (char)('0' + (state >= 0 && state < 10 ? state : 9));
    b[n++] = '\n';
    b[n] = 0;
    sh_puts(b);
}

int main(void)
{
    static const char *const texts[] = {AF_QUAD_X, AF_OCTO_X};
    static const float rates[] = {1000.0f, 8000.0f};
    static loop_t lp;
    static airframe_t af;
    for (int a = 0; a < 2; a++) {
        af_error_t err;
        if (airframe_parse(texts[a], strlen(texts[a]), &af, &err)) { sh_puts("refused\n"); continue; }
        for (int r = 0; r < 2; r++) {
            int state = -1;
            uint32_t h = loop_bits_run(&lp, &af, rates[r], (int)(LOOP_BITS_SECONDS * rates[r]), &state);
            put_line(af.name, (uint32_t)rates[r], h, state);
        }
    }
    sh_puts("done\n");
    return 0;
}
