/* host_sim/scenarios.c - the fly scenarios and their metrics (scenarios.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/scenarios.h"
#include "host_sim/scenarios_rc.h"

#define DEG (3.14159265358979323846 / 180.0)
#define PI_D 3.14159265358979323846

/* ---- helpers shared by the scenarios ---- */

static void item(scen_run_t *r, const char *name, double value, const char *unit)
{
    scen_result_t *res = r->res;
    if (res->n_items >= SCEN_MAX_ITEMS) return;
    scen_item_t *it = &res->items[res->n_items++];
    snprintf(it->name, sizeof it->name, "%s", name);
    snprintf(it->unit, sizeof it->unit, "%s", unit);
    it->value = value;
}

void scen_add_item(scen_run_t *r, const char *name, double value, const char *unit) { item(r, name, value, unit); }

double scen_item(const scen_result_t *r, const char *name)
{
    for (int i = 0; i < r->n_items; i++)
        if (strcmp(r->items[i].name, name) == 0) return r->items[i].value;
    return NAN;
}

static fc_cmd_t *cmd_of(scen_run_t *r) { return &r->s->in.cmd; }

/* disarmed until SCEN_T_ARM, then armed; (0,0,0) until take-off, then (0,0,H0) */
static void base_cmd(scen_run_t *r, double t)
{
    fc_cmd_t *c = cmd_of(r);
    c->link_alive = 1;
    c->mode = FC_MODE_POSITION;
    c->waypoint = 1;
    c->arm = t >= SCEN_T_ARM;
    c->use_q = 0;
    c->q_bw[0] = 1.0f; c->q_bw[1] = c->q_bw[2] = c->q_bw[3] = 0.0f;
    c->yaw_rad = 0.0f;
    memset(c->v_w_m_s, 0, sizeof c->v_w_m_s);
    memset(c->a_w_m_s2, 0, sizeof c->a_w_m_s2);
    c->p_w_m[0] = c->p_w_m[1] = 0.0f;
    c->p_w_m[2] = t >= SCEN_T_TAKEOFF ? (float)SCEN_H0 : 0.0f;
}

static void set_p(scen_run_t *r, double x, double y, double z)
{
    fc_cmd_t *c = cmd_of(r);
    c->p_w_m[0] = (float)x; c->p_w_m[1] = (float)y; c->p_w_m[2] = (float)z;
}

static int at(double t, double t_event, double dt) { return t >= t_event - 1e-9 && t < t_event + dt - 1e-9; }

static void settle_kind(scen_run_t *r, int k, int kind)
{
    r->st_kind[k] = kind;
    if (k >= r->n_st) r->n_st = k + 1;
}

static void settle_pos(scen_run_t *r, int k, double t, double x, double y, double z, double tol)
{
    double p[3] = {x, y, z};
    settle_begin(&r->st[k], t, p, 3, tol);
    settle_kind(r, k, SETTLE_POS);
}

static double hover_throttle(scen_run_t *r, double tilt_rad)
{
    const fc_t *fc = &r->s->loop.fc;
    return fc->mix.mp.mass_kg * AR_GRAVITY_M_S2 / (fc->act.thrust_max_n * cos(tilt_rad));
}

static void quat_roll(double roll, double q[4])
{
    q[0] = cos(0.5 * roll); q[1] = sin(0.5 * roll); q[2] = 0.0; q[3] = 0.0;
}

static double horiz_dist(const double p[3], double x, double y)
{
    return sqrt((p[0] - x) * (p[0] - x) + (p[1] - y) * (p[1] - y));
}

/* ---- the scenarios ---- */

static void hover_tick(scen_run_t *r, double t) { base_cmd(r, t); }
static void hover_finish(scen_run_t *r) { (void)r; }

static void tl_tick(scen_run_t *r, double t)
{
    double dt = r->s->cfg.dt_s;
    base_cmd(r, t);
    if (t >= SCEN_T_TAKEOFF) set_p(r, 0, 0, 1.5);
    if (at(t, SCEN_T_TAKEOFF, dt)) settle_pos(r, 0, t, 0, 0, 1.5, 0.1);
    if (t >= 8.0) set_p(r, 0, 0, 0);
    if (at(t, 8.0, dt)) {
        r->v[2] = settle_time(&r->st[0], dt);
        settle_end(&r->st[0]);
        settle_pos(r, 1, t, 0, 0, 0, 0.05);
        r->v[1] = 0;
    }
    if (t >= 13.0) cmd_of(r)->arm = 0;
    /* touchdown speed: the sink rate in the period before the floor first
     * holds the vehicle after 8 s (v[3]: last sink rate, v[4]: touched) */
    const model_state_d *x = &r->s->plant.x;
    double vw[3];
    quat_rotate_d(x->q_bw, x->v_b_m_s, vw);
    if (t > 8.0 && r->s->on_ground && r->v[4] == 0) { r->v[1] = r->v[3]; r->v[4] = 1; }
    r->v[3] = -vw[2];
}

static void tl_finish(scen_run_t *r)
{
    double dt = r->s->cfg.dt_s;
    item(r, "takeoff_settle_s", r->st[0].active ? settle_time(&r->st[0], dt) : r->v[2], "s");
    item(r, "land_settle_s", settle_time(&r->st[1], dt), "s");
    item(r, "touchdown_speed_m_s", r->v[1], "m/s");
    item(r, "final_z_m", r->s->plant.x.p_w_m[2], "m");
}

/* a 3-D square: (2,0,1) (2,2,2) (0,2,2) (0,0,1), SCEN_WP_HOLD s each */
#define SCEN_WP_HOLD 6.0
static const double WP[4][3] = {{2, 0, 1}, {2, 2, 2}, {0, 2, 2}, {0, 0, 1}};

