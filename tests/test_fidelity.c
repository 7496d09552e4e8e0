/* tests/test_fidelity.c - the plant (what `anyrotor open-loop` runs) against an
 * independent high-accuracy integration of DESIGN.md section 3's equations
 * (tests/lib/reference_dynamics.c: other forms of the equations, adaptive
 * Dormand-Prince at 1e-12): position within 1e-6 relative over the seed's 50 s
 * equal-duty run and the first 5 s of its pitch and yaw commands, on the
 * shipped quad_x and on random airframes with products of inertia, rotors
 * offset in z, tilted axes and N from 3 to 12. */
#include <stdio.h>
#include <stdlib.h>
#include "host_sim/airframe_file.h"
#include "host_sim/open_loop.h"
#include "tests/harness.h"
#include "tests/lib/load_airframe.h"
#include "tests/lib/reference_dynamics.h"

static double worst_rel;

/* relative position error, scaled by the distance travelled (at least 1 m) */
static double compare(const airframe_t *af, const double *duty, double duration)
{
    open_loop_cfg_t cfg = {.duration_s = duration, .rate_hz = 10, .dt_s = OPEN_LOOP_DEFAULT_DT_S};
    for (int i = 0; i < af->n_rotors; i++) cfg.duty[i] = duty[i];
    plant_t p;
    flight_log_t log;
    flight_log_init(&log);
    if (open_loop_run(af, &cfg, &p, &log)) return 1e9;

    ref_problem_t pr = {.af = af};
    for (int i = 0; i < af->n_rotors; i++) {
        pr.duty[i] = duty[i];
        for (int k = 0; k < 3; k++) pr.k[i][k] = af->rotor[i].axis[k];
    }
    double x[32] = {0};
    x[6] = 1;
    double worst = 0;
    int cpx = flight_log_col(&log, "px");
    for (size_t r = 1; r < log.n_rows; r++) {
        double t0 = (double)(r - 1) / cfg.rate_hz, t1 = (double)r / cfg.rate_hz;
        ref_integrate(&pr, x, t0, t1, 1e-12);
        const double *row = log.data + r * (size_t)log.n_cols;
        double d2 = 0, n2 = 0;
        for (int k = 0; k < 3; k++) {
            double d = row[cpx + k] - x[k];
            d2 += d * d;
            n2 += x[k] * x[k];
        }
        double rel = sqrt(d2) / fmax(sqrt(n2), 1.0);
        if (rel > worst) worst = rel;
    }
    flight_log_free(&log);
    if (worst > worst_rel) worst_rel = worst;
    return worst;
}

#define load test_load_airframe

TEST(quad_x_seed_experiments)
{
    airframe_t af = load("firmware/airframes/quad_x.af");
    const double equal[4] = {0.48, 0.48, 0.48, 0.48};
    const double pitch[4] = {0.48, 0.48, 0.46, 0.46};
    const double yaw[4] = {0.48, 0.46, 0.48, 0.46};
    double e1 = compare(&af, equal, 50), e2 = compare(&af, pitch, 5), e3 = compare(&af, yaw, 5);
    printf("    quad_x: equal 50 s %.2e, pitch 5 s %.2e, yaw 5 s %.2e\n", e1, e2, e3);
    CHECK(e1 < 1e-6, "%g", e1);
    CHECK(e2 < 1e-6, "%g", e2);
    CHECK(e3 < 1e-6, "%g", e3);
}

static double urand(unsigned *s, double lo, double hi)
{
    *s = *s * 1103515245u + 12345u;
    return lo + (hi - lo) * ((*s >> 8) & 0xFFFF) / 65535.0;
}

/* A random but plausible airframe: quad_x motors, N rotors on a ring with
 * z offsets and tilted axes, products of inertia, mass for a ~0.47 hover duty. */
