/* tests/test_sensors.c - the simulated sensors' noise and the flight metrics'
 * angles against independent truth: the Gaussian-like generator's moments
 * (mean 0, variance 1, kurtosis of a sum of four uniforms, 3 - 6/(5*4)),
 * bound and determinism; the IMU's noise std and bias and the rotor
 * telemetry's std as configured (sensors.h), read off a plant held still;
 * and the metrics' angles against
 * libm's atan2/acos on random rotations, small and large. */
#include <stdlib.h>
#include "host_sim/metrics.h"
#include "host_sim/sensors.h"
#include "tests/harness.h"
#include "tests/lib/load_airframe.h"

#define N_DRAWS 400000

/* quad_x's plant at rest and sensors with the default noisy configuration
 * (sensors_init is left to the test: it may set the plant up first) */
typedef struct {
    sensors_t *s;
    plant_t *p;
    sensors_cfg_t cfg;
} rig_t;

static void rig_open(rig_t *r)
{
    r->s = calloc(1, sizeof *r->s);
    r->p = calloc(1, sizeof *r->p);
    airframe_t af = test_load_airframe("firmware/airframes/quad_x.af");
    plant_init(r->p, &af, NULL);
    sensors_cfg_default(&r->cfg, 1);
}

static void rig_close(rig_t *r)
{
    free(r->s);
    free(r->p);
}

TEST(gauss_moments_and_bound)
{
    rig_t r;
    rig_open(&r);
    sensors_t *s = r.s;
    plant_t *p = r.p;
    const sensors_cfg_t cfg = r.cfg;
    sensors_init(s, &cfg, 7, p);
    double m1 = 0, m2 = 0, m4 = 0, zmax = 0;
    for (long k = 0; k < N_DRAWS; k++) {
        double z = sensors_gauss(s);
        m1 += z; m2 += z * z; m4 += z * z * z * z;
        if (fabs(z) > zmax) zmax = fabs(z);
    }
    m1 /= N_DRAWS; m2 /= N_DRAWS; m4 /= N_DRAWS;
    /* standard errors: mean 1/sqrt(N) = 0.0016, variance sqrt(2/N) = 0.0022 */
    CHECK_NEAR(m1, 0.0, 0.008);
    CHECK_NEAR(m2, 1.0, 0.011);
    /* the sum of n = 4 uniforms has excess kurtosis -6/(5n): kurtosis 2.7 */
    CHECK_NEAR(m4 / (m2 * m2), 2.7, 0.03);
    CHECK(zmax <= 3.4508 && zmax > 3.0, "max |z| = %g (bound 510 / sqrt(21845) = 3.4506)", zmax);
    rig_close(&r);
}

TEST(gauss_same_seed_same_numbers)
{
    rig_t r;
    rig_open(&r);
    sensors_t *a = r.s, *b = calloc(1, sizeof *b);
    plant_t *p = r.p;
    const sensors_cfg_t cfg = r.cfg;
    sensors_init(a, &cfg, 3, p);
    sensors_init(b, &cfg, 3, p);
    int same = 1, differs = 0;
    for (int k = 0; k < 1001; k++) same &= sensors_gauss(a) == sensors_gauss(b);
    sensors_init(b, &cfg, 4, p);
    for (int k = 0; k < 1001; k++) differs |= sensors_gauss(a) != sensors_gauss(b);
    CHECK(same, "seed 3 twice: the same sequence");
    CHECK(differs, "seeds 3 and 4: different sequences");
    free(b);
    rig_close(&r);
}

/* At rest on the floor the gyro reads bias + noise and the accelerometer
 * R^T (0, 0, g) + bias + noise: per axis, the sample mean is the bias (within
 * |bias| <= the configured bound) and the sample std the configured sigma. */
TEST(imu_noise_std_and_bias_as_configured)
{
    rig_t r;
    rig_open(&r);
    sensors_t *s = r.s;
    plant_t *p = r.p;
    const sensors_cfg_t cfg = r.cfg;
    sensors_init(s, &cfg, 11, p);
    enum { N = 40000 };
    double sg[3] = {0}, sg2[3] = {0}, sa[3] = {0}, sa2[3] = {0};
    fc_input_t in;
    memset(&in, 0, sizeof in);
    for (int k = 0; k < N; k++) {
        sensors_sample(s, p, 0.001, &in);
        for (int a = 0; a < 3; a++) {
            double g = in.gyro_rad_s[a], f = in.accel_m_s2[a] - (a == 2 ? AR_GRAVITY_M_S2 : 0.0);
            sg[a] += g; sg2[a] += g * g; sa[a] += f; sa2[a] += f * f;
        }
    }
    for (int a = 0; a < 3; a++) {
        double mg = sg[a] / N, ma = sa[a] / N;
        double stdg = sqrt(sg2[a] / N - mg * mg), stda = sqrt(sa2[a] / N - ma * ma);
        CHECK_NEAR(mg, s->gyro_bias[a], 5.0 * cfg.gyro_noise_rad_s / sqrt(N) + 1e-6);
        CHECK(fabs(s->gyro_bias[a]) <= cfg.gyro_bias_rad_s, "gyro bias %g", s->gyro_bias[a]);
        CHECK_REL(stdg, cfg.gyro_noise_rad_s, 0.03);
        CHECK_NEAR(ma, s->accel_bias[a], 5.0 * cfg.accel_noise_m_s2 / sqrt(N) + 1e-5);
        CHECK(fabs(s->accel_bias[a]) <= cfg.accel_bias_m_s2, "accel bias %g", s->accel_bias[a]);
        CHECK_REL(stda, cfg.accel_noise_m_s2, 0.03);
    }
    rig_close(&r);
}