static void wp_tick(scen_run_t *r, double t)
{
    double dt = r->s->cfg.dt_s;
    base_cmd(r, t);
    for (int i = 0; i < 4; i++) {
        double t_i = SCEN_T0 + SCEN_WP_HOLD * i;
        if (t >= t_i) set_p(r, WP[i][0], WP[i][1], WP[i][2]);
        if (at(t, t_i, dt)) {
            if (i > 0) {
                r->v[i - 1] = settle_time(&r->st[i - 1], dt);
                r->v[4 + i - 1] = r->st[i - 1].err_last;
                settle_end(&r->st[i - 1]);
            }
            settle_pos(r, i, t, WP[i][0], WP[i][1], WP[i][2], 0.1);
            r->v[8 + i] = 1; /* started */
        }
    }
}

static void wp_finish(scen_run_t *r)
{
    double dt = r->s->cfg.dt_s, worst_settle = 0.0, worst_err = 0.0;
    int all = 1;
    for (int i = 0; i < 4; i++) {
        double ts, err;
        if (r->st[i].active) { ts = settle_time(&r->st[i], dt); err = r->st[i].err_last; }
        else { ts = r->v[i]; err = r->v[4 + i]; }
        if (r->v[8 + i] == 0) { ts = -1; err = NAN; } /* run too short to reach it */
        char name[40];
        snprintf(name, sizeof name, "wp%d_settle_s", i + 1);
        item(r, name, ts, "s");
        snprintf(name, sizeof name, "wp%d_err_m", i + 1);
        item(r, name, err, "m");
        if (ts < 0) all = 0;
        if (ts > worst_settle) worst_settle = ts;
        if (!(err <= worst_err)) worst_err = err;
    }
    item(r, "settle_max_s", all ? worst_settle : -1.0, "s");
    item(r, "reach_err_max_m", worst_err, "m");
}

/* figure eight: x = A sin(th), y = A/2 sin(2 th), A = 1.5 m, 10 s a lap once
 * up to speed; the phase rate th' ramps from 0 to w over F8_RAMP s (a
 * raised cosine) so the reference starts at rest. Metrics from the end of
 * the ramp. */
#define F8_A 1.5
#define F8_PERIOD 10.0
#define F8_RAMP 3.0

static void f8_tick(scen_run_t *r, double t)
{
    base_cmd(r, t);
    r->t_meas0 = SCEN_T0 + F8_RAMP;
    if (t < SCEN_T0) return;
    fc_cmd_t *c = cmd_of(r);
    double w = 2 * PI_D / F8_PERIOD, tt = t - SCEN_T0, th, thd, thdd;
    if (tt < F8_RAMP) {
        double k = PI_D / F8_RAMP;
        th = w * (0.5 * tt - sin(k * tt) / (2 * k));
        thd = 0.5 * w * (1 - cos(k * tt));
        thdd = 0.5 * w * k * sin(k * tt);
    } else {
        th = w * (tt - 0.5 * F8_RAMP);
        thd = w;
        thdd = 0.0;
    }
    double s1 = sin(th), c1 = cos(th), s2 = sin(2 * th), c2 = cos(2 * th);
    c->waypoint = 0;
    set_p(r, F8_A * s1, 0.5 * F8_A * s2, SCEN_H0);
    c->v_w_m_s[0] = (float)(F8_A * c1 * thd);
    c->v_w_m_s[1] = (float)(F8_A * c2 * thd);
    c->a_w_m_s2[0] = (float)(-F8_A * s1 * thd * thd + F8_A * c1 * thdd);
    c->a_w_m_s2[1] = (float)(-2.0 * F8_A * s2 * thd * thd + F8_A * c2 * thdd);
}

static void f8_finish(scen_run_t *r) { (void)r; }

/* position step of 1 m (setpoint, not waypoint), then a 10 deg roll step in attitude mode */
static void step_tick(scen_run_t *r, double t)
{
    double dt = r->s->cfg.dt_s;
    base_cmd(r, t);
    fc_cmd_t *c = cmd_of(r);
    const double *p = r->s->plant.x.p_w_m;
    if (t >= SCEN_T0) { set_p(r, 1, 0, SCEN_H0); c->waypoint = 0; }
    if (at(t, SCEN_T0, dt)) { settle_pos(r, 0, t, 1, 0, SCEN_H0, 0.05); r->v[0] = 0; }
    if (t >= SCEN_T0 && t < 12.0 && p[0] - 1.0 > r->v[0]) r->v[0] = p[0] - 1.0;
    if (t >= 12.0 && t < 13.0) {
        if (at(t, 12.0, dt)) {
            r->v[1] = settle_time(&r->st[0], dt);
            settle_end(&r->st[0]);
            quat_roll(10.0 * DEG, r->q_cmd);
            double zero = 0.0;
            settle_begin(&r->st[1], t, &zero, 1, 1.0 * DEG);
            settle_kind(r, 1, SETTLE_ATT);
        }
        c->mode = FC_MODE_ATTITUDE;
        for (int k = 0; k < 4; k++) c->q_bw[k] = (float)r->q_cmd[k];
        c->throttle = (float)hover_throttle(r, 10.0 * DEG);
    }
    if (at(t, 13.0, dt)) { r->v[2] = settle_time(&r->st[1], dt); r->v[3] = r->st[1].err_last; settle_end(&r->st[1]); }
    if (t >= 13.0) { c->waypoint = 1; set_p(r, 1, 0, SCEN_H0); }
}

