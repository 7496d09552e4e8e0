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

/* Rail voltage and battery current. A PWM ESC draws alpha times the motor
 * current, so I_bat = sum alpha_i (Vcc alpha_i - K_t phi_i) / R
 * = (Vcc sum alpha_i^2 - K_t sum alpha_i phi_i) / R; with Vcc = V_oc - R_int
 * I_bat this is linear in Vcc and solved exactly. The two sums serve both. */
/* the rail and the pack current from the sums sum alpha_i^2 and K_t sum alpha_i phi_i */
static void rail_of_sums(const plant_t *p, double s_aa, double s_aphi, double *vcc_v, double *i_bat_a)
{
    const model_params_d *mp = &p->mp;
    double vcc = p->v_oc_v;
    if (p->ex.battery && p->af.battery_r_ohm > 0) {
        double k = p->af.battery_r_ohm * mp->inv_r;
        vcc = (p->v_oc_v + k * s_aphi) / (1.0 + k * s_aa);
    }
    *vcc_v = vcc;
    *i_bat_a = (vcc * s_aa - s_aphi) * mp->inv_r;
}

void plant_battery(const plant_t *p, const model_state_d *x, const double *duty, double *vcc_v,
                   double *i_bat_a)
{
    double s_aa = 0, s_aphi = 0;
    for (int i = 0; i < p->mp.n_rotors; i++) {
        s_aa += duty[i] * duty[i];
        s_aphi += duty[i] * x->phi_rad_s[i];
    }
    rail_of_sums(p, s_aa, s_aphi * p->mp.k_t, vcc_v, i_bat_a);
}

/* The extras in every RK4 stage. Everything they need from the rotors is
 * linear in the speeds phi_i: the rail voltage's sum alpha_i K_t phi_i, the
 * rotors' angular momentum sum J k*_i phi_i, and (for a frame whose rotors
 * share one axis k) the rotor drag. Rotor drag is fd_i = -c phi_i P (v + w x
 * p_i), P = I - k k^T (the in-plane air velocity at the hub), with torque
 * p_i x fd_i; summed, with Phi = sum phi_i and S = sum phi_i p_i:
 *   F   = -c P (Phi v + w x S)
 *   tau = -c (S x P v + M w),  M = sum phi_i M_i,  M_i = -[p_i]x P [p_i]x
 * (p x P (w x p) = -[p]x P [p]x w; M_i is symmetric: 6 numbers). So each
 * stage takes one pass sum_i phi_i C_i over a table of per-rotor
 * coefficients C_i (PLANT_C_*), worked out at plant_init, the rail column
 * alpha_i K_t once per step. Frames with differing axes sum their rotor
 * drag rotor by rotor. */
enum {
    PLANT_C_PHI = 0,   /* 1: Phi */
    PLANT_C_S = 1,     /* p_i: S (3) */
    PLANT_C_M = 4,     /* M_i: xx xy xz yy yz zz (6) */
    PLANT_C_H = 10,    /* J k*_i: angular momentum (3) */
    PLANT_C_RAIL = 13  /* alpha_i K_t (this step's duty) */
};

