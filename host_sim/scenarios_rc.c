/* host_sim/scenarios_rc.c - scenarios with a pilot on the sticks
 * (scenarios_rc.h).
 *
 * The pilot sees the true state (as a pilot watches the vehicle) and moves
 * sticks; the sticks become channel microseconds, the receiver's byte stream,
 * and the firmware's command (host_sim/rc_sim.h). Every scenario powers the
 * receiver with the switches off and the throttle low, arms on AUX1 at
 * SCEN_T_ARM, and takes off in attitude mode (AUX2 mid) at SCEN_T_TAKEOFF.
 * The pilot's altitude hold: throttle stick = 0.5 (hover, by the throttle
 * curve) + 0.15 (z_ref - z) - 0.12 vz, divided by the tilt's cosine. Its
 * position hold in attitude mode: a PD (1 /s^2, 1.4 /s) on the position,
 * the wanted acceleration turned into roll and pitch (a = g tan angle) and
 * the angle into stick (angle_max at full stick).
 *
 *  rc-acro      at 2.5 m... climbs to 5 m, switches to rate mode (AUX2 low)
 *               at 8 s, levels by rate sticks, punches up at 10 s and rolls
 *               right at full stick until 300 deg, then levels; back to
 *               attitude mode at 16 s. Items: flip_roll_deg (the roll turned),
 *               flip_level_s (flip start to level within 5 deg, rates < 0.5
 *               rad/s), flip_alt_loss_m, flip_max_rate_deg_s.
 *  rc-angle     a 2 m box at 1.5 m: (2,0) (2,2) (0,2) (0,0), each leg a
 *               raised-cosine move in 4 s then 2 s still; the pilot tracks it.
 *               Items: box_err_rms_m, box_err_max_m (true position against the
 *               pilot's own reference), corner_err_max_m (at each leg's end).
 *  rc-failsafe  hovering at (0,0,1.5), the receiver is switched off at 8 s
 *               for good. Items: rc_hold_after_s, rc_hover_after_s,
 *               rc_land_after_s, rc_disarm_after_s (from the switch-off),
 *               fs_drift_max_m (horizontal, from where the link was lost),
 *               final_z_m. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "host_sim/rc_sim.h"
#include "host_sim/scenarios_rc.h"

#define DEG (3.14159265358979323846 / 180.0)
#define G AR_GRAVITY_M_S2
#define ACRO_T_RATE 8.0
#define ACRO_T_FLIP 10.0
#define ACRO_T_BACK 16.0
#define ACRO_H 5.0
#define BOX_H 1.5
#define BOX_LEG 6.0
#define BOX_MOVE 4.0
#define FS_T_OFF 8.0

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

int rc_scen_applies(scen_run_t *r, char *why, size_t n)
{
    if (!r->s->loop.fc.ok) {
        snprintf(why, n, "%s is refused by the firmware (cannot hover)", r->s->af.name);
        return 0;
    }
    return 1;
}

/* the scratch r->v[] */
enum { V_ZREF = 0, V_XREF, V_YREF, V_ROLLSUM, V_FLIP, V_FLIP_T0, V_FLIP_Z0, V_ZMIN, V_LEVEL_T, V_MAXRATE,
       V_ERR2, V_ERRN, V_ERRMAX, V_CORNER, V_STAGE };

static void set_us(scen_run_t *r, int ch, double x) { r->rc->ch_us[ch] = rc_sim_stick_us(x); }

/* power-on, arming and the switches every scenario shares; returns 0 before take-off */
static int common(scen_run_t *r, double t, int mode_pos)
{
    set_us(r, 4, t >= SCEN_T_ARM ? 1.0 : -1.0);                  /* AUX1 */
    set_us(r, 5, mode_pos == 0 ? -1.0 : (mode_pos == 1 ? 0.0 : 1.0)); /* AUX2 */
    if (t < SCEN_T_TAKEOFF) {
        set_us(r, 0, 0.0); set_us(r, 1, 0.0); set_us(r, 3, 0.0);
        set_us(r, 2, -1.0);
        return 0;
    }
    return 1;
}

static void euler(const scen_run_t *r, double e[3]) { quat_to_euler_zyx_d(r->s->plant.x.q_bw, e); }

static void altitude_hold(scen_run_t *r, double z_ref, double boost)
{
    const model_state_d *x = &r->s->plant.x;
    double vw[3], e[3];
    quat_rotate_d(x->q_bw, x->v_b_m_s, vw);
    euler(r, e);
    double c = cos(e[0]) * cos(e[1]);
    if (c < 0.5) c = 0.5;
    double thr = 0.5 + (0.15 * (z_ref - x->p_w_m[2]) - 0.12 * vw[2]) + boost;
    thr = 0.5 + (thr - 0.5) / c + (1.0 / c - 1.0) * 0.5;
    set_us(r, 2, 2.0 * clampd(thr, 0.08, 0.95) - 1.0);
}