static void step_finish(scen_run_t *r)
{
    item(r, "pos_step_settle_s", r->v[1], "s");
    item(r, "pos_step_overshoot_m", r->v[0], "m");
    item(r, "att_step_settle_s", r->v[2], "s");
    item(r, "att_step_err_deg", r->v[3] / DEG, "deg");
}

/* fully actuated: hold 20 deg roll in place */
/* one allocation of wrench w on a copy of the firmware's mixer; returns the
 * largest unmet part relative to the weight (or NAN without memory) */
static double probe_unmet_prio(const fc_t *fc, const float w[6], uint32_t failed, int force_over_yaw,
                               mixer_output_t *o)
{
    float weight = fc->mix.mp.mass_kg * (float)AR_GRAVITY_M_S2;
    mixer_input_t mi = {{w[0], w[1], w[2], w[3], w[4], w[5]}, fc->mix.mp.vcc_v, NULL, 0.001f, failed, 1};
    mixer_t *probe = malloc(sizeof *probe);
    if (!probe) return NAN;
    *probe = fc->mix;
    probe->al_realtime = 0;   /* the probe wants the exact optimum of one cold solve */
    if (force_over_yaw && mixer_set_priority(probe, MIXER_PRIO_FORCE_OVER_YAW) != MIXER_OK) {
        free(probe);
        return NAN;
    }
    mixer_step(probe, &mi, o);
    free(probe);
    double worst = 0.0;
    for (int k = 0; k < 6; k++) {
        double u = fabs(o->wrench_unmet[k]) / weight;
        if (u > worst) worst = u;
    }
    return worst;
}

static double probe_unmet(const fc_t *fc, const float w[6], uint32_t failed, mixer_output_t *o)
{
    return probe_unmet_prio(fc, w, failed, 0, o);
}

#define TILT_ROLL_DEG 20.0

static int full_only(scen_run_t *r, char *why, size_t n)
{
    const fc_t *fc = &r->s->loop.fc;
    if (!fc->ok) { snprintf(why, n, "%s is refused by the firmware (cannot hover)", r->s->af.name); return 0; }
    if (fc->act.force_rank < 3) {
        snprintf(why, n, "%s cannot push sideways without tilting (force rank %d < 3)", r->s->af.name,
                 fc->act.force_rank);
        return 0;
    }
    /* the body wrench of a level-hovering weight seen at the roll angle */
    double weight = fc->mix.mp.mass_kg * AR_GRAVITY_M_S2, a = TILT_ROLL_DEG * DEG;
    float w[6] = {0, (float)(weight * sin(a)), (float)(weight * cos(a)), 0, 0, 0};
    mixer_output_t o;
    double miss = probe_unmet(fc, w, 0, &o);
    if (!(miss < 1e-3)) {
        snprintf(why, n, "%s cannot hold %.0f deg roll: it needs %.2f N of side force, the mixer reaches %.2f N",
                 r->s->af.name, TILT_ROLL_DEG, weight * sin(a), (double)o.wrench_achieved[1]);
        return 0;
    }
    return 1;
}

static void tilt_tick(scen_run_t *r, double t)
{
    base_cmd(r, t);
    if (t < SCEN_T0) return;
    fc_cmd_t *c = cmd_of(r);
    quat_roll(TILT_ROLL_DEG * DEG, r->q_cmd);
    c->use_q = 1;
    for (int k = 0; k < 4; k++) c->q_bw[k] = (float)r->q_cmd[k];
    if (t >= SCEN_T0 + 3.0) {
        const model_state_d *x = &r->s->plant.x;
        double ea = quat_angle_between(x->q_bw, r->q_cmd);
        double ep = sqrt(x->p_w_m[0] * x->p_w_m[0] + x->p_w_m[1] * x->p_w_m[1] +
                         (x->p_w_m[2] - SCEN_H0) * (x->p_w_m[2] - SCEN_H0));
        if (ea > r->v[0]) r->v[0] = ea;
        if (ep > r->v[1]) r->v[1] = ep;
        r->v[2] += ea * ea;
        r->v[3] += ep * ep;
        r->v[4] += 1;
    }
}

static void tilt_finish(scen_run_t *r)
{
    double n = r->v[4] > 0 ? r->v[4] : 1;
    item(r, "tilt_att_err_max_deg", r->v[0] / DEG, "deg");
    item(r, "tilt_att_err_rms_deg", sqrt(r->v[2] / n) / DEG, "deg");
    item(r, "tilt_pos_err_max_m", r->v[1], "m");
    item(r, "tilt_pos_err_rms_m", sqrt(r->v[3] / n), "m");
}

/* one rotor cut at 7 s; then fly to (1,0,1) at 10 s and back to (0,0,1) at 14 s */
#define MF_T_FAIL 7.0
#define MF_ROTOR 0