static void plant_extras_prepare(plant_t *p)
{
    const model_params_d *mp = &p->mp;
    memset(p->coef, 0, sizeof p->coef);
    p->drag_common_axis = mp->n_rotors > 0;
    for (int i = 1; i < mp->n_rotors; i++)
        for (int a = 0; a < 3; a++)
            if (mp->k_f[i][a] != mp->k_f[0][a]) p->drag_common_axis = 0;
    const double *k = mp->k_f[0];
    double P[3][3];
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) P[a][b] = (a == b ? 1.0 : 0.0) - k[a] * k[b];
    for (int i = 0; i < mp->n_rotors; i++) {
        double *ci = p->coef[i];
        for (int a = 0; a < 3; a++) ci[PLANT_C_H + a] = mp->j_rotor_kg_m2 * mp->k_tau[i][a];
        if (!p->drag_common_axis) continue;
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
        ci[PLANT_C_PHI] = 1.0;
        for (int a = 0; a < 3; a++) ci[PLANT_C_S + a] = r[a];
        double *d = &ci[PLANT_C_M];
        d[0] = M[0][0]; d[1] = M[0][1]; d[2] = M[0][2]; d[3] = M[1][1]; d[4] = M[1][2]; d[5] = M[2][2];
    }
    p->drag_axis_z = p->drag_common_axis && k[0] == 0 && k[1] == 0 && k[2] == 1;
    p->drag_flat = p->drag_axis_z;
    for (int i = 0; i < mp->n_rotors; i++) p->drag_flat &= mp->pos_m[i][2] == 0;
    p->flat6 = p->drag_flat && mp->axes_z;
    for (int i = 0; i < mp->n_rotors; i++) {
        const double *ci = p->coef[i];
        double *c6 = p->coef6[i];
        c6[0] = ci[PLANT_C_PHI]; c6[1] = ci[PLANT_C_S]; c6[2] = ci[PLANT_C_S + 1];
        c6[3] = ci[PLANT_C_M + 5]; c6[4] = ci[PLANT_C_H + 2]; c6[5] = ci[PLANT_C_RAIL];
    }
}

typedef struct {
    const plant_t *p;
    model_input_d u;
    int battery;           /* the rail sags (battery extra on, R_int > 0) */
    double k_bat;          /* R_int / R */
    double rail_den;       /* 1 + k_bat sum alpha_i^2 (the duties are held over the step) */
    double inv_rail_den;   /* its inverse: a product per stage, not a division */
    int f_ext;             /* an external world force acts (gust) */
    int gyro, drag, rotor_drag_common, rotor_drag_each;
    double c_rotor, c_body;
} plant_ctx_t;

/* s = sum_i phi_i C_i over the n rotors */
static inline void coef_sums(const plant_t *p, const model_state_d *x, const int n, double s[PLANT_NCOEF])
{
    for (int m = 0; m < PLANT_NCOEF; m++) s[m] = 0;
    for (int i = 0; i < n; i++) {
        double phi = x->phi_rad_s[i];
        const double *ci = p->coef[i];
        for (int m = 0; m < PLANT_NCOEF; m++) s[m] += phi * ci[m];
    }
}

/* the extra body wrench (drag, gyroscopic torque, external pushes) and the
 * rail voltage of one stage state, into c->u */
