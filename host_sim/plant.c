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

/* the extra body wrench: drag, gyroscopic torque, external pushes */
static void plant_extra_wrench(const plant_t *p, const model_state_d *x, double f_b[3],
                               double tau_b[3])
{
    const model_params_d *mp = &p->mp;
    if (p->f_ext_w_n[0] != 0 || p->f_ext_w_n[1] != 0 || p->f_ext_w_n[2] != 0)
        quat_rotate_inv_d(x->q_bw, p->f_ext_w_n, f_b);
    else
        f_b[0] = f_b[1] = f_b[2] = 0;
    memcpy(tau_b, p->tau_ext_b_nm, 3 * sizeof(double));
    if (p->ex.gyro) {
        double h[3] = {0, 0, 0}, wxh[3];
        for (int i = 0; i < mp->n_rotors; i++)
            for (int k = 0; k < 3; k++) h[k] += mp->j_rotor_kg_m2 * x->phi_rad_s[i] * mp->k_tau[i][k];
        vec3_cross_d(x->w_b_rad_s, h, wxh);
        for (int k = 0; k < 3; k++) tau_b[k] += wxh[k];
    }
    if (p->ex.drag) {
        for (int k = 0; k < 3; k++) f_b[k] -= p->af.drag_body_n_s_m * x->v_b_m_s[k];
        double c = p->af.drag_rotor_coef;
        for (int i = 0; c > 0 && i < mp->n_rotors; i++) {
            /* rotor drag opposes the in-plane air velocity at the hub, grows with phi */
            double vr[3], wxp[3];
            vec3_cross_d(x->w_b_rad_s, mp->pos_m[i], wxp);
            for (int k = 0; k < 3; k++) vr[k] = x->v_b_m_s[k] + wxp[k];
            double along = vec3_dot_d(vr, mp->k_f[i]);
            double fd[3], txf[3];
            for (int k = 0; k < 3; k++)
                fd[k] = -c * x->phi_rad_s[i] * (vr[k] - along * mp->k_f[i][k]);
            vec3_cross_d(mp->pos_m[i], fd, txf);
            for (int k = 0; k < 3; k++) { f_b[k] += fd[k]; tau_b[k] += txf[k]; }
        }
    }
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
