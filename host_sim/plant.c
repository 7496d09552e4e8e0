/* host_sim/plant.c - the plant: model_deriv_d plus switchable extras (plant.h). */
#include <math.h>
#include <string.h>
#include "host_sim/plant.h"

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
 * I_bat this is linear in Vcc and solved exactly, from the two sums
 * s_aa = sum alpha_i^2 and s_aphi = K_t sum alpha_i phi_i. */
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

typedef struct {
    const plant_t *p;
    model_input_d u;
    double rail[AR_MAX_ROTORS]; /* alpha_i K_t (the duties are held over the step) */
    int battery;           /* the rail sags (battery extra on, R_int > 0) */
    double k_bat;          /* R_int / R */
    double inv_rail_den;   /* 1 / (1 + k_bat sum alpha_i^2) */
    int f_ext;             /* an external world force acts (gust) */
    int gyro, drag, rotor_drag;
    double c_rotor, c_body;
} plant_ctx_t;

/* The extras of one RK4 stage state: the rail voltage and the extra body
 * wrench, into c->u. From the rotors they need the rail's sum
 * alpha_i K_t phi_i (plant_battery), the rotors' angular momentum, whose
 * gyroscopic torque on the body is +w x sum_i J phi_i k*_i (DESIGN.md
 * section 3), and the linear rotor drag fd_i = -c_r phi_i P_i (v + w x p_i),
 * P_i = I - k_i k_i^T (the air's in-plane velocity at the hub), with its
 * torque p_i x fd_i. Body drag is -c_b v; the external force is given in
 * the world frame. */
static void plant_extras(plant_ctx_t *c, const model_state_d *x)
{
    const plant_t *p = c->p;
    const model_params_d *mp = &p->mp;
    const double *v = x->v_b_m_s, *w = x->w_b_rad_s;
    double h[3] = {0, 0, 0}, s_rail = 0;
    for (int i = 0; i < mp->n_rotors; i++) {
        double phi = x->phi_rad_s[i];
        s_rail += phi * c->rail[i];
        for (int a = 0; a < 3; a++) h[a] += phi * (mp->j_rotor_kg_m2 * mp->k_tau[i][a]);
    }
    if (c->battery) c->u.vcc_v = (p->v_oc_v + c->k_bat * s_rail) * c->inv_rail_den;

    double f[3] = {0, 0, 0}, tau[3];
    if (c->f_ext) quat_rotate_inv_d(x->q_bw, p->f_ext_w_n, f);
    memcpy(tau, p->tau_ext_b_nm, sizeof tau);
    if (c->gyro) {
        double wxh[3];
        vec3_cross_d(w, h, wxh);
        for (int a = 0; a < 3; a++) tau[a] += wxh[a];
    }
    if (c->drag)
        for (int a = 0; a < 3; a++) f[a] -= c->c_body * v[a];
    if (c->rotor_drag) {
        for (int i = 0; i < mp->n_rotors; i++) {
            const double *r = mp->pos_m[i], *k = mp->k_f[i];
            double air[3], fd[3], rxfd[3];
            vec3_cross_d(w, r, air);
            for (int a = 0; a < 3; a++) air[a] += v[a];
            double along = vec3_dot_d(air, k), sc = -c->c_rotor * x->phi_rad_s[i];
            for (int a = 0; a < 3; a++) {
                fd[a] = sc * (air[a] - along * k[a]);
                f[a] += fd[a];
            }
            vec3_cross_d(r, fd, rxfd);
            for (int a = 0; a < 3; a++) tau[a] += rxfd[a];
        }
    }
    memcpy(c->u.f_ext_b_n, f, sizeof f);
    memcpy(c->u.tau_ext_b_nm, tau, sizeof tau);
}

/* the extras' switches and coefficients from the plant's configuration */
static void extras_switches(plant_ctx_t *c)
{
    const plant_t *p = c->p;
    c->f_ext = p->f_ext_w_n[0] != 0 || p->f_ext_w_n[1] != 0 || p->f_ext_w_n[2] != 0;
    c->gyro = p->ex.gyro;
    c->drag = p->ex.drag;
    c->c_body = p->af.drag_body_n_s_m;
    c->c_rotor = p->af.drag_rotor_coef;
    c->rotor_drag = p->ex.drag && c->c_rotor > 0;
}

void plant_extra_wrench(const plant_t *p, const model_state_d *x, double f_b_n[3], double tau_b_nm[3])
{
    plant_ctx_t c = {.p = p};
    extras_switches(&c);
    plant_extras(&c, x);
    memcpy(f_b_n, c.u.f_ext_b_n, sizeof c.u.f_ext_b_n);
    memcpy(tau_b_nm, c.u.tau_ext_b_nm, sizeof c.u.tau_ext_b_nm);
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
    plant_ctx_t c = {.p = p};
    double s_aa = 0, s_aphi = 0;
    for (int i = 0; i < n; i++) {
        double d = p->duty_esc[i] * p->motor_health[i];
        c.u.duty[i] = d;
        s_aa += d * d;
        s_aphi += d * p->x.phi_rad_s[i];
        c.rail[i] = d * mp->k_t;
    }
    c.u.vcc_v = p->v_oc_v;
    c.battery = p->ex.battery && p->af.battery_r_ohm > 0;
    c.k_bat = c.battery ? p->af.battery_r_ohm * mp->inv_r : 0.0;
    c.inv_rail_den = 1.0 / (1.0 + c.k_bat * s_aa);
    rail_of_sums(p, s_aa, s_aphi * mp->k_t, &p->vcc_v, &p->i_bat_a); /* at the step's start */
    p->energy_j += p->vcc_v * p->i_bat_a * dt_s;

    extras_switches(&c);
    int plain = !p->ex.battery && !p->ex.gyro && !p->ex.drag && !c.f_ext && p->tau_ext_b_nm[0] == 0 &&
                p->tau_ext_b_nm[1] == 0 && p->tau_ext_b_nm[2] == 0;
    if (plain) {
        model_step_rk4_d(mp, &p->x, &c.u, dt_s); /* the seed model alone */
        p->t_s += dt_s;
        return;
    }
    rk4_step_inline_d(model_state_as_array_d(&p->x), model_state_len_d(mp), dt_s, plant_deriv_fn, &c);
    quat_normalize_d(p->x.q_bw);
    for (int i = 0; i < n; i++)
        if (p->x.phi_rad_s[i] < 0) p->x.phi_rad_s[i] = 0;
    p->t_s += dt_s;
}
