/* tests/fuzz/driver.c - a small deterministic mutation fuzzer for the suite.
 *
 * Every fuzz target defines LLVMFuzzerTestOneInput() as libFuzzer expects, so
 * `make fuzz` can run it under clang's libFuzzer for long campaigns. In
 * `make test` the same target is linked with this driver instead: it reads the
 * seed files named on the command line, applies FUZZ_ITERS (default 20000)
 * seeded mutations (bit flips, byte edits, inserts, deletes, splices, runs of
 * interesting bytes) and calls the target under ASan/UBSan. A crash aborts the
 * program, so the result line below is only printed when every input was
 * handled. The generator is a fixed xorshift: the run is reproducible. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_MAX_INPUT 8192
#define FUZZ_MAX_SEEDS 64

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static uint32_t rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (uint32_t)(rng_state >> 16);
}

static uint8_t seeds[FUZZ_MAX_SEEDS][FUZZ_MAX_INPUT];
static size_t seed_len[FUZZ_MAX_SEEDS];
static int n_seeds;

static size_t mutate(uint8_t *buf, size_t len)
{
    static const uint8_t interesting[] = {0, 1, 0x7f, 0x80, 0xff, '\n', ' ', '#', '-', '.',
                                          'e', '9', '0', '\t', '\r', 0xfe};
    int n_edits = 1 + (int)(rnd() % 4);
    for (int e = 0; e < n_edits; e++) {
        uint32_t op = rnd() % 7;
        size_t pos = len ? rnd() % len : 0;
        switch (op) {
        case 0: /* flip a bit */
            if (len) buf[pos] ^= (uint8_t)(1u << (rnd() % 8));
            break;
        case 1: /* random byte */
            if (len) buf[pos] = (uint8_t)rnd();
            break;
        case 2: /* interesting byte */
            if (len) buf[pos] = interesting[rnd() % sizeof interesting];
            break;
        case 3: /* insert a byte */
            if (len < FUZZ_MAX_INPUT) {
                memmove(buf + pos + 1, buf + pos, len - pos);
                buf[pos] = (rnd() & 1) ? (uint8_t)rnd() : interesting[rnd() % sizeof interesting];
                len++;
            }
            break;
        case 4: /* delete a run */
            if (len) {
                size_t n = 1 + rnd() % 8;
                if (n > len - pos) n = len - pos;
                memmove(buf + pos, buf + pos + n, len - pos - n);
                len -= n;
            }
            break;
        case 5: /* duplicate a run */
            if (len) {
                size_t n = 1 + rnd() % 16;
                if (n > len - pos) n = len - pos;
                if (len + n <= FUZZ_MAX_INPUT) {
                    memmove(buf + pos + n, buf + pos, len - pos);
                    len += n;
                }
            }
            break;
        case 6: /* splice in a piece of another seed */
            if (n_seeds) {
                int s = (int)(rnd() % (uint32_t)n_seeds);
                if (seed_len[s]) {
                    size_t from = rnd() % seed_len[s];
                    size_t n = 1 + rnd() % 32;
                    if (n > seed_len[s] - from) n = seed_len[s] - from;
                    if (n > len - pos) n = len - pos;
                    memcpy(buf + pos, seeds[s] + from, n);
                }
            }
            break;
        }
    }
    return len;
}

int main(int argc, char **argv)
{
    long iters = 20000;
    const char *env = getenv("FUZZ_ITERS");
    if (env) iters = strtol(env, NULL, 10);
    for (int i = 1; i < argc && n_seeds < FUZZ_MAX_SEEDS; i++) {
        FILE *f = fopen(argv[i], "rb");
        if (!f) continue;
        seed_len[n_seeds] = fread(seeds[n_seeds], 1, FUZZ_MAX_INPUT, f);
        fclose(f);
        n_seeds++;
    }
    static uint8_t buf[FUZZ_MAX_INPUT];
    long ran = 0;
    /* every seed as it is, then the empty input, then mutations */
    for (int s = 0; s < n_seeds; s++, ran++) {
        memcpy(buf, seeds[s], seed_len[s]);
        LLVMFuzzerTestOneInput(buf, seed_len[s]);
    }
    LLVMFuzzerTestOneInput(buf, 0);
    ran++;
    for (long i = 0; i < iters; i++, ran++) {
        size_t len = 0;
        if (n_seeds) {
            int s = (int)(rnd() % (uint32_t)n_seeds);
            len = seed_len[s];
            memcpy(buf, seeds[s], len);
        } else {
            len = rnd() % 64;
            for (size_t k = 0; k < len; k++) buf[k] = (uint8_t)rnd();
        }
        len = mutate(buf, len);
        LLVMFuzzerTestOneInput(buf, len);
    }
    printf("fuzz: %ld inputs, %d seeds, no crash\n", ran, n_seeds);
    printf("1 passed, 0 failed\n");
    return 0;
}
