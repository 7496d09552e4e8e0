/* host_sim/plant.c - the plant: model_deriv_d plus switchable extras (plant.h). */
#include <math.h>
#include <string.h>
#include "host_sim/plant.h"

static void plant_extras_prepare(plant_t *p);

int plant_extras_parse(const char *list, plant_extras_t *ex)
{
    memset(ex, 0, sizeof *ex);
    if (strcmp(list, "none") == 0 || list[0] == '\0') return 0;
    if (strcmp(list, "all") == 0) {
        ex->battery = ex->esc = ex->gyro = ex->drag = 1;
        return 0;
    }
    const char *s = list;
    while (*s) {
        size_t n = strcspn(s, ",");
        if (n == 7 && strncmp(s, "battery", n) == 0) ex->battery = 1;
        else if (n == 3 && strncmp(s, "esc", n) == 0) ex->esc = 1;
        else if (n == 4 && strncmp(s, "gyro", n) == 0) ex->gyro = 1;
        else if (n == 4 && strncmp(s, "drag", n) == 0) ex->drag = 1;
        else return -1;
        s += n;
        if (*s == ',') s++;
    }
    return 0;
}

int plant_init(plant_t *p, const airframe_t *af, const plant_extras_t *ex)
{
    memset(p, 0, sizeof *p);
    p->af = *af;
    if (model_params_from_airframe_d(&p->mp, af)) return -1;
    if (ex) p->ex = *ex;
    model_state_rest_d(&p->x);
    p->v_oc_v = af->vcc_v;
    p->vcc_v = af->vcc_v;
    for (int i = 0; i < af->n_rotors; i++) p->motor_health[i] = 1.0;
    plant_extras_prepare(p);
    return 0;
}

void plant_set_duty(plant_t *p, const double *duty)
{
    for (int i = 0; i < p->mp.n_rotors; i++) {
        double d = duty[i];
        p->duty_cmd[i] = d > 1.0 ? 1.0 : (d >= 0.0 ? d : 0.0); /* NaN -> 0 */
    }
}

/* Rail voltage under sag. A PWM ESC draws alpha times the motor current, so
 * I_bat = sum alpha_i (Vcc alpha_i - K_t phi_i) / R; with Vcc = V_oc - R_int I_bat
 * this is linear in Vcc and solved exactly. */
static double plant_rail_v(const plant_t *p, const model_state_d *x, const double *duty)
{
    const model_params_d *mp = &p->mp;
    if (!(p->ex.battery && p->af.battery_r_ohm > 0)) return p->v_oc_v;
    double s_aa = 0, s_aphi = 0, k = p->af.battery_r_ohm * mp->inv_r;
    for (int i = 0; i < mp->n_rotors; i++) {
        s_aa += duty[i] * duty[i];
        s_aphi += duty[i] * mp->k_t * x->phi_rad_s[i];
    }
    return (p->v_oc_v + k * s_aphi) / (1.0 + k * s_aa);
}

void plant_battery(const plant_t *p, const model_state_d *x, const double *duty, double *vcc_v,
                   double *i_bat_a)
{
    const model_params_d *mp = &p->mp;
    double vcc = plant_rail_v(p, x, duty);
    double i_bat = 0;
    for (int i = 0; i < mp->n_rotors; i++)
        i_bat += duty[i] * rotor_current_a_d(mp, x->phi_rad_s[i], duty[i], vcc);
    *vcc_v = vcc;
    *i_bat_a = i_bat;
}

/* Per-airframe constants of the extras, worked out once (plant_init): the
 * rotor's angular momentum per rad/s, J k*_i; and, when every rotor has the
 * same axis k (a flat frame), the rotor drag in summed form. Rotor drag is
 * fd_i = -c phi_i P (v + w x p_i) with P = I - k k^T (the in-plane part of
 * the air velocity at the hub) and its torque p_i x fd_i; summed over the
 * rotors, with Phi = sum phi_i and S = sum phi_i p_i:
 *   F   = -c P (Phi v + w x S)
 *   tau = -c (S x P v + M w),  M = sum phi_i M_i,  M_i = -[p_i]x P [p_i]x
 * (p x P (w x p) = -[p]x P [p]x w; M_i is symmetric: 6 numbers a rotor). */
