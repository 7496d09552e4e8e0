/* tests/test_binary64.c - model/binary64.c, the parser's integer IEEE binary64
 * arithmetic, against the host's hardware doubles (x86-64 SSE2 / AArch64:
 * IEEE 754 binary64, round to nearest even, subnormals; built with
 * -ffp-contract=off, so a*b+c is two roundings as in the emulation).
 * Every result must be the same bit pattern: random operands from every
 * binade including subnormals and zeros, the edge cases worked by hand
 * (ties, carry into the next binade, overflow, total cancellation), and the
 * decimal steps the parser takes. */
#include <stdint.h>
#include <stdio.h>
#include "model/binary64.h"
#include "tests/harness.h"

static uint64_t rng = 0x2545F4914F6CDD1Dull;
static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

/* a finite double, exponents spread over the whole range, often subnormal or zero */
static double any_finite(void)
{
    uint64_t u = next();
    switch (next() % 8) {
    case 0: u &= 0x800FFFFFFFFFFFFFull; break;                          /* subnormal or zero */
    case 1: u = (u & 0x800FFFFFFFFFFFFFull) | (1ull << 52); break;      /* smallest binade */
    case 2: u &= 0x80000000000000FFull; u |= 0x3FF0000000000000ull; break; /* near 1, short mantissa */
    case 3: u = (u & 0x8FFFFFFFFFFFFFFFull) | 0x3000000000000000ull; break; /* near 1 */
    case 4: u &= ~0x0000000000FFFFFFull; break;                         /* short mantissa: exact products */
    default: break;
    }
    if ((u & B64_INF) == B64_INF) u &= ~0x4000000000000000ull;          /* keep it finite */
    if (next() % 32 == 0) u &= B64_SIGN;                                /* +-0 */
    return b64_double(u);
}

static int same_bits(double hw, b64_t sw) { return b64_bits(hw) == sw; }

TEST(mul_div_add_match_hardware_on_random_operands)
{
    int bad = 0;
    for (int i = 0; i < 300000; i++) {
        double a = any_finite(), b = any_finite();
        /* nearby exponents too, where add and sub cancel */
        if (i & 1) b = b64_double((b64_bits(b) & 0x800FFFFFFFFFFFFFull) | (b64_bits(a) & 0x7FF0000000000000ull));
        b64_t ua = b64_bits(a), ub = b64_bits(b);
        volatile double p = a * b, s = a + b, d = a - b;
        if (!same_bits(p, b64_mul(ua, ub)) && bad++ < 5) CHECK(0, "%a * %a = %a, got %a", a, b, p, b64_double(b64_mul(ua, ub)));
        if (!same_bits(s, b64_add(ua, ub)) && bad++ < 5) CHECK(0, "%a + %a = %a, got %a", a, b, s, b64_double(b64_add(ua, ub)));
        if (!same_bits(d, b64_sub(ua, ub)) && bad++ < 5) CHECK(0, "%a - %a = %a, got %a", a, b, d, b64_double(b64_sub(ua, ub)));
        if (b != 0) {
            volatile double q = a / b;
            if (!same_bits(q, b64_div(ua, ub)) && bad++ < 5) CHECK(0, "%a / %a = %a, got %a", a, b, q, b64_double(b64_div(ua, ub)));
        }
        int lt = a < b;
        if (lt != b64_lt(ua, ub) && bad++ < 5) CHECK(0, "%a < %a is %d", a, b, lt);
    }
    CHECK(bad == 0, "%d mismatches", bad);
}