static void random_airframe(airframe_t *af, int n, unsigned seed)
{
    unsigned s = seed;
    airframe_defaults(af);
    snprintf(af->name, sizeof af->name, "random%d", n);
    af->c_lift = 8.9e-6; af->kappa_m = 0.016; af->k_t = 0.0104; af->r_motor_ohm = 0.10;
    af->j_rotor_kg_m2 = 3.0e-5; af->vcc_v = 12.4;
    af->mass_kg = 0.25 * n * urand(&s, 0.8, 1.1);
    double ixx = 0.01 * n * urand(&s, 0.5, 1.5), iyy = 0.01 * n * urand(&s, 0.5, 1.5);
    double izz = (ixx + iyy) * urand(&s, 0.7, 0.95);
    af->inertia_kg_m2[0] = ixx; af->inertia_kg_m2[1] = iyy; af->inertia_kg_m2[2] = izz;
    af->inertia_kg_m2[3] = 0.1 * ixx * urand(&s, -1, 1);
    af->inertia_kg_m2[4] = 0.1 * ixx * urand(&s, -1, 1);
    af->inertia_kg_m2[5] = 0.1 * iyy * urand(&s, -1, 1);
    af->n_rotors = n;
    for (int i = 0; i < n; i++) {
        double a = 2 * 3.14159265358979 * (i + urand(&s, -0.1, 0.1)) / n, r = urand(&s, 0.15, 0.3);
        af->rotor[i].pos_m[0] = r * cos(a);
        af->rotor[i].pos_m[1] = r * sin(a);
        af->rotor[i].pos_m[2] = urand(&s, -0.05, 0.05);
        double kx = urand(&s, -0.4, 0.4), ky = urand(&s, -0.4, 0.4), nk = sqrt(kx * kx + ky * ky + 1);
        af->rotor[i].axis[0] = kx / nk; af->rotor[i].axis[1] = ky / nk; af->rotor[i].axis[2] = 1 / nk;
        af->rotor[i].spin = (i % 2) ? -1 : 1;
    }
}

TEST(random_airframes_3_to_12_rotors)
{
    for (int n = 3; n <= 12; n++) {
        airframe_t af;
        random_airframe(&af, n, 1000u + (unsigned)n);
        double equal[AR_MAX_ROTORS], pitch[AR_MAX_ROTORS], yaw[AR_MAX_ROTORS];
        for (int i = 0; i < n; i++) {
            equal[i] = 0.48;
            pitch[i] = af.rotor[i].pos_m[0] > 0 ? 0.48 : 0.46;  /* front rotors harder */
            yaw[i] = af.rotor[i].spin > 0 ? 0.48 : 0.46;        /* cw rotors harder */
        }
        double e1 = compare(&af, equal, 50), e2 = compare(&af, pitch, 5), e3 = compare(&af, yaw, 5);
        printf("    N=%2d: equal 50 s %.2e, pitch 5 s %.2e, yaw 5 s %.2e\n", n, e1, e2, e3);
        CHECK(e1 < 1e-6 && e2 < 1e-6 && e3 < 1e-6, "N=%d: %g %g %g", n, e1, e2, e3);
    }
}

/* A stiff small motor (time constant under 1 ms at full speed): the step is
 * shortened to keep RK4 accurate instead of silently going wrong. */
TEST(stiff_motor)
{
    airframe_t af;
    random_airframe(&af, 4, 77u);
    af.j_rotor_kg_m2 = 1e-6;
    double pitch[AR_MAX_ROTORS], yaw[AR_MAX_ROTORS];
    for (int i = 0; i < 4; i++) {
        pitch[i] = af.rotor[i].pos_m[0] > 0 ? 0.48 : 0.46;
        yaw[i] = af.rotor[i].spin > 0 ? 0.48 : 0.46;
    }
    double e1 = compare(&af, pitch, 3), e2 = compare(&af, yaw, 3);
    printf("    J = 1e-6: pitch 3 s %.2e, yaw 3 s %.2e\n", e1, e2);
    CHECK(e1 < 1e-6 && e2 < 1e-6, "%g %g", e1, e2);
}

int main(void)
{
    RUN(quad_x_seed_experiments);
    RUN(random_airframes_3_to_12_rotors);
    RUN(stiff_motor);
    printf("    worst relative position error %.3g (goal 1e-6)\n", worst_rel);
    TEST_MAIN_END();
}
