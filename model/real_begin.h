/* model/real_begin.h - select the precision of a template (no include guard).
 *
 * The model is written once, in *_tmpl.h / *_tmpl.c files, in terms of real_t
 * and NAME(x). Including a template between real_begin.h and real_end.h with
 * REAL_IS_DOUBLE or REAL_IS_FLOAT defined makes the double variant (names end
 * in _d, libm kernels: the host plant) or the float variant (names end in _f,
 * the firmware's own kernels from model/fmath.h, the same on glibc and newlib),
 * as numeric libraries make their s/d variants from one source. */
#if defined(REAL_IS_DOUBLE)
#include <math.h>
#define real_t double
#define NAME(x) x##_d
#define RC(x) (x)
#define R_SQRT(x) sqrt(x)
#define R_SIN(x) sin(x)
#define R_COS(x) cos(x)
#define R_ATAN2(y, x) atan2(y, x)
#define R_ASIN(x) asin(x)
#define R_FABS(x) fabs(x)
#elif defined(REAL_IS_FLOAT)
#include "model/fmath.h"
#define real_t float
#define NAME(x) x##_f
#define RC(x) ((float)(x))
#define R_SQRT(x) fm_sqrtf(x)
#define R_SIN(x) fm_sinf(x)
#define R_COS(x) fm_cosf(x)
#define R_ATAN2(y, x) fm_atan2f(y, x)
#define R_ASIN(x) fm_asinf(x)
#define R_FABS(x) fm_fabsf(x)
#else
#error "define REAL_IS_DOUBLE or REAL_IS_FLOAT before including model/real_begin.h"
#endif
