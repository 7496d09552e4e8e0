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
    RUN(asin_exp_accuracy);
    RUN(atan2_all_quadrants);
    RUN(nan_handling);
    TEST_MAIN_END();
}