static int mf_applies(scen_run_t *r, char *why, size_t n)
{
    fc_t *fc = &r->s->loop.fc;
    if (fc->n < 5) {
        snprintf(why, n, "%s has %d rotors: it cannot hover on %d", r->s->af.name, fc->n, fc->n - 1);
        return 0;
    }
    if (!fc->ok) {
        snprintf(why, n, "%s is refused by the firmware (cannot hover)", r->s->af.name);
        return 0;
    }
    /* can the mixer hold a hover wrench without the rotor? The heading may
     * be lost (a hexa without a rotor spins slowly, as it should): the force
     * of m g and zero roll/pitch torque count. */
    float weight = fc->mix.mp.mass_kg * (float)AR_GRAVITY_M_S2;
    const float *u = fc->act.thrust_axis_b;
    mixer_output_t o;
    if (fc->act.force_rank < 3) {
        /* a frame that tilts to push: along its thrust axis */
        float w[6] = {weight * u[0], weight * u[1], weight * u[2], 0, 0, 0};
        probe_unmet(fc, w, 1u << MF_ROTOR, &o);
        if (fabs(o.wrench_unmet[2]) > 1e-3 * weight || fabs(o.wrench_unmet[3]) > 1e-4 * weight ||
            fabs(o.wrench_unmet[4]) > 1e-4 * weight) {
            snprintf(why, n, "%s cannot hold the hover wrench without rotor %d (mixer)", r->s->af.name, MF_ROTOR + 1);
            return 0;
        }
        return 1;
    }
    /* A fully actuated frame need not keep its side force: it hovers like a
     * flat frame if some body direction within 60 deg of its thrust axis
     * takes m g at zero roll/pitch torque within the bounds (it tilts until
     * that direction points up). Every 2 deg of tilt, 6 deg of azimuth,
     * forces over yaw as the firmware allocates after a failure. */
    double e1[3] = {1, 0, 0}, e2[3];
    if (fabs(u[0]) > 0.7) { e1[0] = 0; e1[1] = 1; }
    double d0 = e1[0] * u[0] + e1[1] * u[1] + e1[2] * u[2];
    for (int k = 0; k < 3; k++) e1[k] -= d0 * u[k];
    double ne = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    for (int k = 0; k < 3; k++) e1[k] /= ne;
    e2[0] = u[1] * e1[2] - u[2] * e1[1];
    e2[1] = u[2] * e1[0] - u[0] * e1[2];
    e2[2] = u[0] * e1[1] - u[1] * e1[0];
    double least = INFINITY;
    for (int it = 0; it <= 30; it++)
        for (int ia = 0; ia < (it ? 60 : 1); ia++) {
            double tilt = it * 2.0 * DEG, az = ia * 6.0 * DEG;
            float w[6] = {0};
            for (int k = 0; k < 3; k++)
                w[k] = (float)(weight * (cos(tilt) * u[k] + sin(tilt) * (cos(az) * e1[k] + sin(az) * e2[k])));
            probe_unmet_prio(fc, w, 1u << MF_ROTOR, 1, &o);
            double miss = 0.0;
            for (int k = 0; k < 5; k++) miss += fabs(o.wrench_unmet[k]);
            if (miss < least) least = miss;
            if (miss <= 1e-3 * weight) return 1;
        }
    snprintf(why, n,
             "%s cannot hover without rotor %d: no body direction within 60 deg of its thrust axis takes m g at "
             "zero roll/pitch torque (least miss %.3f N; mixer)",
             r->s->af.name, MF_ROTOR + 1, least);
    return 0;
}

static void mf_tick(scen_run_t *r, double t)
{
    double dt = r->s->cfg.dt_s;
    base_cmd(r, t);
    if (at(t, MF_T_FAIL, dt)) {
        r->s->plant.motor_health[MF_ROTOR] = 0.0;
        r->v[2] = -1;
        /* the thrust the rotor carried when it was cut, share of the weight */
        double phi = r->s->plant.x.phi_rad_s[MF_ROTOR];
        r->v[5] = (double)r->s->loop.fc.mix.mp.c_lift * phi * phi / ((double)r->s->loop.fc.mix.mp.mass_kg * AR_GRAVITY_M_S2);
    }
    if (t >= 10.0) set_p(r, 1, 0, SCEN_H0);
    if (t >= 14.0) set_p(r, 0, 0, SCEN_H0);
    if (at(t, 10.0, dt)) settle_pos(r, 0, t, 1, 0, SCEN_H0, 0.1);
    if (at(t, 14.0, dt)) { r->v[3] = settle_time(&r->st[0], dt); r->v[4] = r->st[0].err_last; settle_end(&r->st[0]); settle_pos(r, 1, t, 0, 0, SCEN_H0, 0.1); }
    const double *p = r->s->plant.x.p_w_m;
    if (t >= MF_T_FAIL && t < 10.0) {
        if (SCEN_H0 - p[2] > r->v[0]) r->v[0] = SCEN_H0 - p[2];
        double h = horiz_dist(p, 0, 0);
        if (h > r->v[1]) r->v[1] = h;
    }
    const fc_output_t *o = &r->s->out;
    for (int e = 0; e < o->tlm.n_events; e++)
        if (o->tlm.events[e].kind == TLM_EV_ROTOR_FAILED && r->v[2] < 0 && t >= MF_T_FAIL)
            r->v[2] = t - MF_T_FAIL;
}

static void mf_finish(scen_run_t *r)
{
    double dt = r->s->cfg.dt_s;
    item(r, "detect_s", r->v[2], "s");
    item(r, "cut_thrust_share", r->v[5], "of m g");
    item(r, "alt_loss_m", r->v[0], "m");
    item(r, "horiz_exc_m", r->v[1], "m");
    item(r, "wp1_settle_s", r->v[3], "s");
    item(r, "wp1_err_m", r->v[4], "m");
    item(r, "wp2_settle_s", settle_time(&r->st[1], dt), "s");
    item(r, "wp2_err_m", r->st[1].err_last, "m");
}

/* external force pulse: (0.3, 0.15, 0.1) m g for 1 s from 7 s */
#define GUST_T 7.0
#define GUST_LEN 1.0