static void plant_extras(plant_ctx_t *c, const model_state_d *x)
{
    const plant_t *p = c->p;
    const model_params_d *mp = &p->mp;
    double s[PLANT_NCOEF];
    if (p->flat6) { /* only the six columns the flat paths below read */
        double a[6] = {0, 0, 0, 0, 0, 0};
        for (int i = 0; i < mp->n_rotors; i++) {
            double phi = x->phi_rad_s[i];
            const double *ci = p->coef6[i];
            for (int m = 0; m < 6; m++) a[m] += phi * ci[m];
        }
        s[PLANT_C_PHI] = a[0]; s[PLANT_C_S] = a[1]; s[PLANT_C_S + 1] = a[2];
        s[PLANT_C_M + 5] = a[3]; s[PLANT_C_H + 2] = a[4]; s[PLANT_C_RAIL] = a[5];
    } else {
        switch (mp->n_rotors) { /* a constant count unrolls the sum */
        case 4: coef_sums(p, x, 4, s); break;
        case 6: coef_sums(p, x, 6, s); break;
        case 8: coef_sums(p, x, 8, s); break;
        default: coef_sums(p, x, mp->n_rotors, s); break;
        }
    }
    if (c->battery) c->u.vcc_v = (p->v_oc_v + c->k_bat * s[PLANT_C_RAIL]) * c->inv_rail_den;

    double fx = 0, fy = 0, fz = 0;
    if (c->f_ext) {
        double fe[3];
        quat_rotate_inv_d(x->q_bw, p->f_ext_w_n, fe);
        fx = fe[0]; fy = fe[1]; fz = fe[2];
    }
    double tx = p->tau_ext_b_nm[0], ty = p->tau_ext_b_nm[1], tz = p->tau_ext_b_nm[2];
    const double vx = x->v_b_m_s[0], vy = x->v_b_m_s[1], vz = x->v_b_m_s[2];
    const double wx = x->w_b_rad_s[0], wy = x->w_b_rad_s[1], wz = x->w_b_rad_s[2];
    if (c->gyro && mp->axes_z) { /* + w x h, h = (0, 0, h_z) (the same numbers) */
        const double hz = s[PLANT_C_H + 2];
        tx += wy * hz;
        ty -= wx * hz;
    } else if (c->gyro) { /* + w x h */
        const double *h = &s[PLANT_C_H];
        tx += wy * h[2] - wz * h[1];
        ty += wz * h[0] - wx * h[2];
        tz += wx * h[1] - wy * h[0];
    }
    if (c->drag) {
        double cb = c->c_body;
        fx -= cb * vx; fy -= cb * vy; fz -= cb * vz;
    }
    double cr = c->c_rotor;
    if (c->rotor_drag_common && p->drag_flat) {
        /* the form below with S_z = 0 and M = diag(0, 0, M_zz): the in-plane
         * torque is zero (the same numbers) */
        double phs = s[PLANT_C_PHI], sx = s[PLANT_C_S], sy = s[PLANT_C_S + 1];
        fx -= cr * (phs * vx - wz * sy);
        fy -= cr * (phs * vy + wz * sx);
        tz -= cr * ((sx * vy - sy * vx) + s[PLANT_C_M + 5] * wz);
    } else if (c->rotor_drag_common && p->drag_axis_z) {
        /* the common-axis form below with k = (0, 0, 1): P y = (y_x, y_y, 0)
         * (the same numbers: the terms dropped are exact zeros) */
        const double *m = &s[PLANT_C_M];
        double phs = s[PLANT_C_PHI], sx = s[PLANT_C_S], sy = s[PLANT_C_S + 1], sz = s[PLANT_C_S + 2];
        double ax = phs * vx + (wy * sz - wz * sy);
        double ay = phs * vy + (wz * sx - wx * sz);
        fx -= cr * ax; fy -= cr * ay;
        tx -= cr * ((-(sz * vy)) + m[0] * wx + m[1] * wy + m[2] * wz);
        ty -= cr * ((sz * vx) + m[1] * wx + m[3] * wy + m[4] * wz);
        tz -= cr * ((sx * vy - sy * vx) + m[2] * wx + m[4] * wy + m[5] * wz);
    } else if (c->rotor_drag_common) {
        const double *k = mp->k_f[0], *m = &s[PLANT_C_M];
        double phs = s[PLANT_C_PHI], sx = s[PLANT_C_S], sy = s[PLANT_C_S + 1], sz = s[PLANT_C_S + 2];
        /* a = Phi v + w x S, then F = -c P a (P y = y - (y . k) k) */
        double ax = phs * vx + (wy * sz - wz * sy);
        double ay = phs * vy + (wz * sx - wx * sz);
        double az = phs * vz + (wx * sy - wy * sx);
        double ka = ax * k[0] + ay * k[1] + az * k[2], kv = vx * k[0] + vy * k[1] + vz * k[2];
        fx -= cr * (ax - ka * k[0]); fy -= cr * (ay - ka * k[1]); fz -= cr * (az - ka * k[2]);
        double px = vx - kv * k[0], py = vy - kv * k[1], pz = vz - kv * k[2];
        tx -= cr * ((sy * pz - sz * py) + m[0] * wx + m[1] * wy + m[2] * wz);
        ty -= cr * ((sz * px - sx * pz) + m[1] * wx + m[3] * wy + m[4] * wz);
        tz -= cr * ((sx * py - sy * px) + m[2] * wx + m[4] * wy + m[5] * wz);
    } else if (c->rotor_drag_each) {
        for (int i = 0; i < mp->n_rotors; i++) {
            const double *r = mp->pos_m[i], *k = mp->k_f[i];
            double ax = vx + (wy * r[2] - wz * r[1]);
            double ay = vy + (wz * r[0] - wx * r[2]);
            double az = vz + (wx * r[1] - wy * r[0]);
            double along = ax * k[0] + ay * k[1] + az * k[2], sc = -cr * x->phi_rad_s[i];
            double dx = sc * (ax - along * k[0]), dy = sc * (ay - along * k[1]), dz = sc * (az - along * k[2]);
            fx += dx; fy += dy; fz += dz;
            tx += r[1] * dz - r[2] * dy;
            ty += r[2] * dx - r[0] * dz;
            tz += r[0] * dy - r[1] * dx;
        }
    }
    c->u.f_ext_b_n[0] = fx; c->u.f_ext_b_n[1] = fy; c->u.f_ext_b_n[2] = fz;
    c->u.tau_ext_b_nm[0] = tx; c->u.tau_ext_b_nm[1] = ty; c->u.tau_ext_b_nm[2] = tz;
}

