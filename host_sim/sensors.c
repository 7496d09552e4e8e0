/* host_sim/sensors.c - simulated IMU, external position, rotor telemetry and
 * battery voltage (sensors.h). */
#include <math.h>
#include <string.h>
#include "host_sim/sensors.h"

void sensors_cfg_default(sensors_cfg_t *c, int noise)
{
    memset(c, 0, sizeof *c);
    c->pos_rate_hz = 50.0;
    c->yaw_enabled = 1;
    c->rotor_rate_hz = 1000.0;
    if (noise) {
        /* an MPU-6000-class IMU sampled at 1 kHz, a motion-capture-like or
         * RTK-like external position at 50 Hz, DShot telemetry at 1 kHz */
        c->gyro_noise_rad_s = 0.003;
        c->gyro_bias_rad_s = 0.01;
        c->accel_noise_m_s2 = 0.05;
        c->accel_bias_m_s2 = 0.05;
        c->pos_noise_m = 0.01;
        c->yaw_noise_rad = 0.01;
        c->rotor_noise_rel = 0.01;
        c->rotor_noise_abs_rad_s = 1.0;
        c->vbat_noise_v = 0.02;
    } else {
        c->gyro_noise_rad_s = 0.001;  /* 1 LSB of a 2000 deg/s 16-bit gyro */
        c->accel_noise_m_s2 = 0.005;  /* 1 LSB of a 16 g 16-bit accelerometer */
    }
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t sensors_next_u64(sensors_t *s)
{
    /* xoshiro256** (Blackman, Vigna 2018) */
    uint64_t *st = s->rng;
    uint64_t result = rotl(st[1] * 5, 7) * 9;
    uint64_t t = st[1] << 17;
    st[2] ^= st[0];
    st[3] ^= st[1];
    st[1] ^= st[2];
    st[0] ^= st[3];
    st[2] ^= t;
    st[3] = rotl(st[3], 45);
    return result;
}

double sensors_gauss(sensors_t *s)
{
    /* the sum of four 8-bit uniforms (k + 0.5) / 256 (mean 2, variance
     * (1 - 2^-16) / 3), centred and scaled to unit variance: z = (K - 510) c
     * with K the sum of the four bytes. One xoshiro256** draw holds eight
     * bytes: two numbers, the second kept for the next call. The bytes are
     * summed in parallel lanes (pairs into 16-bit lanes, then into 32-bit
     * ones); every step is exact. |z| <= 510 c = 3.45. */
    const double c = 0.006765875086793227; /* 1 / sqrt(var K) = 1 / sqrt(4 (256^2 - 1) / 12) */
    if (s->gauss_spare_ok) {
        s->gauss_spare_ok = 0;
        return s->gauss_spare;
    }
    uint64_t r = sensors_next_u64(s);
    uint64_t k = (r & 0x00ff00ff00ff00ffull) + ((r >> 8) & 0x00ff00ff00ff00ffull);
    k = (k & 0x0000ffff0000ffffull) + ((k >> 16) & 0x0000ffff0000ffffull);
    s->gauss_spare = (double)((int32_t)(k >> 32) - 510) * c;
    s->gauss_spare_ok = 1;
    return (double)((int32_t)(k & 0xffffffffu) - 510) * c;
}

static double uniform_pm1(sensors_t *s)
{
    return ((double)(sensors_next_u64(s) >> 11) / 9007199254740992.0) * 2.0 - 1.0;
}

static void world_velocity(const plant_t *p, double v_w[3])
{
    quat_rotate_d(p->x.q_bw, p->x.v_b_m_s, v_w);
}

void sensors_init(sensors_t *s, const sensors_cfg_t *cfg, uint64_t seed, const plant_t *p)
{
    memset(s, 0, sizeof *s);
    s->cfg = *cfg;
    /* splitmix64 expands the seed into the generator state */
    uint64_t z = seed;
    for (int k = 0; k < 4; k++) {
        z += 0x9e3779b97f4a7c15ull;
        uint64_t x = z;
        x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
        x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
        s->rng[k] = x ^ (x >> 31);
    }
    for (int k = 0; k < 3; k++) {
        s->gyro_bias[k] = cfg->gyro_bias_rad_s * uniform_pm1(s);
        s->accel_bias[k] = cfg->accel_bias_m_s2 * uniform_pm1(s);
    }
    world_velocity(p, s->v_w_prev);
    s->next_pos_s = p->t_s;
    s->next_rotor_s = p->t_s;
    s->fault_t_s = 1e300;
    for (int i = 0; i < AR_MAX_ROTORS; i++) s->rotor_angle_rad[i] = 2.399963229728653 * i; /* golden angle apart */
    /* the speed of a level hover on all rotors alike: m g = n C_L phi^2 */
    const double lift = (double)p->mp.n_rotors * p->mp.c_lift;
    s->vib_ref_rad_s = lift > 0 ? sqrt(p->mp.mass_kg * AR_GRAVITY_M_S2 / lift) : 0.0;
}

void sensors_set_fault(sensors_t *s, sens_fault_t f, double t_s)
{
    s->fault = f;
    s->fault_t_s = t_s;
}

/* the rotors' vibration at this sample (sensors.h); advances their angles */
static void vibration(sensors_t *s, const plant_t *p, double dt_s, double g[3], double a[3])
{
    const sensors_cfg_t *c = &s->cfg;
    const double two_pi = 6.283185307179586;
    for (int i = 0; i < p->mp.n_rotors && i < AR_MAX_ROTORS; i++) {
        const double phi = p->x.phi_rad_s[i];
        double th = s->rotor_angle_rad[i] + phi * dt_s;
        th -= two_pi * floor(th / two_pi);
        s->rotor_angle_rad[i] = th;
        /* an imbalance's force grows with the speed squared */
        const double w = s->vib_ref_rad_s > 0 ? phi / s->vib_ref_rad_s : 0.0;
        const double A = c->vib_accel_m_s2 * w * w, G = c->vib_gyro_rad_s * w * w;
        const double c1 = cos(th), s1 = sin(th), c2 = cos(2 * th), s2 = sin(2 * th);
        a[0] += A * c1;
        a[1] += A * s1;
        a[2] += c->vib_h2 * A * c2;
        g[0] += G * s1;
        g[1] += G * c1;
        g[2] += c->vib_h2 * G * s2;
    }
}

void sensors_sample(sensors_t *s, const plant_t *p, double dt_s, fc_input_t *in)
{
    const sensors_cfg_t *c = &s->cfg;
    double t = p->t_s;
    int faulty = t + 1e-12 >= s->fault_t_s;
    sens_fault_t f = faulty ? s->fault : SENS_FAULT_NONE;

    /* IMU */
    double v_w[3], f_w[3], f_b[3];
    world_velocity(p, v_w);
    const double inv_dt = dt_s > 0 ? 1.0 / dt_s : 0.0; /* one division, not three */
    for (int k = 0; k < 3; k++) f_w[k] = (v_w[k] - s->v_w_prev[k]) * inv_dt;
    f_w[2] += AR_GRAVITY_M_S2;
    memcpy(s->v_w_prev, v_w, sizeof v_w);
    quat_rotate_inv_d(p->x.q_bw, f_w, f_b);
    double vib_g[3] = {0, 0, 0}, vib_a[3] = {0, 0, 0};
    if (c->vib_accel_m_s2 > 0 || c->vib_gyro_rad_s > 0) vibration(s, p, dt_s, vib_g, vib_a);
    for (int k = 0; k < 3; k++) {
        in->gyro_rad_s[k] = (float)(p->x.w_b_rad_s[k] + s->gyro_bias[k] + c->gyro_noise_rad_s * sensors_gauss(s) + vib_g[k]);
        in->accel_m_s2[k] = (float)(f_b[k] + s->accel_bias[k] + c->accel_noise_m_s2 * sensors_gauss(s) + vib_a[k]);
    }
    switch (f) {
    case SENS_FAULT_GYRO_NAN: in->gyro_rad_s[0] = (float)NAN; break;
    case SENS_FAULT_GYRO_RANGE: in->gyro_rad_s[1] = 500.0f; break;
    case SENS_FAULT_GYRO_FROZEN: memcpy(in->gyro_rad_s, s->last_gyro, sizeof s->last_gyro); break;
    case SENS_FAULT_ACCEL_NAN: in->accel_m_s2[2] = (float)NAN; break;
    case SENS_FAULT_ACCEL_FROZEN: memcpy(in->accel_m_s2, s->last_acc, sizeof s->last_acc); break;
    case SENS_FAULT_ACCEL_RANGE: in->accel_m_s2[0] = 2000.0f; break;
    default: break;
    }
    memcpy(s->last_gyro, in->gyro_rad_s, sizeof s->last_gyro);
    memcpy(s->last_acc, in->accel_m_s2, sizeof s->last_acc);

    /* external position (and heading) */
    in->ext_pos_new = 0;
    in->ext_yaw_new = 0;
    in->ext_vel_new = 0;
    if (c->pos_rate_hz > 0 && t + 1e-9 >= s->next_pos_s) {
        s->next_pos_s += 1.0 / c->pos_rate_hz;
        if (f != SENS_FAULT_POS_LOST) {
            in->ext_pos_new = 1;
            for (int k = 0; k < 3; k++)
                in->ext_pos_w_m[k] = (float)(p->x.p_w_m[k] + c->pos_noise_m * sensors_gauss(s));
            if (c->yaw_enabled) {
                double e[3];
                quat_to_euler_zyx_d(p->x.q_bw, e);
                double y = e[2] + c->yaw_noise_rad * sensors_gauss(s);
                const double pi = 3.14159265358979323846;
                if (y > pi) y -= 2 * pi;
                if (y < -pi) y += 2 * pi;
                in->ext_yaw_new = 1;
                in->ext_yaw_rad = (float)y;
            }
        }
    }

    /* rotor-speed telemetry */
    in->rotor_speed_valid = 0;
    int n = p->mp.n_rotors;
    if (c->rotor_rate_hz > 0 && t + 1e-9 >= s->next_rotor_s) {
        s->next_rotor_s += 1.0 / c->rotor_rate_hz;
        /* relative and absolute noise are independent: one number with their
         * summed variance (rel phi)^2 + abs^2 */
        const double rel2 = c->rotor_noise_rel * c->rotor_noise_rel;
        const double abs2 = c->rotor_noise_abs_rad_s * c->rotor_noise_abs_rad_s;
        for (int i = 0; i < n; i++) {
            double phi = p->x.phi_rad_s[i];
            double m = phi + sqrt(rel2 * phi * phi + abs2) * sensors_gauss(s);
            in->rotor_speed_rad_s[i] = (float)(m > 0 ? m : 0);
        }
        in->rotor_speed_valid = n >= 32 ? 0xffffffffu : ((1u << n) - 1u);
    }

    /* battery (a current sensor reads the plant's pack current) */
    in->vbat_v = (float)(p->vcc_v + c->vbat_noise_v * sensors_gauss(s));
    in->ibat_a = (float)p->i_bat_a;
    if (f == SENS_FAULT_VBAT_NAN) in->vbat_v = (float)NAN;
}