/* rotor telemetry at a known speed: mean phi, std sqrt((rel phi)^2 + abs^2) */
TEST(rotor_speed_noise_as_configured)
{
    rig_t r;
    rig_open(&r);
    sensors_t *s = r.s;
    plant_t *p = r.p;
    const sensors_cfg_t cfg = r.cfg;
    const double phi[4] = {0.0, 50.0, 400.0, 900.0};
    for (int i = 0; i < 4; i++) p->x.phi_rad_s[i] = phi[i];
    sensors_init(s, &cfg, 5, p);
    enum { N = 40000 };
    double m1[4] = {0}, m2[4] = {0};
    fc_input_t in;
    memset(&in, 0, sizeof in);
    for (int k = 0; k < N; k++) {
        sensors_sample(s, p, 0.001, &in);
        p->t_s += 0.001;
        CHECK(in.rotor_speed_valid == 0xfu, "valid mask %x", in.rotor_speed_valid);
        for (int i = 0; i < 4; i++) {
            m1[i] += in.rotor_speed_rad_s[i];
            m2[i] += (double)in.rotor_speed_rad_s[i] * in.rotor_speed_rad_s[i];
        }
    }
    for (int i = 1; i < 4; i++) { /* (phi = 0 is clipped at 0: its mean is biased up) */
        double mean = m1[i] / N, sd = sqrt(m2[i] / N - mean * mean);
        double want = sqrt(cfg.rotor_noise_rel * cfg.rotor_noise_rel * phi[i] * phi[i] +
                           cfg.rotor_noise_abs_rad_s * cfg.rotor_noise_abs_rad_s);
        CHECK_NEAR(mean, phi[i], 5.0 * want / sqrt(N) + 1e-4 * phi[i]);
        CHECK_REL(sd, want, 0.03);
    }
    CHECK(m1[0] >= 0.0, "no negative speeds");
    rig_close(&r);
}

static double urand(unsigned long long *st)
{
    *st = *st * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(*st >> 11) / 9007199254740992.0;
}

static void random_quat(unsigned long long *st, double scale, double q[4])
{
    double v[3] = {scale * (2 * urand(st) - 1), scale * (2 * urand(st) - 1), scale * (2 * urand(st) - 1)};
    quat_from_rotvec_d(v, q);
}

/* the angles (their atan2 is the metrics' own, a series for small angles)
 * against the same formulas in libm, on random pairs of rotations apart by
 * up to 1e-4, 0.05 and 2 rad, and on exact cases */
TEST(metric_angles_match_libm)
{
    unsigned long long st = 12345;
    double worst_axis = 0, worst_quat = 0;
    for (int k = 0; k < 20000; k++) {
        double scale = k % 3 == 0 ? 1e-4 : (k % 3 == 1 ? 0.05 : 2.0);
        double a[4], d[4], b[4], u[3] = {0, 0, 1};
        if (k % 2) { u[0] = 0.6; u[1] = 0.0; u[2] = 0.8; } /* a tilted thrust axis too */
        random_quat(&st, 1.0, a);
        random_quat(&st, scale, d);
        quat_mul_d(a, d, b);
        /* axis angle: atan2(|ua x ub|, ua . ub) in libm */
        double ua[3], ub[3], c[3];
        quat_rotate_d(a, u, ua);
        quat_rotate_d(b, u, ub);
        vec3_cross_d(ua, ub, c);
        double ref = atan2(vec3_norm_d(c), vec3_dot_d(ua, ub));
        double got = axis_angle_between(a, b, u);
        /* (the rotated unit vectors round to ~1e-16 either way: an absolute floor) */
        double e = fmax(0.0, fabs(got - ref) - 1e-15) / (ref > 1e-300 ? ref : 1.0);
        if (e > worst_axis) worst_axis = e;
        /* quaternion angle: 2 acos |a . b| as 2 atan2(sqrt(1 - d^2), d) in libm */
        double dd = fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
        if (dd > 1.0) dd = 1.0;
        double qref = 2.0 * atan2(sqrt(fmax(0.0, 1.0 - dd * dd)), dd);
        double qgot = quat_angle_between(a, b);
        double eq = fabs(qgot - qref) / (qref > 1e-300 ? qref : 1.0);
        if (eq > worst_quat) worst_quat = eq;
    }
    CHECK(worst_axis < 1e-14, "axis angle relative error %g", worst_axis);
    CHECK(worst_quat < 1e-14, "quaternion angle relative error %g", worst_quat);
    /* exact cases */
    double id[4] = {1, 0, 0, 0}, u[3] = {0, 0, 1};
    CHECK(axis_angle_between(id, id, u) == 0.0);
    double r90[4] = {sqrt(0.5), sqrt(0.5), 0, 0};
    CHECK_NEAR(axis_angle_between(id, r90, u), 0.5 * 3.14159265358979323846, 1e-15);
    CHECK_NEAR(quat_angle_between(id, r90), 0.5 * 3.14159265358979323846, 1e-15);
}

int main(void)
{
    RUN(gauss_moments_and_bound);
    RUN(gauss_same_seed_same_numbers);
    RUN(imu_noise_std_and_bias_as_configured);
    RUN(rotor_speed_noise_as_configured);
    RUN(metric_angles_match_libm);
    TEST_MAIN_END();
}