static void plant_deriv_fn(void *ctx, const double *xa, double *xdot)
{
    plant_ctx_t *c = ctx;
    const model_state_d *x = (const model_state_d *)(const void *)xa;
    plant_extras(c, x);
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
    /* the duties the motors see, and their sums for the rail (once per step:
     * they are held over it) */
    plant_ctx_t c;
    c.p = p;
    double s_aa = 0, s_aphi = 0;
    for (int i = 0; i < n; i++) {
        double d = p->duty_esc[i] * p->motor_health[i];
        c.u.duty[i] = d;
        s_aa += d * d;
        s_aphi += d * p->x.phi_rad_s[i];
        p->coef[i][PLANT_C_RAIL] = p->coef6[i][5] = d * mp->k_t;
    }
    c.u.vcc_v = p->v_oc_v;
    c.battery = p->ex.battery && p->af.battery_r_ohm > 0;
    c.k_bat = c.battery ? p->af.battery_r_ohm * mp->inv_r : 0.0;
    c.rail_den = 1.0 + c.k_bat * s_aa;
    c.inv_rail_den = 1.0 / c.rail_den;
    rail_of_sums(p, s_aa, s_aphi * mp->k_t, &p->vcc_v, &p->i_bat_a); /* at the step's start */
    p->energy_j += p->vcc_v * p->i_bat_a * dt_s;

    c.f_ext = p->f_ext_w_n[0] != 0 || p->f_ext_w_n[1] != 0 || p->f_ext_w_n[2] != 0;
    int plain = !p->ex.battery && !p->ex.gyro && !p->ex.drag && !c.f_ext && p->tau_ext_b_nm[0] == 0 &&
                p->tau_ext_b_nm[1] == 0 && p->tau_ext_b_nm[2] == 0;
    if (plain) {
        for (int k = 0; k < 3; k++) c.u.f_ext_b_n[k] = c.u.tau_ext_b_nm[k] = 0.0;
        model_step_rk4_d(mp, &p->x, &c.u, dt_s); /* the seed model alone */
        p->t_s += dt_s;
        return;
    }
    c.gyro = p->ex.gyro;
    c.drag = p->ex.drag;
    c.c_body = p->af.drag_body_n_s_m;
    c.c_rotor = p->af.drag_rotor_coef;
    int rotor_drag = p->ex.drag && c.c_rotor > 0;
    c.rotor_drag_common = rotor_drag && p->drag_common_axis;
    c.rotor_drag_each = rotor_drag && !p->drag_common_axis;
    double *xa = model_state_as_array_d(&p->x);
    switch (n) { /* a constant state length unrolls the stage updates */
    case 4: rk4_step_inline_d(xa, AR_STATE_BASE + 4, dt_s, plant_deriv_fn, &c); break;
    case 6: rk4_step_inline_d(xa, AR_STATE_BASE + 6, dt_s, plant_deriv_fn, &c); break;
    case 8: rk4_step_inline_d(xa, AR_STATE_BASE + 8, dt_s, plant_deriv_fn, &c); break;
    default: rk4_step_inline_d(xa, model_state_len_d(mp), dt_s, plant_deriv_fn, &c); break;
    }
    quat_normalize_d(p->x.q_bw);
    for (int i = 0; i < n; i++)
        if (p->x.phi_rad_s[i] < 0) p->x.phi_rad_s[i] = 0;
    p->t_s += dt_s;
}