static void gust_tick(scen_run_t *r, double t)
{
    double dt = r->s->cfg.dt_s;
    base_cmd(r, t);
    plant_t *p = &r->s->plant;
    double mg = p->af.mass_kg * AR_GRAVITY_M_S2;
    int on = t >= GUST_T && t < GUST_T + GUST_LEN;
    p->f_ext_w_n[0] = on ? 0.3 * mg : 0.0;
    p->f_ext_w_n[1] = on ? 0.15 * mg : 0.0;
    p->f_ext_w_n[2] = on ? 0.1 * mg : 0.0;
    if (t >= GUST_T && t < GUST_T + 4.0) {
        const double *x = p->x.p_w_m;
        double d = sqrt(x[0] * x[0] + x[1] * x[1] + (x[2] - SCEN_H0) * (x[2] - SCEN_H0));
        if (d > r->v[0]) r->v[0] = d;
    }
    if (at(t, GUST_T + GUST_LEN, dt)) settle_pos(r, 0, t, 0, 0, SCEN_H0, 0.05);
}

static void gust_finish(scen_run_t *r)
{
    item(r, "gust_dev_max_m", r->v[0], "m");
    item(r, "gust_recover_s", settle_time(&r->st[0], r->s->cfg.dt_s), "s");
}

/* the command link goes silent at 7 s for good */
#define LL_T 7.0

static void ll_tick(scen_run_t *r, double t)
{
    base_cmd(r, t);
    if (t >= LL_T) cmd_of(r)->link_alive = 0;
    const fc_output_t *o = &r->s->out;
    for (int e = 0; e < o->tlm.n_events; e++) {
        const tlm_event_t *ev = &o->tlm.events[e];
        if (ev->kind != TLM_EV_STATE) continue;
        if (ev->to == FS_HOLD && r->v[0] == 0) { r->v[0] = t - LL_T; memcpy(&r->v[8], r->s->plant.x.p_w_m, 3 * sizeof(double)); }
        if (ev->to == FS_LAND && r->v[1] == 0) r->v[1] = t - LL_T;
        if (ev->to == FS_DISARMED && r->v[2] == 0) r->v[2] = t - LL_T;
    }
    if (r->s->out.tlm.state == FS_HOLD) {
        const double *x = r->s->plant.x.p_w_m;
        double d = sqrt((x[0] - r->v[8]) * (x[0] - r->v[8]) + (x[1] - r->v[9]) * (x[1] - r->v[9]) +
                        (x[2] - r->v[10]) * (x[2] - r->v[10]));
        if (d > r->v[3]) r->v[3] = d;
    }
}

static void ll_finish(scen_run_t *r)
{
    item(r, "hold_after_s", r->v[0] > 0 ? r->v[0] : -1, "s");
    item(r, "land_after_s", r->v[1] > 0 ? r->v[1] : -1, "s");
    item(r, "disarm_after_s", r->v[2] > 0 ? r->v[2] : -1, "s");
    item(r, "hold_drift_max_m", r->v[3], "m");
    item(r, "final_z_m", r->s->plant.x.p_w_m[2], "m");
}

/* vibration: the hover with every rotor shaking the IMU (sensors.h: VIB_*
 * amplitudes unless the run set its own), flown twice on the same seed: this
 * run with the loop's settings, and a copy with the rotor notches switched the
 * other way (off when on, on at harmonic 1 when off). Items: the attitude
 * error and the error of the gyro the flight stack saw (against the true
 * rate) in both, from SCEN_T0 on. v[4]: sum of gyro error^2, v[5]: samples. */
#define VIB_ACCEL_M_S2 4.0
#define VIB_GYRO_RAD_S 0.5
#define VIB_H2 0.5

static void vib_tick(scen_run_t *r, double t)
{
    sensors_cfg_t *sc = &r->s->sens.cfg;
    if (t == 0.0 && sc->vib_accel_m_s2 == 0.0 && sc->vib_gyro_rad_s == 0.0) {
        sc->vib_accel_m_s2 = VIB_ACCEL_M_S2;
        sc->vib_gyro_rad_s = VIB_GYRO_RAD_S;
        sc->vib_h2 = VIB_H2;
    }
    if (t >= SCEN_T0) {
        /* last period's filtered gyro against the rate it was sampled at
         * (the plant one period on: under 1e-3 rad/s apart in a hover) */
        for (int k = 0; k < 3; k++) {
            double e = (double)r->s->loop.in.gyro_rad_s[k] - r->s->plant.x.w_b_rad_s[k];
            r->v[4] += e * e;
        }
        r->v[5] += 1.0;
    }
    base_cmd(r, t);
}

static double vib_gyro_rms(const scen_run_t *r) { return r->v[5] > 0 ? sqrt(r->v[4] / (3.0 * r->v[5])) : 0.0; }

static void vib_other_finish(scen_run_t *r) { item(r, "gyro_err_rms_rad_s", vib_gyro_rms(r), "rad/s"); }
static const scenario_t VIB_OTHER = {"vibration", "", 16.0, NULL, vib_tick, vib_other_finish};

