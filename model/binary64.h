/* model/binary64.h - IEEE 754 binary64 arithmetic done on integers, for the airframe parser.
 *
 * The parser (model/airframe.c) hands the host its numbers as doubles and runs
 * on the target too, where double arithmetic is libgcc's soft float (~2.5 KB
 * of the 64 KB image, for a parse run once). These few operations give the
 * same bits as the hardware (IEEE 754-2008 binary64, round to nearest, ties to
 * even, subnormals kept, overflow to infinity) with integer instructions only,
 * so the parser computes exactly what it did in C doubles, on every build.
 *
 * Domain: finite operands (the parser makes no NaN); an infinite operand of
 * b64_mul acts as a number beyond the largest, which is all the parser's
 * multiply chains need; b64_div needs a nonzero divisor. A value travels as
 * its bit pattern (b64_t); b64_bits/b64_double convert without arithmetic. */
#ifndef MODEL_BINARY64_H
#define MODEL_BINARY64_H

#include <stdint.h>
#include <string.h>

typedef uint64_t b64_t;

#define B64_SIGN 0x8000000000000000ull
#define B64_INF 0x7FF0000000000000ull

static inline b64_t b64_bits(double d) { b64_t u; memcpy(&u, &d, sizeof u); return u; }
static inline double b64_double(b64_t u) { double d; memcpy(&d, &u, sizeof d); return d; }

b64_t b64_from_u64(uint64_t n);          /* (double)n, rounded */
b64_t b64_pow10(int k);                  /* 10^k for 0 <= k <= 22 (exact) */
b64_t b64_mul(b64_t a, b64_t b);
b64_t b64_div(b64_t a, b64_t b);
b64_t b64_add(b64_t a, b64_t b);
static inline b64_t b64_neg(b64_t a) { return a ^ B64_SIGN; }
static inline b64_t b64_sub(b64_t a, b64_t b) { return b64_add(a, b64_neg(b)); }

/* a < b as for doubles (-0 == +0); no NaN */
int b64_lt(b64_t a, b64_t b);
static inline int b64_is_zero(b64_t a) { return (a & ~B64_SIGN) == 0; }
static inline int b64_is_finite(b64_t a) { return (a & B64_INF) != B64_INF; }
/* a is a whole number in [-2^63, 2^63), i.e. a == (double)(int64_t)a */
int b64_is_int64(b64_t a);
/* (int)a, toward zero, for |a| < 2^31 */
int b64_to_int(b64_t a);

#endif
