/* tests/bench/bench_mixer.c - mixer rows of `make bench` (bench_mixer.h).
 * They measure and print; they never fail. */
#include <math.h>
#include <stdio.h>
#include "host_sim/airframe_file.h"
#include "mixer/mixer.h"
#include "mixer/motor_inverse_fixed.h"
#include "tests/bench/bench_mixer.h"
#include "tests/bench/bench_util.h"

/* wanted wrench k of a slowly varying sequence: hover plus roll/pitch/yaw
 * torques of `frac` of the vehicle's weight times 0.1 m (frac 0.05: inside the
 * bounds; 2.0: far outside, the active-set path) */
static void wrench_at(const airframe_t *af, long k, float frac, float w[6])
{
    float mg = (float)(af->mass_kg * 9.80665);
    float s = (float)sin(0.001 * (double)k), c = (float)cos(0.0013 * (double)k);
    w[0] = w[1] = 0.0f;
    w[2] = mg * (1.0f + 0.2f * s);
    w[3] = frac * mg * 0.1f * s;
    w[4] = frac * mg * 0.1f * c;
    w[5] = 0.1f * frac * mg * 0.1f * s * c;
}

static void bench_mixer_step(const char *name, float frac, const char *label)
{
    char path[128], err[256];
    snprintf(path, sizeof path, "firmware/airframes/%s.af", name);
    airframe_t af;
    if (airframe_load(path, &af, err, sizeof err)) {
        printf("bench: %s\n", err);
        return;
    }
    mixer_t mx;
    if (mixer_init(&mx, &af, NULL) != MIXER_OK) {
        printf("bench: %s: mixer_init failed\n", name);
        return;
    }
    mixer_input_t in = {{0}, (float)af.vcc_v, NULL, 1e-3f, 0, 1};
    mixer_output_t out;
    float sink = 0.0f;
    long steps = 0;
    double t0 = bench_now_s(), t1;
    do {
        for (int k = 0; k < 10000; k++, steps++) {
            wrench_at(&af, steps, frac, in.wrench);
            mixer_step(&mx, &in, &out);
            sink += out.duty[0];
        }
        t1 = bench_now_s();
    } while (t1 - t0 < 0.3);
    char what[64];
    snprintf(what, sizeof what, "mixer_step, %s, %s", name, label);
    bench_row(what, 1e9 * (t1 - t0) / (double)steps, "ns/step", sink > 0.0f ? "" : "-");
}

static void bench_motor_inverse_fixed(void)
{
    airframe_t af;
    char err[256];
    if (airframe_load("firmware/airframes/quad_x.af", &af, err, sizeof err)) {
        printf("bench: %s\n", err);
        return;
    }
    model_params_f mp;
    model_params_from_airframe_f(&mp, &af);
    motor_inv_fx_t c;
    motor_inv_fx_init(&c, &mp, 0.05f, 1.0f, MOTOR_LAG_TIME_DEFAULT_S, 1e-3f);
    motor_fx_vcc_t v;
    motor_fx_vcc(&c, motor_fx_vcc_q(12.0f), &v);
    int64_t sink = 0;
    long n = 0;
    double t0 = bench_now_s(), t1;
    do {
        for (int k = 0; k < 100000; k++, n++) {
            int32_t f = (int32_t)((n * 7919) & 0x0FFFFFFF); /* thrust 0..1 f_ref */
            sink += motor_inv_fx_duty(&c, &v, f, f >> 1, NULL, NULL);
        }
        t1 = bench_now_s();
    } while (t1 - t0 < 0.2);
    bench_row("motor_inv_fx_duty (fixed point), per rotor", 1e9 * (t1 - t0) / (double)n, "ns/rotor",
              sink != 0 ? "" : "-");
}

void bench_mixer_report(void)
{
    static const char *const frames[] = {"quad_x", "hexa_x", "octo_x"};
    for (int a = 0; a < 3; a++) {
        bench_mixer_step(frames[a], 0.05f, "within bounds");
        bench_mixer_step(frames[a], 2.0f, "saturating");
    }
    bench_motor_inverse_fixed();
}