static void vib_finish(scen_run_t *r)
{
    const int notched = r->s->loop.cfg.notch_harmonics > 0;
    sitl_t *b = malloc(sizeof *b);
    sitl_cfg_t cfg = r->s->cfg;
    cfg.loop.notch_harmonics = notched ? 0 : 1;
    cfg.sensors = r->s->sens.cfg; /* the amplitudes this run flew with */
    scen_result_t other;
    memset(&other, 0, sizeof other);
    double other_gyro = NAN;
    if (b && sitl_init(b, &r->s->af, &cfg) == 0) {
        if (mixer_backend(&r->s->loop.fc.mix) != mixer_backend(&b->loop.fc.mix))
            fc_init_mixer(&b->loop.fc, &b->af, (float)cfg.dt_s, mixer_backend(&r->s->loop.fc.mix));
        scenario_run(&VIB_OTHER, b, r->duration_s, NULL, 0, &other, NULL, NULL);
        other_gyro = scen_item(&other, "gyro_err_rms_rad_s");
    } else {
        other.att_rms_deg = other.att_max_deg = NAN;
    }
    free(b);
    const double on_att = notched ? r->res->att_rms_deg : other.att_rms_deg;
    const double off_att = notched ? other.att_rms_deg : r->res->att_rms_deg;
    const double on_gyro = notched ? vib_gyro_rms(r) : other_gyro;
    const double off_gyro = notched ? other_gyro : vib_gyro_rms(r);
    item(r, "att_rms_notch_deg", on_att, "deg");
    item(r, "att_rms_no_notch_deg", off_att, "deg");
    item(r, "att_max_notch_deg", notched ? r->res->att_max_deg : other.att_max_deg, "deg");
    item(r, "att_max_no_notch_deg", notched ? other.att_max_deg : r->res->att_max_deg, "deg");
    item(r, "gyro_err_rms_notch_rad_s", on_gyro, "rad/s");
    item(r, "gyro_err_rms_no_notch_rad_s", off_gyro, "rad/s");
}

/* gcs: on the floor, disarmed, commanded only by a ground station (fly
 * --mavlink: host_sim/mav_sitl.c puts its commands in); the run ends at
 * --duration or when the ground station falls silent */
static int gcs_applies(scen_run_t *r, char *why, size_t n)
{
    if (r->s->io_fn) return 1;
    snprintf(why, n, "needs a ground station (--mavlink udp:HOST:PORT)");
    return 0;
}
static void gcs_tick(scen_run_t *r, double t) { (void)r; (void)t; }
static void gcs_finish(scen_run_t *r)
{
    item(r, "final_z_m", r->s->plant.x.p_w_m[2], "m");
}

static const scenario_t SCENARIOS[] = {
    {"hover", "take off to 1 m and hold (0,0,1)", 20.0, NULL, hover_tick, hover_finish},
    {"takeoff-land", "take off to 1.5 m, land at 8 s, disarm at 13 s", 16.0, NULL, tl_tick, tl_finish},
    {"waypoints", "a 3-D square (2,0,1) (2,2,2) (0,2,2) (0,0,1), 6 s per corner", 32.0, NULL, wp_tick, wp_finish},
    {"figure8", "a 3 m x 1.5 m figure eight, 10 s a lap, setpoints with feed-forward", 28.0, NULL, f8_tick,
     f8_finish},
    {"step", "1 m position step at 6 s, 10 deg roll step (attitude mode) at 12 s", 20.0, NULL, step_tick,
     step_finish},
    {"tilt-hover", "fully actuated: hold 20 deg roll at (0,0,1)", 16.0, full_only, tilt_tick, tilt_finish},
    {"motor-failure", "rotor 1 cut at 7 s; fly to (1,0,1) at 10 s and back at 14 s", 20.0, mf_applies, mf_tick,
     mf_finish},
    {"gust", "external force (0.3, 0.15, 0.1) m g for 1 s at 7 s", 16.0, NULL, gust_tick, gust_finish},
    {"link-loss", "command link silent from 7 s: hold, land, disarm", 16.0, NULL, ll_tick, ll_finish},
    {"rc-acro", "radio, rate mode: climb to 5 m, a roll flip at 10 s and back to level", 18.0, rc_scen_applies,
     rc_acro_tick, rc_acro_finish},
    {"rc-angle", "radio, attitude mode: a pilot flies a 2 m box at 1.5 m by sticks", 32.0, rc_scen_applies,
     rc_angle_tick, rc_angle_finish},
    {"rc-failsafe", "radio, attitude mode: receiver off at 8 s: hold, hover, land, disarm", 18.0, rc_scen_applies,
     rc_failsafe_tick, rc_failsafe_finish},
    {"vibration", "hover with rotor-frequency IMU vibration, flown with and without the rotor notches", 16.0,
     NULL, vib_tick, vib_finish},
    {"gcs", "disarmed on the ground, commanded by a ground station (--mavlink)", 3600.0, gcs_applies, gcs_tick,
     gcs_finish},
};

int scenario_count(void) { return (int)(sizeof SCENARIOS / sizeof SCENARIOS[0]); }
const scenario_t *scenario_at(int i) { return i >= 0 && i < scenario_count() ? &SCENARIOS[i] : NULL; }

const scenario_t *scenario_find(const char *name)
{
    for (int i = 0; i < scenario_count(); i++)
        if (strcmp(SCENARIOS[i].name, name) == 0) return &SCENARIOS[i];
    return NULL;
}

/* ---- the log ---- */

void scen_log_add_cols(flight_log_t *log, int n_rotors)
{
    static const char *const extra[] = {
        "ref_x", "ref_y", "ref_z", "cmd_x", "cmd_y", "cmd_z", "est_px", "est_py", "est_pz", "est_vx",
        "est_vy", "est_vz", "est_qw", "est_qx", "est_qy", "est_qz", "qd_w", "qd_x", "qd_y", "qd_z",
        "state", "att_err_deg", "saturated", "unmet", "failed", "vbat", "energy_j", "fx", "fy", "fz",
        "tx", "ty", "tz"};
    flight_log_add_state_cols(log, n_rotors);
    for (size_t k = 0; k < sizeof extra / sizeof extra[0]; k++) flight_log_add_col(log, extra[k]);
}