/* attitude-mode position hold with acceleration feed-forward a_ff (world) */
static void position_hold(scen_run_t *r, double xr, double yr, double vxr, double vyr, const double a_ff[2])
{
    const model_state_d *x = &r->s->plant.x;
    double vw[3], e[3];
    quat_rotate_d(x->q_bw, x->v_b_m_s, vw);
    euler(r, e);
    double ax = 1.0 * (xr - x->p_w_m[0]) + 1.4 * (vxr - vw[0]) + (a_ff ? a_ff[0] : 0.0);
    double ay = 1.0 * (yr - x->p_w_m[1]) + 1.4 * (vyr - vw[1]) + (a_ff ? a_ff[1] : 0.0);
    /* into the heading frame */
    double cy = cos(e[2]), sy = sin(e[2]);
    double af = cy * ax + sy * ay, al = -sy * ax + cy * ay;
    double amax = r->rc->rx.map.set.angle_max_rad;
    double pitch = atan(af / G), roll = -atan(al / G);
    set_us(r, 1, clampd(pitch / amax, -1, 1));
    set_us(r, 0, clampd(roll / amax, -1, 1));
    set_us(r, 3, clampd(-0.5 * e[2], -0.3, 0.3)); /* keep the nose at 0 */
}

/* the stick that asks for rate w on an axis (the pilot knows the rates: bisection) */
static double stick_for_rate(const rc_rate_t *rt, double w)
{
    double lo = -1.0, hi = 1.0;
    for (int i = 0; i < 30; i++) {
        double mid = 0.5 * (lo + hi);
        if (rc_rate_curve(rt, (float)mid) < w) lo = mid; else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* ---- rc-acro ---- */

void rc_acro_tick(scen_run_t *r, double t)
{
    double dt = r->s->cfg.dt_s;
    int rate_mode = t >= ACRO_T_RATE && t < ACRO_T_BACK;
    if (!common(r, t, rate_mode ? 0 : 1)) return;
    const model_state_d *x = &r->s->plant.x;
    const rc_settings_t *set = &r->rc->rx.map.set;
    double e[3];
    euler(r, e);
    if (!rate_mode) {
        altitude_hold(r, t < 3.0 ? 2.5 : ACRO_H, 0.0);
        position_hold(r, 0, 0, 0, 0, NULL);
        return;
    }
    double *v = r->v;
    if (t >= ACRO_T_FLIP && v[V_FLIP] == 0) { v[V_FLIP] = 1; v[V_FLIP_T0] = t; v[V_FLIP_Z0] = x->p_w_m[2]; v[V_ZMIN] = 1e9; }
    if (v[V_FLIP] >= 1) {
        v[V_ROLLSUM] += x->w_b_rad_s[0] * dt;
        if (x->p_w_m[2] < v[V_ZMIN]) v[V_ZMIN] = x->p_w_m[2];
        double wabs = fabs(x->w_b_rad_s[0]);
        if (wabs > v[V_MAXRATE]) v[V_MAXRATE] = wabs;
    }
    double tf = t - v[V_FLIP_T0];
    if (v[V_FLIP] == 1 && tf < 0.35) {          /* punch */
        set_us(r, 0, 0); set_us(r, 1, 0); set_us(r, 3, 0);
        set_us(r, 2, 1.0);
        return;
    }
    if (v[V_FLIP] == 1) {                       /* roll at full stick, throttle low */
        if (v[V_ROLLSUM] < 300.0 * DEG) {
            set_us(r, 0, 1.0); set_us(r, 1, 0); set_us(r, 3, 0);
            set_us(r, 2, 2.0 * 0.1 - 1.0);
            return;
        }
        v[V_FLIP] = 2;
    }
    /* level by rate sticks: w = -4 angle (roll wrapped), hold the height */
    double wr = -4.0 * e[0], wp = -4.0 * e[1];
    set_us(r, 0, stick_for_rate(&set->rate[0], wr));
    set_us(r, 1, stick_for_rate(&set->rate[1], wp));
    set_us(r, 3, 0.0);
    altitude_hold(r, ACRO_H, 0.0);
    if (v[V_FLIP] == 2 && v[V_LEVEL_T] == 0) {
        double tilt = acos(clampd(cos(e[0]) * cos(e[1]), -1, 1));
        double wn = sqrt(x->w_b_rad_s[0] * x->w_b_rad_s[0] + x->w_b_rad_s[1] * x->w_b_rad_s[1]);
        if (tilt < 5.0 * DEG && wn < 0.5) v[V_LEVEL_T] = t - v[V_FLIP_T0];
    }
}

void rc_acro_finish(scen_run_t *r)
{
    scen_add_item(r, "flip_roll_deg", r->v[V_ROLLSUM] / DEG, "deg");
    scen_add_item(r, "flip_level_s", r->v[V_LEVEL_T] > 0 ? r->v[V_LEVEL_T] : -1.0, "s");
    scen_add_item(r, "flip_alt_loss_m", r->v[V_FLIP] ? r->v[V_FLIP_Z0] - r->v[V_ZMIN] : NAN, "m");
    scen_add_item(r, "flip_max_rate_deg_s", r->v[V_MAXRATE] / DEG, "deg/s");
    scen_add_item(r, "final_z_m", r->s->plant.x.p_w_m[2], "m");
}

/* ---- rc-angle ---- */

static const double BOX[5][2] = {{0, 0}, {2, 0}, {2, 2}, {0, 2}, {0, 0}};

void rc_angle_tick(scen_run_t *r, double t)
{
    if (!common(r, t, 1)) return;
    altitude_hold(r, BOX_H, 0.0);
    double xr = 0, yr = 0, vx = 0, vy = 0, a[2] = {0, 0};
    int leg = t < SCEN_T0 ? -1 : (int)((t - SCEN_T0) / BOX_LEG);
    if (leg >= 4) { xr = 0; yr = 0; }
    else if (leg >= 0) {
        double tl = t - SCEN_T0 - leg * BOX_LEG;
        const double *p0 = BOX[leg], *p1 = BOX[leg + 1];
        double s = 1.0, sd = 0.0, sdd = 0.0;
        if (tl < BOX_MOVE) {
            double k = 3.14159265358979323846 / BOX_MOVE;
            s = 0.5 * (1 - cos(k * tl));
            sd = 0.5 * k * sin(k * tl);
            sdd = 0.5 * k * k * cos(k * tl);
        }
        xr = p0[0] + s * (p1[0] - p0[0]); yr = p0[1] + s * (p1[1] - p0[1]);
        vx = sd * (p1[0] - p0[0]); vy = sd * (p1[1] - p0[1]);
        a[0] = sdd * (p1[0] - p0[0]); a[1] = sdd * (p1[1] - p0[1]);
        /* the error at each leg's end */
        double dt = r->s->cfg.dt_s;
        if (tl > BOX_LEG - dt - 1e-9) {
            const double *p = r->s->plant.x.p_w_m;
            double d = hypot(p[0] - p1[0], p[1] - p1[1]);
            if (d > r->v[V_CORNER]) r->v[V_CORNER] = d;
        }
    }
    position_hold(r, xr, yr, vx, vy, a);
    if (t >= SCEN_T0 && leg < 4) {
        const double *p = r->s->plant.x.p_w_m;
        double d = sqrt((p[0] - xr) * (p[0] - xr) + (p[1] - yr) * (p[1] - yr) + (p[2] - BOX_H) * (p[2] - BOX_H));
        r->v[V_ERR2] += d * d;
        r->v[V_ERRN] += 1;
        if (d > r->v[V_ERRMAX]) r->v[V_ERRMAX] = d;
    }
}

void rc_angle_finish(scen_run_t *r)
{
    double n = r->v[V_ERRN] > 0 ? r->v[V_ERRN] : 1;
    scen_add_item(r, "box_err_rms_m", sqrt(r->v[V_ERR2] / n), "m");
    scen_add_item(r, "box_err_max_m", r->v[V_ERRMAX], "m");
    scen_add_item(r, "corner_err_max_m", r->v[V_CORNER], "m");
}

/* ---- rc-failsafe ---- */

void rc_failsafe_tick(scen_run_t *r, double t)
{
    if (!common(r, t, 1)) return;
    altitude_hold(r, BOX_H, 0.0);
    position_hold(r, 0, 0, 0, 0, NULL);
    if (t >= FS_T_OFF) r->rc->rx_on = 0;
    double *v = r->v;
    const double *p = r->s->plant.x.p_w_m;
    if (t >= FS_T_OFF && v[V_STAGE] == 0) { v[V_STAGE] = 1; v[V_XREF] = p[0]; v[V_YREF] = p[1]; }
    if (v[V_STAGE] >= 1 && r->s->out.tlm.state != FS_DISARMED) {
        double d = hypot(p[0] - v[V_XREF], p[1] - v[V_YREF]);
        if (d > v[V_ERRMAX]) v[V_ERRMAX] = d;
    }
}

void rc_failsafe_finish(scen_run_t *r)
{
    double hold = -1, hover = -1, land = -1, disarm = -1;
    for (int i = 0; i < r->res->n_events; i++) {
        const scen_event_t *e = &r->res->events[i];
        if (e->t_s < FS_T_OFF) continue;
        double dt = e->t_s - FS_T_OFF;
        if (e->kind == TLM_EV_RC && e->to == RC_FS_HOLD && hold < 0) hold = dt;
        if (e->kind == TLM_EV_RC && e->to == RC_FS_HOVER && hover < 0) hover = dt;
        if (e->kind == TLM_EV_RC && e->to == RC_FS_LAND && land < 0) land = dt;
        if (e->kind == TLM_EV_STATE && e->to == FS_DISARMED && disarm < 0) disarm = dt;
    }
    scen_add_item(r, "rc_hold_after_s", hold, "s");
    scen_add_item(r, "rc_hover_after_s", hover, "s");
    scen_add_item(r, "rc_land_after_s", land, "s");
    scen_add_item(r, "rc_disarm_after_s", disarm, "s");
    scen_add_item(r, "fs_drift_max_m", r->v[V_ERRMAX], "m");
    scen_add_item(r, "final_z_m", r->s->plant.x.p_w_m[2], "m");
}
