/* tests/test_vibration.c - the simulated rotor vibration (host_sim/sensors.c)
 * and the vibration scenario: the IMU shakes at each rotor's true frequency
 * (a DFT of the raw gyro against the plant's rotor speeds), it is off unless
 * asked for, and with it on the rotor notches clearly win in attitude error
 * and in the error of the gyro the flight stack sees. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/scenarios.h"
#include "host_sim/sitl.h"
#include "tests/harness.h"
#include "tests/lib/load_airframe.h"

TEST(vibration_is_off_unless_asked_for)
{
    sitl_cfg_t c;
    sitl_cfg_default(&c);
    CHECK(c.sensors.vib_accel_m_s2 == 0.0 && c.sensors.vib_gyro_rad_s == 0.0);
    sensors_cfg_t q;
    sensors_cfg_default(&q, 0);
    CHECK(q.vib_accel_m_s2 == 0.0 && q.vib_gyro_rad_s == 0.0);
}

/* |DFT| of x[0..n) at f (Hz), sample rate fs */
static double dft_mag(const double *x, int n, double f, double fs)
{
    double re = 0, im = 0;
    for (int k = 0; k < n; k++) {
        double ph = 2 * 3.14159265358979323846 * f * k / fs;
        re += x[k] * cos(ph);
        im += x[k] * sin(ph);
    }
    return sqrt(re * re + im * im) * 2.0 / n;
}

TEST(the_imu_shakes_at_the_rotor_frequency_and_twice_it)
{
    airframe_t af = test_load_airframe("firmware/airframes/quad_x.af");
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    sensors_cfg_default(&cfg.sensors, 0);
    cfg.sensors.vib_gyro_rad_s = 0.2;
    cfg.sensors.vib_accel_m_s2 = 2.0;
    cfg.sensors.vib_h2 = 0.5;
    sitl_t *s = malloc(sizeof *s);
    CHECK(s && sitl_init(s, &af, &cfg) == 0);
    if (!s) return;
    /* rotors at a fixed speed, held there by hand (no flight needed) */
    const double phi = 600.0, fs = 1000.0;
    enum { N = 2000 };
    static double gx[N], gz[N], az[N];
    for (int k = 0; k < N; k++) {
        for (int i = 0; i < af.n_rotors; i++) s->plant.x.phi_rad_s[i] = phi;
        sensors_sample(&s->sens, &s->plant, 1.0 / fs, &s->in);
        gx[k] = s->in.gyro_rad_s[0];
        gz[k] = s->in.gyro_rad_s[2];
        az[k] = s->in.accel_m_s2[2];
        s->plant.t_s += 1.0 / fs;
    }
    double f1 = phi / (2 * 3.14159265358979323846);
    double w = phi / s->sens.vib_ref_rad_s;
    /* four rotors at the same speed, golden angle apart: the sum of unit phasors */
    double re1 = 0, im1 = 0, re2 = 0, im2 = 0;
    for (int i = 0; i < 4; i++) {
        re1 += cos(2.399963229728653 * i); im1 += sin(2.399963229728653 * i);
        re2 += cos(2 * 2.399963229728653 * i); im2 += sin(2 * 2.399963229728653 * i);
    }
    double sum1 = sqrt(re1 * re1 + im1 * im1), sum2 = sqrt(re2 * re2 + im2 * im2);
    CHECK_REL(dft_mag(gx, N, f1, fs), 0.2 * w * w * sum1, 0.03);
    CHECK_REL(dft_mag(gz, N, 2 * f1, fs), 0.5 * 0.2 * w * w * sum2, 0.03);
    CHECK_REL(dft_mag(az, N, 2 * f1, fs), 0.5 * 2.0 * w * w * sum2, 0.03);
    CHECK(dft_mag(gx, N, f1 + 30, fs) < 0.02 * dft_mag(gx, N, f1, fs), "a line, not broadband");
    free(s);
}

TEST(with_vibration_the_notches_win)
{
    const char *names[] = {"quad_x", "hexa_x", "octo_x"};
    for (int a = 0; a < 3; a++) {
        char path[64];
        snprintf(path, sizeof path, "firmware/airframes/%s.af", names[a]);
        airframe_t af = test_load_airframe(path);
        sitl_cfg_t cfg;
        sitl_cfg_default(&cfg);
        sitl_t *s = malloc(sizeof *s);
        CHECK(s && sitl_init(s, &af, &cfg) == 0);
        if (!s) continue;
        scen_result_t r;
        CHECK(scenario_run(scenario_find("vibration"), s, 0, NULL, 0, &r, NULL, NULL) == 0);
        double on = scen_item(&r, "att_rms_notch_deg"), off = scen_item(&r, "att_rms_no_notch_deg");
        double gon = scen_item(&r, "gyro_err_rms_notch_rad_s"), goff = scen_item(&r, "gyro_err_rms_no_notch_rad_s");
        CHECK(on < 1.5, "%s: %.3f deg with the notches", names[a], on);
        CHECK(off > 3.0 * on, "%s: %.3f deg without vs %.3f with", names[a], off, on);
        CHECK(goff > 20.0 * gon, "%s: gyro error %.4f without vs %.4f with", names[a], goff, gon);
        CHECK(r.final_state == FS_ARMED && !r.crashed);
        /* the run itself flew with the notches (the default) */
        CHECK(s->loop.cfg.notch_harmonics == 2 && r.att_rms_deg == on);
        free(s);
    }
}

int main(void)
{
    RUN(vibration_is_off_unless_asked_for);
    RUN(the_imu_shakes_at_the_rotor_frequency_and_twice_it);
    RUN(with_vibration_the_notches_win);
    TEST_MAIN_END();
}