TEST(hand_worked_edges)
{
    /* 1 + 2^-53 is a tie between 1 and 1 + 2^-52: even wins (1); 1 + 3 * 2^-53 rounds up to 1 + 2^-51 */
    CHECK(b64_add(b64_bits(1.0), b64_bits(0x1p-53)) == b64_bits(1.0));
    CHECK(b64_add(b64_bits(1.0), b64_bits(0x3p-53)) == b64_bits(1.0 + 0x1p-51));
    /* just above a tie rounds up: 1 + 2^-53 + 2^-105 (sticky bit only) */
    CHECK(b64_add(b64_add(b64_bits(1.0), b64_bits(0x1p-105)), b64_bits(0x1p-53)) == b64_bits(1.0));
    CHECK(b64_add(b64_bits(1.0), b64_add(b64_bits(0x1p-53), b64_bits(0x1p-105))) == b64_bits(1.0 + 0x1p-52));
    /* a product just above a tie: (1 + 2^-27 + 2^-51)(1 + 2^-26) = 1 + 2^-26 + 2^-27 + 2^-51
     * + 2^-53 (half an ulp, the last kept bit even) + 2^-77: the bits beyond the
     * leading 64 of the 128-bit product decide that it rounds up */
    CHECK(b64_mul(b64_bits(1.0 + 0x1p-27 + 0x1p-51), b64_bits(1.0 + 0x1p-26)) == b64_bits(1.0 + 0x1p-26 + 0x1p-27 + 0x1p-51 + 0x1p-52));
    CHECK(b64_mul(b64_bits(1.0 + 0x1p-27), b64_bits(1.0 + 0x1p-26)) == b64_bits(1.0 + 0x1p-26 + 0x1p-27)); /* the tie itself: even */
    /* carry into the next binade: (2 - 2^-52) + 2^-52 = 2 */
    CHECK(b64_add(b64_bits(2.0 - 0x1p-52), b64_bits(0x1p-52)) == b64_bits(2.0));
    /* x - x = +0; -0 + -0 = -0; subnormal results */
    CHECK(b64_sub(b64_bits(3.25), b64_bits(3.25)) == 0);
    CHECK(b64_add(B64_SIGN, B64_SIGN) == B64_SIGN);
    CHECK(b64_mul(b64_bits(0x1p-1000), b64_bits(0x1p-60)) == b64_bits(0x1p-1060));
    CHECK(b64_mul(b64_bits(0x1p-1000), b64_bits(0x1p-80)) == 0);          /* 2^-1080: below half the least subnormal */
    /* half the least subnormal 2^-1074 is a tie to even (0); 0.75 of it rounds to it; 1.5 of it ties to 2 */
    CHECK(b64_mul(b64_bits(0x1p-1000), b64_bits(0x1p-75)) == 0);
    CHECK(b64_mul(b64_bits(0x1p-1000), b64_bits(0x3p-76)) == 1);
    CHECK(b64_mul(b64_bits(0x1p-1000), b64_bits(0x3p-75)) == 2);
    /* overflow to infinity, and an infinity through further multiplies */
    CHECK(b64_mul(b64_bits(0x1p1000), b64_bits(0x1p30)) == B64_INF);
    CHECK(b64_mul(B64_INF, b64_pow10(22)) == B64_INF);
    CHECK(b64_mul(b64_neg(b64_bits(0x1p1000)), b64_bits(0x1p30)) == (B64_SIGN | B64_INF));
    /* exact conversions and powers */
    CHECK(b64_from_u64(0) == 0 && b64_from_u64(1) == b64_bits(1.0));
    CHECK(b64_from_u64(UINT64_MAX) == b64_bits(0x1p64));                  /* rounds up */
    CHECK(b64_from_u64((1ull << 53) + 1) == b64_bits(0x1p53));            /* tie to even */
    CHECK(b64_from_u64((1ull << 53) + 3) == b64_bits(0x1p53 + 4));        /* tie to even, up */
    for (int k = 0; k <= 22; k++) {
        double p = 1;
        for (int i = 0; i < k; i++) p *= 10;  /* exact: 10^k < 2^53 * 2^k */
        CHECK(b64_pow10(k) == b64_bits(p), "10^%d", k);
    }
    /* whole numbers as (double)(int64_t)x == x */
    CHECK(b64_is_int64(b64_bits(0.0)) && b64_is_int64(B64_SIGN) && b64_is_int64(b64_bits(14.0)));
    CHECK(b64_is_int64(b64_bits(-0x1p63)) && !b64_is_int64(b64_bits(0x1p63)));
    CHECK(b64_is_int64(b64_bits(0x1p62 + 0x1p10)) && !b64_is_int64(b64_bits(7.5)));
    CHECK(!b64_is_int64(b64_bits(0.5)) && !b64_is_int64(b64_bits(1.0 + 0x1p-52)) && !b64_is_int64(1));
    CHECK(b64_to_int(b64_bits(1000000.0)) == 1000000 && b64_to_int(b64_bits(-7.9)) == -7 && b64_to_int(b64_bits(0.9)) == 0);
}

/* the parser's decimal steps: mantissa * 10^k, mantissa / 10^k, 10^22 chains */
TEST(decimal_scaling_matches_hardware)
{
    static const double P10[23] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11,
                                   1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    int bad = 0;
    for (int i = 0; i < 100000; i++) {
        uint64_t mant = next() >> (next() % 64);
        int k = (int)(next() % 23), chain = (int)(next() % 15);
        volatile double v = (double)mant;
        b64_t w = b64_from_u64(mant);
        if (!same_bits(v, w) && bad++ < 5) CHECK(0, "(double)%llu", (unsigned long long)mant);
        int up = (int)(next() & 1);
        for (int c = 0; c < chain; c++) {
            v = up ? v * 1e22 : v / 1e22;
            w = up ? b64_mul(w, b64_pow10(22)) : b64_div(w, b64_pow10(22));
        }
        v = up ? v * P10[k] : v / P10[k];
        w = up ? b64_mul(w, b64_pow10(k)) : b64_div(w, b64_pow10(k));
        if (!same_bits(v, w) && bad++ < 5) CHECK(0, "%llu %s 10^(22*%d+%d) = %a, got %a", (unsigned long long)mant,
                                                 up ? "*" : "/", chain, k, v, b64_double(w));
    }
    CHECK(bad == 0, "%d mismatches", bad);
}

int main(void)
{
    RUN(mul_div_add_match_hardware_on_random_operands);
    RUN(hand_worked_edges);
    RUN(decimal_scaling_matches_hardware);
    TEST_MAIN_END();
}
