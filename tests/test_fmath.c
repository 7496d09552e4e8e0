/* tests/test_fmath.c - the firmware's float kernels against the C library's
 * double functions (a second method), over their working ranges. */
#include "model/fmath.h"
#include "tests/harness.h"

static double max_err(float (*f)(float), double (*ref)(double), double lo, double hi, int n)
{
    double worst = 0;
    for (int i = 0; i <= n; i++) {
        float x = (float)(lo + (hi - lo) * i / n);
        double e = fabs((double)f(x) - ref((double)x));
        if (e > worst) worst = e;
    }
    return worst;
}

TEST(sin_cos_accuracy)
{
    double es = max_err(fm_sinf, sin, -100, 100, 200000);
    double ec = max_err(fm_cosf, cos, -100, 100, 200000);
    printf("    sin %.3g cos %.3g\n", es, ec);
    CHECK(es < 3e-7 && ec < 3e-7, "sin %g cos %g", es, ec);
    CHECK(fm_sinf(0.0f) == 0.0f && fm_cosf(0.0f) == 1.0f);
}

/* Small angles take reduce()'s shortcut (|x| < 0.78: r = x, no reduction):
 * there sin x ~ x, so the error that matters is relative (a heading
 * correction of 1e-5 rad must not come out 1e-5 +- 3e-7). Log-spaced from
 * 1e-30 to 1.6 (past pi/4, where the reduction takes over), both signs,
 * against double sin/cos; across the shortcut's edge the reduced path must
 * continue it (both sides of 0.78 and of pi/4). */
TEST(sin_cos_small_angles_relative)
{
    double worst_s = 0, worst_c = 0;
    int pair_ok = 1;
    for (double x = 1e-30; x < 1.6; x *= 1.0007) {
        for (int sign = -1; sign <= 1; sign += 2) {
            float xf = (float)(sign * x);
            float s, c;
            fm_sincosf(xf, &s, &c);
            if (s != fm_sinf(xf) || c != fm_cosf(xf)) pair_ok = 0;
            double es = fabs((double)s - sin((double)xf)) / fabs(sin((double)xf));
            double ec = fabs((double)c - cos((double)xf));
            if (es > worst_s) worst_s = es;
            if (ec > worst_c) worst_c = ec;
        }
    }
    printf("    |x| <= 1.6: sin rel %.3g, cos abs %.3g\n", worst_s, worst_c);
    CHECK(worst_s < 2.5e-7, "sin relative error %g (2 ulp is 2.4e-7)", worst_s);
    CHECK(worst_c < 1.2e-7, "cos error %g", worst_c);
    CHECK(pair_ok, "fm_sincosf differs from fm_sinf / fm_cosf");
    /* the edge: consecutive floats either side of 0.78 and of pi/4 */
    float edges[2] = {0.78f, 0.785398163f};
    for (int k = 0; k < 2; k++) {
        float x = edges[k];
        for (int i = 0; i < 40; i++) x = nextafterf(x, 0.0f);
        for (int i = 0; i < 80; i++, x = nextafterf(x, 1.0f)) {
            double es = fabs((double)fm_sinf(x) - sin((double)x)), ec = fabs((double)fm_cosf(x) - cos((double)x));
            CHECK(es < 1.2e-7 && ec < 1.2e-7, "x = %.9g: sin err %g cos err %g", (double)x, es, ec);
        }
    }
    /* odd and even exactly: the shortcut keeps the sign symmetry */
    CHECK(fm_sinf(-1e-3f) == -fm_sinf(1e-3f) && fm_cosf(-1e-3f) == fm_cosf(1e-3f));
}

TEST(asin_exp_accuracy)
{
    double ea = max_err(fm_asinf, asin, -1, 1, 100000);
    CHECK(ea < 5e-7, "asin %g", ea);
    double worst = 0;
    for (int i = 0; i <= 100000; i++) {
        float x = -80.0f + 160.0f * (float)i / 100000.0f;
        double r = exp((double)x);
        double e = fabs((double)fm_expf(x) - r) / r;
        if (e > worst) worst = e;
    }
    CHECK(worst < 5e-7, "exp rel %g", worst);
    CHECK(fm_expf(-100.0f) == 0.0f && !fm_isfinitef(fm_expf(100.0f)));
}

TEST(atan2_all_quadrants)
{
    double worst = 0;
    for (int i = 0; i < 360 * 50; i++) {
        double a = -3.14159 + 6.28318 * i / (360 * 50);
        for (double r = 0.001; r < 2000; r *= 7.3) {
            float y = (float)(r * sin(a)), x = (float)(r * cos(a));
            double e = fabs((double)fm_atan2f(y, x) - atan2((double)y, (double)x));
            if (e > worst) worst = e;
        }
    }
    CHECK(worst < 5e-7, "atan2 %g", worst);
    CHECK(fm_atan2f(0.0f, 0.0f) == 0.0f);
    CHECK(fabs(fm_atan2f(0.0f, -1.0f) - 3.14159265) < 1e-6);
}

TEST(nan_handling)
{
    float nan = __builtin_nanf("");
    CHECK(fm_sinf(nan) != fm_sinf(nan));
    CHECK(fm_atan2f(nan, 1.0f) != fm_atan2f(nan, 1.0f));
    CHECK(!fm_isfinitef(nan) && fm_isfinitef(1.0f) && !fm_isfinitef(__builtin_inff()));
}

int main(void)
{
    RUN(sin_cos_accuracy);
    RUN(sin_cos_small_angles_relative);
    RUN(asin_exp_accuracy);
    RUN(atan2_all_quadrants);
    RUN(nan_handling);
    TEST_MAIN_END();
}
