/* model/binary64.c - IEEE 754 binary64 on integers (see binary64.h; IEEE 754-2008 sections
 * 3.4 binary interchange format, 4.3.1 roundTiesToEven, 5.4.1 arithmetic).
 *
 * A finite value is unpacked to m * 2^e with m's top bit at bit 63 (zero: m = 0);
 * each operation makes the exact result, or its leading bits with the bits
 * below them ORed into bit 0 (a "sticky" bit), and round_pack rounds that once. */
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

/* m >> d, the bits shifted out ORed into bit 0 */
static uint64_t shift_right_sticky(uint64_t m, int d)
{
    if (d > 63) return m != 0;
    return d ? (m >> d) | ((m << (64 - d)) != 0) : m;
}

/* sign | round(m * 2^e), ties to even. A sticky bit 0 must stay below the
 * guard bit (bit 10 once m is normalised), so m's top bit must be at 54 or
 * above when it carries one: the product's and the quotient's are at 62 or
 * 63, a sum's at 60 or above. */
static b64_t round_pack(b64_t sign, uint64_t m, int e)
{
    if (!m) return sign;
    int lz = __builtin_clzll(m);
    m <<= lz;
    e -= lz;
    int biased = e + 63 + 1023;  /* exponent field if m's top bit is the hidden bit */
    if (biased >= 0x7FF) return sign | B64_INF;
    if (biased < 1) {            /* subnormal: fewer bits; the hidden position is exponent 1 */
        m = shift_right_sticky(m, 1 - biased);
        biased = 1;
    }
    uint64_t q = m >> 11, rest = m & 0x7FF;
    if (rest > 0x400 || (rest == 0x400 && (q & 1))) q++;
    /* q's hidden bit (2^52) adds one to the field; a carry to 2^53 adds two = next binade or infinity */
    return sign | (((uint64_t)(biased - 1) << 52) + q);
}

b64_t b64_from_u64(uint64_t n) { return round_pack(0, n, 0); }

b64_t b64_pow10(int k)
{
    uint64_t five_k = 1;  /* 5^22 < 2^53: exact */
    for (int i = 0; i < k; i++) five_k *= 5;
    return round_pack(0, five_k, k);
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
    return round_pack((a ^ b) & B64_SIGN, hi | (lo != 0), x.e + y.e + 64);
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
    return round_pack((a ^ b) & B64_SIGN, q | (r != 0), x.e - y.e - 63);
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
     * smaller one go to its sticky bit 0 (enough for one correct rounding:
     * it is only set when d >= 10, and then the difference keeps its top bit
     * at 60 or above) */
    uint64_t mx = x.m >> 2, my = shift_right_sticky(y.m >> 2, x.e - y.e);
    if (sx == sy) return round_pack(sx, mx + my, x.e + 2);
    uint64_t m = mx - my;
    return m ? round_pack(sx, m, x.e + 2) : 0;  /* x - x = +0 */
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