static void plant_extras_prepare(plant_t *p)
{
    const model_params_d *mp = &p->mp;
    for (int i = 0; i < mp->n_rotors; i++)
        for (int a = 0; a < 3; a++) p->gyro_jk[i][a] = mp->j_rotor_kg_m2 * mp->k_tau[i][a];
    p->drag_common_axis = mp->n_rotors > 0;
    for (int i = 1; i < mp->n_rotors; i++)
        for (int a = 0; a < 3; a++)
            if (mp->k_f[i][a] != mp->k_f[0][a]) p->drag_common_axis = 0;
    if (!p->drag_common_axis) return;
    const double *k = mp->k_f[0];
    double P[3][3];
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) P[a][b] = (a == b ? 1.0 : 0.0) - k[a] * k[b];
    for (int i = 0; i < mp->n_rotors; i++) {
        const double *r = mp->pos_m[i];
        double X[3][3] = {{0, -r[2], r[1]}, {r[2], 0, -r[0]}, {-r[1], r[0], 0}}, PX[3][3], M[3][3];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                double acc = 0;
                for (int m = 0; m < 3; m++) acc += P[a][m] * X[m][b];
                PX[a][b] = acc;
            }
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                double acc = 0;
                for (int m = 0; m < 3; m++) acc += X[a][m] * PX[m][b];
                M[a][b] = -acc;
            }
        double *d = p->drag_m[i];
        d[0] = M[0][0]; d[1] = M[0][1]; d[2] = M[0][2]; d[3] = M[1][1]; d[4] = M[1][2]; d[5] = M[2][2];
    }
}

/* the extra body wrench: drag, gyroscopic torque, external pushes; one pass
 * over the rotors for both per-rotor extras, written out per component (it
 * runs in every RK4 stage) */
static void plant_extra_wrench(const plant_t *p, const model_state_d *x, double f_b[3],
                               double tau_b[3])
{
    const model_params_d *mp = &p->mp;
    double fx = 0, fy = 0, fz = 0;
    if (p->f_ext_w_n[0] != 0 || p->f_ext_w_n[1] != 0 || p->f_ext_w_n[2] != 0) {
        double fe[3];
        quat_rotate_inv_d(x->q_bw, p->f_ext_w_n, fe);
        fx = fe[0]; fy = fe[1]; fz = fe[2];
    }
    double tx = p->tau_ext_b_nm[0], ty = p->tau_ext_b_nm[1], tz = p->tau_ext_b_nm[2];
    const double vx = x->v_b_m_s[0], vy = x->v_b_m_s[1], vz = x->v_b_m_s[2];
    const double wx = x->w_b_rad_s[0], wy = x->w_b_rad_s[1], wz = x->w_b_rad_s[2];
    int gyro = p->ex.gyro, drag = p->ex.drag;
    double c = drag ? p->af.drag_rotor_coef : 0.0;
    int rotor_drag = c > 0;
    if (drag) {
        double cb = p->af.drag_body_n_s_m;
        fx -= cb * vx; fy -= cb * vy; fz -= cb * vz;
    }
    if (rotor_drag && p->drag_common_axis) {
        const double *k = mp->k_f[0];
        double phs = 0, sx = 0, sy = 0, sz = 0, m[6] = {0, 0, 0, 0, 0, 0};
        double h0 = 0, h1 = 0, h2 = 0;
        for (int i = 0; i < mp->n_rotors; i++) {
            double phi = x->phi_rad_s[i];
            const double *r = mp->pos_m[i], *mi = p->drag_m[i];
            phs += phi;
            sx += phi * r[0]; sy += phi * r[1]; sz += phi * r[2];
            for (int j = 0; j < 6; j++) m[j] += phi * mi[j];
            if (gyro) {
                h0 += phi * p->gyro_jk[i][0];
                h1 += phi * p->gyro_jk[i][1];
                h2 += phi * p->gyro_jk[i][2];
            }
        }
        /* a = Phi v + w x S, then F = -c P a (P y = y - (y . k) k) */
        double ax = phs * vx + (wy * sz - wz * sy);
        double ay = phs * vy + (wz * sx - wx * sz);
        double az = phs * vz + (wx * sy - wy * sx);
        double ka = ax * k[0] + ay * k[1] + az * k[2], kv = vx * k[0] + vy * k[1] + vz * k[2];
        fx -= c * (ax - ka * k[0]); fy -= c * (ay - ka * k[1]); fz -= c * (az - ka * k[2]);
        double px = vx - kv * k[0], py = vy - kv * k[1], pz = vz - kv * k[2];
        tx -= c * ((sy * pz - sz * py) + m[0] * wx + m[1] * wy + m[2] * wz);
        ty -= c * ((sz * px - sx * pz) + m[1] * wx + m[3] * wy + m[4] * wz);
        tz -= c * ((sx * py - sy * px) + m[2] * wx + m[4] * wy + m[5] * wz);
        if (gyro) {
            tx += wy * h2 - wz * h1;
            ty += wz * h0 - wx * h2;
            tz += wx * h1 - wy * h0;
        }
    } else if (gyro || rotor_drag) {
        double h0 = 0, h1 = 0, h2 = 0;
        for (int i = 0; i < mp->n_rotors; i++) {
            double phi = x->phi_rad_s[i];
            if (gyro) {
                h0 += phi * p->gyro_jk[i][0];
                h1 += phi * p->gyro_jk[i][1];
                h2 += phi * p->gyro_jk[i][2];
            }
            if (rotor_drag) {
                /* rotor drag opposes the in-plane air velocity at the hub, grows with phi */
                const double *r = mp->pos_m[i], *k = mp->k_f[i];
                double ax = vx + (wy * r[2] - wz * r[1]);
                double ay = vy + (wz * r[0] - wx * r[2]);
                double az = vz + (wx * r[1] - wy * r[0]);
                double along = ax * k[0] + ay * k[1] + az * k[2], s = -c * phi;
                double dx = s * (ax - along * k[0]), dy = s * (ay - along * k[1]), dz = s * (az - along * k[2]);
                fx += dx; fy += dy; fz += dz;
                tx += r[1] * dz - r[2] * dy;
                ty += r[2] * dx - r[0] * dz;
                tz += r[0] * dy - r[1] * dx;
            }
        }
        if (gyro) { /* + w x h */
            tx += wy * h2 - wz * h1;
            ty += wz * h0 - wx * h2;
            tz += wx * h1 - wy * h0;
        }
    }
    f_b[0] = fx; f_b[1] = fy; f_b[2] = fz;
    tau_b[0] = tx; tau_b[1] = ty; tau_b[2] = tz;
}

