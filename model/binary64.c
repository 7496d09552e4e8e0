/* model/binary64.c - IEEE 754 binary64 on integers (see binary64.h; IEEE 754-2008 sections
 * 3.4 binary interchange format, 4.3.1 roundTiesToEven, 5.4.1 arithmetic).
 *
 * A finite value is unpacked to m * 2^e with m's top bit at bit 63 (zero: m = 0);
 * each operation makes the exact result, or its leading 64 bits plus a sticky
 * flag for the bits below, and round_pack rounds that once. */
#include "model/binary64.h"

#define FRAC_MASK 0x000FFFFFFFFFFFFFull
#define ZERO_EXP (-4000)  /* a zero's exponent: below every nonzero operand */

typedef struct {
    uint64_t m;  /* significand, top bit at 63 (0 for a zero) */
    int e;       /* value = m * 2^e */
} unpacked_t;

static unpacked_t unpack(b64_t x)
{
    unpacked_t u = {x & FRAC_MASK, -1074};
    int biased = (int)((x >> 52) & 0x7FF);
    if (biased) { u.m |= 1ull << 52; u.e = biased - 1075; }
    if (!u.m) { u.e = ZERO_EXP; return u; }
    int lz = __builtin_clzll(u.m);
    u.m <<= lz;
    u.e -= lz;
    return u;
}

/* sign | round(m * 2^e + (sticky ? a little : 0)), ties to even */
static b64_t round_pack(b64_t sign, uint64_t m, int e, int sticky)
{
    if (!m) return sign;
    int lz = __builtin_clzll(m);
    m <<= lz;
    e -= lz;
    int biased = e + 63 + 1023;  /* exponent field if m's top bit is the hidden bit */
    if (biased >= 0x7FF) return sign | B64_INF;
    if (biased < 1) {            /* subnormal: fewer bits; the hidden position is exponent 1 */
        int shift = 1 - biased;
        if (shift > 63) { sticky |= m != 0; m = 0; }
        else { sticky |= (m & ((1ull << shift) - 1)) != 0; m >>= shift; }
        biased = 1;
    }
    uint64_t q = m >> 11, rest = m & 0x7FF;
    if (rest > 0x400 || (rest == 0x400 && (sticky || (q & 1)))) q++;
    /* q's hidden bit (2^52) adds one to the field; a carry to 2^53 adds two = next binade or infinity */
    return sign | (((uint64_t)(biased - 1) << 52) + q);
}

b64_t b64_from_u64(uint64_t n) { return round_pack(0, n, 0, 0); }

b64_t b64_pow10(int k)
{
    uint64_t five_k = 1;  /* 5^22 < 2^53: exact */
    for (int i = 0; i < k; i++) five_k *= 5;
    return round_pack(0, five_k, k, 0);
}

b64_t b64_mul(b64_t a, b64_t b)
{
    unpacked_t x = unpack(a), y = unpack(b);
    /* 64 x 64 -> 128 bits from four 32 x 32 products */
    uint64_t x0 = (uint32_t)x.m, x1 = x.m >> 32, y0 = (uint32_t)y.m, y1 = y.m >> 32;
    uint64_t p00 = x0 * y0, p01 = x0 * y1, p10 = x1 * y0, p11 = x1 * y1;
    uint64_t mid = (p00 >> 32) + (uint32_t)p01 + (uint32_t)p10;
    uint64_t hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
    uint64_t lo = (mid << 32) | (uint32_t)p00;
    return round_pack((a ^ b) & B64_SIGN, hi, x.e + y.e + 64, lo != 0);
}

b64_t b64_div(b64_t a, b64_t b)
{
    unpacked_t x = unpack(a), y = unpack(b);
    /* 53-bit significands (the low 11 bits are zero); the quotient x/y is in
     * (1/2, 2): 64 bits of it, one per step of long division, and the rest */
    uint64_t r = x.m >> 11, d = y.m >> 11, q = 0;
    for (int i = 0; i < 64; i++) {
        q <<= 1;
        if (r >= d) { r -= d; q |= 1; }
        r <<= 1;
    }
    return round_pack((a ^ b) & B64_SIGN, q, x.e - y.e - 63, r != 0);
}

b64_t b64_add(b64_t a, b64_t b)
{
    unpacked_t x = unpack(a), y = unpack(b);
    b64_t sx = a & B64_SIGN, sy = b & B64_SIGN;
    if (x.e < y.e || (x.e == y.e && x.m < y.m)) {  /* |a| >= |b| from here */
        unpacked_t t = x; x = y; y = t;
        b64_t s = sx; sx = sy; sy = s;
    }
    /* two bits of headroom for the carry; a significand's low 11 bits are
     * zero, so 9 guard bits stay below it and the bits shifted out of the
     * smaller one are jammed into bit 0 (enough for one correct rounding) */
    uint64_t mx = x.m >> 2, my = y.m >> 2;
    int d = x.e - y.e;
    if (d > 63) my = my != 0;
    else if (d) my = (my >> d) | ((my & ((1ull << d) - 1)) != 0);
    if (sx == sy) return round_pack(sx, mx + my, x.e + 2, 0);
    uint64_t m = mx - my;
    return m ? round_pack(sx, m, x.e + 2, 0) : 0;  /* x - x = +0 */
}

/* a key that orders like the value: -0 and +0 are both 0 */
static int64_t order_key(b64_t a)
{
    int64_t mag = (int64_t)(a & ~B64_SIGN);
    return (a & B64_SIGN) ? -mag : mag;
}

int b64_lt(b64_t a, b64_t b) { return order_key(a) < order_key(b); }

int b64_is_int64(b64_t a)
{
    int biased = (int)((a >> 52) & 0x7FF);
    if (b64_is_zero(a)) return 1;
    if (biased < 1023) return 0;                     /* 0 < |a| < 1 */
    if (biased >= 1023 + 63) return a == (B64_SIGN | ((uint64_t)(1023 + 63) << 52)); /* only -2^63 */
    int frac_bits = 1075 - biased;                   /* bits below the binary point */
    return frac_bits <= 0 || (a & ((1ull << frac_bits) - 1)) == 0;
}

int b64_to_int(b64_t a)
{
    int biased = (int)((a >> 52) & 0x7FF);
    if (biased < 1023) return 0;
    uint64_t m = (a & FRAC_MASK) | (1ull << 52);
    int v = (int)(m >> (1075 - biased));
    return (a & B64_SIGN) ? -v : v;
}