static int log_row(flight_log_t *log, const scen_run_t *r, double att_err)
{
    double *row = flight_log_new_row(log);
    if (!row) return -1;
    const sitl_t *s = r->s;
    const fc_telemetry_t *t = &s->out.tlm;
    flight_log_put_state(log, row, &s->plant);
    int c = flight_log_col(log, "ref_x");
    for (int k = 0; k < 3; k++) row[c++] = t->ref_p_m[k];
    for (int k = 0; k < 3; k++) row[c++] = r->cmd_p[k];
    for (int k = 0; k < 3; k++) row[c++] = t->p_est_m[k];
    for (int k = 0; k < 3; k++) row[c++] = t->v_est_m_s[k];
    for (int k = 0; k < 4; k++) row[c++] = t->q_est[k];
    for (int k = 0; k < 4; k++) row[c++] = t->q_d[k];
    row[c++] = t->state;
    row[c++] = att_err / DEG;
    row[c++] = t->saturated;
    row[c++] = t->unmet_axes;
    row[c++] = t->failed_rotors;
    row[c++] = t->vbat_v;
    row[c++] = s->plant.energy_j;
    for (int k = 0; k < 6; k++) row[c++] = t->wrench_wanted[k];
    return 0;
}

/* ---- the runner ---- */

static double attitude_error(const scen_run_t *r)
{
    const sitl_t *s = r->s;
    double qd[4];
    for (int k = 0; k < 4; k++) qd[k] = s->out.tlm.q_d[k];
    if (r->full) return quat_angle_between(s->plant.x.q_bw, qd);
    double u[3] = {s->loop.fc.act.thrust_axis_b[0], s->loop.fc.act.thrust_axis_b[1], s->loop.fc.act.thrust_axis_b[2]};
    return axis_angle_between(s->plant.x.q_bw, qd, u);
}

static int scenario_loop(scen_run_t *r, long steps, long per_row, flight_log_t *log, scen_progress_fn progress,
                         void *ctx);

int scenario_run(const scenario_t *sc, sitl_t *s, double duration_s, flight_log_t *log,
                 double log_rate_hz, scen_result_t *res, scen_progress_fn progress, void *ctx)
{
    scen_run_t run;
    memset(&run, 0, sizeof run);
    memset(res, 0, sizeof *res);
    run.sc = sc;
    run.s = s;
    run.res = res;
    run.duration_s = duration_s > 0 ? duration_s : sc->duration_s;
    run.t_meas0 = SCEN_T0;
    run.full = s->loop.fc.act.force_rank >= 3;
    res->duration_s = run.duration_s;
    res->applicable = 1;
    if (sc->applies && !sc->applies(&run, res->why, sizeof res->why)) {
        res->applicable = 0;
        return 0;
    }
    double dt = s->cfg.dt_s;
    long steps = (long)floor(run.duration_s / dt + 0.5);
    long per_row = log_rate_hz > 0 ? (long)floor(1.0 / (log_rate_hz * dt) + 0.5) : 0;
    if (per_row < 1) per_row = 1;
    if (scen_is_rc(sc)) {
        run.rc = malloc(sizeof *run.rc);
        if (!run.rc) return -1;
        rc_sim_init(run.rc, &s->cfg.rc, (float)dt);
        rc_sim_attach(run.rc, &s->loop);
    }
    int rc = scenario_loop(&run, steps, per_row, log, progress, ctx);
    if (run.rc) {
        loop_attach_rc(&s->loop, NULL, NULL);
        const rc_sim_t *q = run.rc;
        const rc_counters_t *c = rc_rx_counters(&q->rx);
        item(&run, "rc_frames_sent", (double)q->sent, "");
        item(&run, "rc_frames_corrupted", (double)q->corrupted, "");
        item(&run, "rc_frames_dropped", (double)q->dropped, "");
        item(&run, "rc_frames_gapped", (double)q->gapped, "");
        if (q->silenced) item(&run, "rc_frames_silenced", (double)q->silenced, "");
        item(&run, "rc_valid_frames", (double)c->frames, "");
        item(&run, "rc_crc_errors", (double)c->crc_errors, "");
        item(&run, "rc_malformed", (double)c->malformed, "");
        item(&run, "rc_resyncs", (double)c->resyncs, "");
        const rc_radio_screen_t *sc_ = &q->screen;
        if (sc_->frames) {
            snprintf(res->radio, sizeof res->radio,
                     "RxBt %.1f V  Curr %.1f A  Capa %ld mAh  Bat%% %d  Ptch %.1f  Roll %.1f  Yaw %.1f deg  FM %s",
                     sc_->rxbt_v, sc_->curr_a, sc_->capa_mah, sc_->bat_pct, sc_->ptch_deg, sc_->roll_deg,
                     sc_->yaw_deg, sc_->fm);
        }
        if (rc_sim_finish(run.rc, "fly")) rc = -1;
    }
    free(run.rc);
    return rc;
}