typedef struct {
    const plant_t *p;
    model_input_d u;
} plant_ctx_t;

static void plant_deriv_fn(void *ctx, const double *xa, double *xdot)
{
    plant_ctx_t *c = ctx;
    const model_state_d *x = (const model_state_d *)(const void *)xa;
    if (c->p->ex.battery) c->u.vcc_v = plant_rail_v(c->p, x, c->u.duty);
    plant_extra_wrench(c->p, x, c->u.f_ext_b_n, c->u.tau_ext_b_nm);
    model_deriv_d(&c->p->mp, x, &c->u, (model_state_d *)(void *)xdot);
}

void plant_step(plant_t *p, double dt_s)
{
    const model_params_d *mp = &p->mp;
    int n = mp->n_rotors;
    if (!p->ex.esc || p->af.esc_rate_hz <= 0 || p->t_s + 1e-12 >= p->esc_next_update_s) {
        for (int i = 0; i < n; i++) {
            double d = p->duty_cmd[i];
            if (p->ex.esc && p->af.esc_resolution > 0)
                d = floor(d * p->af.esc_resolution + 0.5) / p->af.esc_resolution;
            p->duty_esc[i] = d;
        }
        if (p->ex.esc && p->af.esc_rate_hz > 0) {
            double period = 1.0 / p->af.esc_rate_hz;
            while (p->esc_next_update_s <= p->t_s + 1e-12) p->esc_next_update_s += period;
        }
    }
    plant_ctx_t c;
    memset(&c, 0, sizeof c);
    c.p = p;
    for (int i = 0; i < n; i++) c.u.duty[i] = p->duty_esc[i] * p->motor_health[i];
    c.u.vcc_v = p->v_oc_v;

    plant_battery(p, &p->x, c.u.duty, &p->vcc_v, &p->i_bat_a);
    p->energy_j += p->vcc_v * p->i_bat_a * dt_s;

    int plain = !p->ex.battery && !p->ex.gyro && !p->ex.drag && p->f_ext_w_n[0] == 0 &&
                p->f_ext_w_n[1] == 0 && p->f_ext_w_n[2] == 0 && p->tau_ext_b_nm[0] == 0 &&
                p->tau_ext_b_nm[1] == 0 && p->tau_ext_b_nm[2] == 0;
    if (plain) {
        model_step_rk4_d(mp, &p->x, &c.u, dt_s); /* the seed model alone */
        p->t_s += dt_s;
        return;
    }
    rk4_step_d(model_state_as_array_d(&p->x), model_state_len_d(mp), dt_s, plant_deriv_fn, &c);
    quat_normalize_d(p->x.q_bw);
    for (int i = 0; i < n; i++)
        if (p->x.phi_rad_s[i] < 0) p->x.phi_rad_s[i] = 0;
    p->t_s += dt_s;
}