static int scenario_loop(scen_run_t *r, long steps, long per_row, flight_log_t *log, scen_progress_fn progress,
                         void *ctx)
{
    scen_run_t run = *r; /* (the loop's own copy: the body below reads run.) */
    const scenario_t *sc = run.sc;
    sitl_t *s = run.s;
    scen_result_t *res = run.res;
    double dt = s->cfg.dt_s;
    long per_progress = (long)floor(1.0 / dt + 0.5);
    if (log && log_row(log, &run, 0.0)) return -1; /* t = 0: at rest */
    for (long k = 0; k < steps; k++) {
        double t = (double)k * dt;
        sc->tick(&run, t);
        if (run.rc) rc_sim_step(run.rc, &s->loop, t);
        sitl_step(s);
        for (int i = 0; i < 3; i++) run.cmd_p[i] = s->loop.in.cmd.p_w_m[i]; /* the command flown */
        /* metrics on the state reached at the end of the period, against
         * what the firmware wanted in it */
        const fc_telemetry_t *tl = &s->out.tlm;
        for (int e = 0; e < tl->n_events && res->n_events < SCEN_MAX_EVENTS; e++) {
            scen_event_t *se = &res->events[res->n_events++];
            se->t_s = t;
            se->kind = tl->events[e].kind;
            se->from = tl->events[e].from;
            se->to = tl->events[e].to;
            se->reason = tl->events[e].reason;
            se->arg = tl->events[e].arg;
            if (se->kind == TLM_EV_STATE && se->reason == FS_R_CRASH) res->crashed = 1;
        }
        int logged = log && (k + 1) % per_row == 0;
        int measured = t >= run.t_meas0;
        double att = measured || logged ? attitude_error(&run) : 0.0; /* only where it is used */
        if (measured) {
            const double *p = s->plant.x.p_w_m;
            double e2 = 0.0;
            for (int i = 0; i < 3; i++) e2 += (p[i] - tl->ref_p_m[i]) * (p[i] - tl->ref_p_m[i]);
            metric_err_add(&run.pos, sqrt(e2));
            metric_err_add(&run.att, att / DEG);
            run.meas_steps++;
            if (tl->saturated || tl->unmet_axes) run.sat_steps++;
        }
        for (int i = 0; i < run.n_st; i++) {
            if (!run.st[i].active) continue;
            if (run.st_kind[i] == SETTLE_POS) {
                settle_update(&run.st[i], t + dt, s->plant.x.p_w_m);
            } else {
                double ea = quat_angle_between(s->plant.x.q_bw, run.q_cmd);
                settle_update(&run.st[i], t + dt, &ea);
            }
        }
        if (progress && (k + 1) % per_progress == 0) progress(t + dt, run.duration_s, ctx);
        if (logged && log_row(log, &run, att)) return -1;
        if (s->stop) { /* the I/O seam ended the run (fly --mavlink, scenario gcs) */
            res->duration_s = run.duration_s = t + dt;
            break;
        }
    }
    res->pos_rms_m = metric_err_rms(&run.pos);
    res->pos_max_m = run.pos.max;
    res->att_rms_deg = metric_err_rms(&run.att);
    res->att_max_deg = run.att.max;
    res->sat_share = run.meas_steps ? (double)run.sat_steps / (double)run.meas_steps : 0.0;
    res->energy_j = s->plant.energy_j;
    res->final_state = s->out.tlm.state;
    sc->finish(&run);
    return 0;
}

void scen_print_metrics(const scen_result_t *res, const sitl_t *sim)
{
    printf("  position error vs reference  rms %.4f m  max %.4f m   (from t = %.0f s)\n", res->pos_rms_m,
           res->pos_max_m, SCEN_T0);
    printf("  attitude error vs wanted     rms %.3f deg  max %.3f deg\n", res->att_rms_deg, res->att_max_deg);
    printf("  saturated                    %.2f %% of the time\n", 100.0 * res->sat_share);
    printf("  energy drawn                 %.1f J\n", res->energy_j);
    if (mixer_backend(&sim->loop.fc.mix) != &mixer_backend_float) printf("  mixer                        %s\n", mixer_backend(&sim->loop.fc.mix)->name);
    for (int i = 0; i < res->n_items; i++)
        printf("  %-28s %.4g %s\n", res->items[i].name, res->items[i].value, res->items[i].unit);
    if (res->radio[0]) printf("  radio telemetry (last)       %s\n", res->radio);
    printf("  events:\n");
    for (int i = 0; i < res->n_events; i++) scen_print_event(&res->events[i]);
    printf("  final state                  %s%s\n", fs_state_name(res->final_state), res->crashed ? " (crashed)" : "");
}

void scen_print_event(const scen_event_t *e)
{
    if (e->kind == TLM_EV_STATE)
        printf("    t = %7.3f s  %s -> %s (%s)\n", e->t_s, fs_state_name(e->from), fs_state_name(e->to),
               fs_reason_name(e->reason));
    else if (e->kind == TLM_EV_ARM_REFUSED)
        printf("    t = %7.3f s  arm %s\n", e->t_s, fs_reason_name(e->reason));
    else if (e->kind == TLM_EV_ROTOR_FAILED)
        printf("    t = %7.3f s  rotor %u declared failed, re-allocated without it\n", e->t_s, e->arg + 1);
    else if (e->kind == TLM_EV_ACTUATION && e->arg == 0xffffffffu)
        printf("    t = %7.3f s  no hover at zero torque left: actuation kept\n", e->t_s);
    else if (e->kind == TLM_EV_ACTUATION)
        printf("    t = %7.3f s  without rotor %u: flies underactuated along %u force direction(s)\n", e->t_s,
               (e->arg >> 8) + 1, e->arg & 0xffu);
    else if (e->kind == TLM_EV_RC && e->from == e->to)
        printf("    t = %7.3f s  RC: arm refused (%s)\n", e->t_s, rc_reason_name((rc_reason_t)e->reason));
    else if (e->kind == TLM_EV_RC)
        printf("    t = %7.3f s  RC failsafe: %s -> %s (%s)\n", e->t_s, rc_fs_stage_name((rc_fs_stage_t)e->from),
               rc_fs_stage_name((rc_fs_stage_t)e->to), rc_reason_name((rc_reason_t)e->reason));
    else if (e->kind == TLM_EV_BENCH)
        printf("    t = %7.3f s  bench event 0x%x\n", e->t_s, e->arg);
    else
        printf("    t = %7.3f s  sensor fault bits 0x%x\n", e->t_s, e->arg);
}
