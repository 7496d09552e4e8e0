/* firmware/fc.c - one control period of the flight stack (fc.h has the order). */
#include <string.h>
#include "firmware/fc.h"
#include "mixer/thrust_bounds.h"
#include "model/config.h"

#define G_F ((float)AR_GRAVITY_M_S2)

/* all finite: x * 0 is 0 for a finite x and NaN for NaN or inf (IEEE 754),
 * so one compare checks the lot */
static int finite_n(const float *v, int n)
{
    float z = 0.0f;
    for (int i = 0; i < n; i++) z += v[i] * 0.0f;
    return z == 0.0f;
}

/* numbers for a vehicle that will never arm (bad airframe): the estimator and
 * the monitors still run and report */
static void params_fallback(fc_params_t *p, const model_params_f *mp, float dt_s)
{
    model_params_f fake = *mp;
    ctl_actuation_t act;
    memset(&act, 0, sizeof act);
    if (!(fake.mass_kg > 0.0f) || !fm_isfinitef(fake.mass_kg)) fake.mass_kg = 1.0f;
    if (!(fake.vcc_v > 0.0f) || !fm_isfinitef(fake.vcc_v)) fake.vcc_v = 12.0f;
    fake.j_rotor_kg_m2 = 3e-5f; fake.k_t = 0.01f; fake.r_motor_ohm = 0.1f; fake.kappa_m = 0.016f;
    fake.c_lift = 1e-5f;
    act.force_rank = 1;
    act.thrust_axis_b[2] = 1.0f;
    act.thrust_max_n = 2.0f * fake.mass_kg * G_F;
    if (fc_params_default(p, &fake, &act, 500.0f, dt_s) != 0) memset(p, 0, sizeof *p);
}

/* eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations:
 * a becomes diagonal (the eigenvalues), the columns of v the eigenvectors */
static void sym3_eigen(float a[3][3], float v[3][3])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) v[i][j] = i == j ? 1.0f : 0.0f;
    for (int sweep = 0; sweep < 12; sweep++) {
        float off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        if (off < 1e-14f) break;
        for (int p = 0; p < 2; p++)
            for (int q = p + 1; q < 3; q++) {
                if (fm_fabsf(a[p][q]) < 1e-12f) continue;
                float th = 0.5f * (a[q][q] - a[p][p]) / a[p][q];
                float t = (th >= 0.0f ? 1.0f : -1.0f) / (fm_fabsf(th) + fm_sqrtf(th * th + 1.0f));
                float c = 1.0f / fm_sqrtf(t * t + 1.0f), sn = t * c;
                for (int k = 0; k < 3; k++) { /* a <- J^T a J */
                    float akp = a[k][p], akq = a[k][q];
                    a[k][p] = c * akp - sn * akq;
                    a[k][q] = sn * akp + c * akq;
                }
                for (int k = 0; k < 3; k++) {
                    float apk = a[p][k], aqk = a[q][k];
                    a[p][k] = c * apk - sn * aqk;
                    a[q][k] = sn * apk + c * aqk;
                }
                for (int k = 0; k < 3; k++) {
                    float vkp = v[k][p], vkq = v[k][q];
                    v[k][p] = c * vkp - sn * vkq;
                    v[k][q] = sn * vkp + c * vkq;
                }
            }
    }
}

/* The allocator priorities a flight with this actuation uses. The mixer's
 * defaults rank roll/pitch > yaw > forces. That suits a fully actuated frame
 * (its attitude is what it holds; side force can wait). A frame that must
 * tilt to push sideways wants roll/pitch > forces > yaw instead: thrust keeps
 * the altitude, and one that cannot hold its heading (a hexa that lost a
 * rotor) spins slowly and keeps flying. The airframe's own weights, when it
 * has them, are kept (mixer.h). */
static mixer_priority_t flight_priority(const ctl_actuation_t *act)
{
    return act->force_rank >= 3 ? MIXER_PRIO_DEFAULT : MIXER_PRIO_FORCE_OVER_YAW;
}

/* A set-up allocation of w from a cold start (no warm start kept from or
 * for flight): *res, and the sum of |unmet| over the first n_axes axes. */
static float cold_alloc_miss(mixer_t *mx, const float w[ALLOC_AXES], const float *fmin, const float *fmax,
                             int n_axes, alloc_result_t *res)
{
    alloc_reset(&mx->al);
    alloc_solve(&mx->al, w, fmin, fmax, res);
    float miss = 0.0f;
    for (int k = 0; k < n_axes; k++) miss += fm_fabsf(res->unmet[k]);
    return miss;
}

/* The largest demand along wrench axis `axis` (sign +-1), on top of `base`,
 * that the allocator meets within tol, by 24 bisection steps on [0, hi]. */
static float reach_at_hover(mixer_t *mx, const float base[ALLOC_AXES], int axis, float sign, float hi, float tol,
                            const float *fmin, const float *fmax)
{
    float lo = 0.0f;
    alloc_result_t res;
    for (int it = 0; it < 24; it++) {
        float mid = 0.5f * (lo + hi), ww[ALLOC_AXES];
        for (int k = 0; k < ALLOC_AXES; k++) ww[k] = base[k];
        ww[axis] = sign * mid;
        if (cold_alloc_miss(mx, ww, fmin, fmax, ALLOC_AXES, &res) > tol) hi = mid; else lo = mid;
    }
    return lo;
}

/* The body force directions reachable with zero torque are the eigenvectors
 * of eigenvalue 1 of the force block P_ff of the projector P = sum b_j b_j^T
 * onto range(B) (for x = (f, 0): |P x|^2 = f^T P_ff f, = |f|^2 exactly when
 * x lies in range(B)); the torque rank is 3 unless a torque axis is mostly
 * outside range(B). Sets act's force_rank, force_basis_b and torque_rank. */
static void force_dirs(const alloc_rank_t *rk, ctl_actuation_t *act, float min_eig)
{
    float pff[3][3], ev[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            float acc = 0.0f;
            for (int r = 0; r < rk->rank; r++) acc += rk->basis[r][i] * rk->basis[r][j];
            pff[i][j] = acc;
        }
    sym3_eigen(pff, ev);
    act->force_rank = 0;
    memset(act->force_basis_b, 0, sizeof act->force_basis_b);
    for (int k = 0; k < 3; k++)
        if (pff[k][k] > min_eig) {
            for (int j = 0; j < 3; j++) act->force_basis_b[act->force_rank][j] = ev[j][k];
            act->force_rank++;
        }
    act->torque_rank = (rk->uncontrollable_axes & 0x38u) ? 0 : 3;
}

/* The controller's view of the mixer's controllable-directions report (the
 * force directions of force_dirs). Authority by the allocator itself: the
 * largest thrust along u with zero torque, the side force reachable at hover. */
static int actuation_from_mixer(fc_t *fc, ctl_actuation_t *act, float *hover_speed)
{
    mixer_t *mx = &fc->mix;
    const model_params_f *mp = &fc->mix.mp;
    int n = fc->n;
    memset(act, 0, sizeof *act);
    alloc_rank_t rk;
    if (mixer_rank(mx, &rk) < 0) return -1;
    force_dirs(&rk, act, 0.9f);
    if (act->force_rank == 0 || act->torque_rank < 3) return -1;
    /* main thrust axis: the rotors' summed axes, in the reachable force directions */
    float u[3] = {0.0f, 0.0f, 0.0f}, uu[3] = {0.0f, 0.0f, 0.0f};
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) u[k] += mp->k_f[i][k];
    for (int r = 0; r < act->force_rank; r++) {
        float d = vec3_dot_f(u, act->force_basis_b[r]);
        for (int k = 0; k < 3; k++) uu[k] += d * act->force_basis_b[r][k];
    }
    float nu = vec3_norm_f(uu);
    if (act->force_rank >= 3 && nu < 0.3f * (float)n) { uu[0] = 0.0f; uu[1] = 0.0f; uu[2] = 1.0f; nu = 1.0f; }
    if (!(nu > 1e-3f)) return -1;
    for (int k = 0; k < 3; k++) act->thrust_axis_b[k] = uu[k] / nu;
    /* allocation priorities for flight, before the authority is measured with them */
    if (mixer_set_priority(mx, flight_priority(act)) != MIXER_OK) return -1;

    float fmin[AR_MAX_ROTORS], fmax[AR_MAX_ROTORS];
    for (int i = 0; i < n; i++) thrust_bounds_steady(mp, mx->inv.duty_min, mx->inv.duty_max, mp->vcc_v, &fmin[i], &fmax[i]);
    alloc_result_t res;
    float weight = mp->mass_kg * G_F, w[ALLOC_AXES] = {0};
    for (int k = 0; k < 3; k++) w[k] = 10.0f * weight * act->thrust_axis_b[k];
    alloc_reset(&mx->al);
    alloc_solve(&mx->al, w, fmin, fmax, &res);
    act->thrust_max_n = vec3_dot_f(res.wrench, act->thrust_axis_b);
    for (int k = 0; k < 3; k++) w[k] = weight * act->thrust_axis_b[k];
    alloc_reset(&mx->al);
    alloc_solve(&mx->al, w, fmin, fmax, &res);
    float sp = 0.0f;
    for (int i = 0; i < n; i++) sp += motor_speed_for_thrust_f(mp, res.f_n[i]);
    *hover_speed = sp / (float)n;
    /* torque margin at hover: the largest torque about each body axis (the
     * smaller of the two signs) the allocator meets while holding the weight */
    float hold[ALLOC_AXES] = {0};
    for (int k = 0; k < 3; k++) hold[k] = weight * act->thrust_axis_b[k];
    for (int ax = 0; ax < 3; ax++) {
        float m_ax = 1e30f;
        for (int sgn = 0; sgn < 2; sgn++) {
            float lo = reach_at_hover(mx, hold, 3 + ax, sgn ? -1.0f : 1.0f, weight, 1e-4f * weight, fmin, fmax);
            if (lo < m_ax) m_ax = lo;
        }
        act->torque_margin_nm[ax] = m_ax;
    }
    if (act->force_rank >= 3) {
        /* side force at hover on each horizontal body axis (both signs) */
        const float up[ALLOC_AXES] = {0, 0, weight, 0, 0, 0};
        float lat = 1e30f;
        for (int ax = 0; ax < 4; ax++) {
            float lo = reach_at_hover(mx, up, ax & 1, (ax & 2) ? -1.0f : 1.0f, 2.0f * weight, 1e-3f * weight,
                                      fmin, fmax);
            if (lo < lat) lat = lo;
        }
        act->lateral_max_n = lat;
    }
    alloc_reset(&mx->al);
    return 0;
}

/* the mixer for flight: lag compensation and observer gain of fc_params */
static int mixer_setup(fc_t *fc, const airframe_t *af)
{
    mixer_config_t mc;
    memset(&mc, 0, sizeof mc);
    mc.lag_time_s = FC_MIXER_LAG_S;
    mc.observer_gain = FC_OBS_GAIN;
    mc.alloc_realtime = 1;   /* the per-period solve under ALLOC_RT_* (set-up solves stay exact) */
    return mixer_init(&fc->mix, af, &mc) == MIXER_OK ? 0 : -1;
}

int fc_init(fc_t *fc, const airframe_t *af, float dt_s) { return fc_init_mixer(fc, af, dt_s, NULL); }

int fc_init_mixer(fc_t *fc, const airframe_t *af, float dt_s, const mixer_backend_t *backend)
{
    memset(fc, 0, sizeof *fc);
    if (!(dt_s > 0.0f && dt_s < 0.1f)) dt_s = 0.001f;
    fc->n = af->n_rotors > AR_MAX_ROTORS ? AR_MAX_ROTORS : (af->n_rotors < 0 ? 0 : af->n_rotors);
    int ok = fc->n > 0 && mixer_setup(fc, af) == 0; /* mixer_init makes the float model, fc->mix.mp */
    float hover = 0.0f;
    if (ok) {
        ok = actuation_from_mixer(fc, &fc->act, &hover) == 0 &&
             fc_params_default(&fc->prm, &fc->mix.mp, &fc->act, hover, dt_s) == 0;
        /* a vehicle that cannot turn about some axis while it hovers is not flyable */
        for (int k = 0; k < 3 && ok; k++)
            if (!(fc->act.torque_margin_nm[k] >= FC_MIN_HOVER_ALPHA_RAD_S2 * fc->mix.mp.inertia_kg_m2[k][k])) ok = 0;
    }
    if (!ok) {
        params_fallback(&fc->prm, &fc->mix.mp, dt_s);
        memset(&fc->act, 0, sizeof fc->act);
        fc->act.thrust_axis_b[2] = 1.0f;
        fc->act.force_rank = 1;
        fc->act.force_basis_b[0][2] = 1.0f;
    }
    fc->ok = ok;
    fc->act_init = fc->act;
    /* the per-period arithmetic, quantised from the configured float mixer
     * (a constant default: the backend not named is not linked) */
    if (!backend) backend = AR_MIXER_FIXED ? &mixer_backend_fixed : &mixer_backend_float;
    if (backend->prepare(&fc->mix_fx, &fc->mix, dt_s) != 0) backend = &mixer_backend_float;
    fc->mix_be = backend;
    fc->motor_poles = af->motor_poles > 0 ? af->motor_poles : 14;
    fc->prm.dt_s = dt_s;
    fc->dt_us = (uint32_t)(dt_s * 1e6f + 0.5f);
    est_init(&fc->est, &fc->prm.est);
    ctl_init(&fc->ctl, &fc->prm.ctl, &fc->act);
    fs_init(&fc->fs, &fc->prm.fs);
    fs_sensors_init(&fc->sens);
    tlm_queue_init(&fc->events);
    fc->vcc_prev_v = fc->mix.mp.vcc_v;
    return ok ? 0 : -1;
}

/* time of this period in ms: whole ms and microseconds counted up each
 * period (exact, no float drift, no 64-bit division on the target) */
static uint32_t fc_time_ms(const fc_t *fc) { return fc->t_ms; }

static void fc_clock_tick(fc_t *fc)
{
    fc->t_us_frac += fc->dt_us;
    while (fc->t_us_frac >= 1000u) {
        fc->t_us_frac -= 1000u;
        fc->t_ms++;
    }
}

/* Field by field, not memset: a memset call of these small records costs
 * ~50 Cortex-M4 instructions each period, the stores a third of that. */
static void tlm_event_clear(tlm_event_t *e)
{
    e->t_ms = 0;
    e->kind = 0;
    e->from = 0;
    e->to = 0;
    e->reason = 0;
    e->arg = 0;
}

/* the controller command's neutral value: idle, level (q = identity), every other field 0 */
static void ctl_cmd_clear(ctl_cmd_t *c)
{
    c->mode = CTL_IDLE;
    c->waypoint = 0;
    c->heading_free = 0;
    c->use_q = 0;
    c->yaw_rad = 0.0f;
    c->throttle = 0.0f;
    for (int k = 0; k < 3; k++) {
        c->p_w_m[k] = 0.0f;
        c->v_w_m_s[k] = 0.0f;
        c->a_w_m_s2[k] = 0.0f;
        c->rate_b_rad_s[k] = 0.0f;
    }
    c->q_bw[0] = 1.0f;
    c->q_bw[1] = 0.0f;
    c->q_bw[2] = 0.0f;
    c->q_bw[3] = 0.0f;
}

static int cmd_valid(const fc_cmd_t *c)
{
    /* every float field finite: one sum of x * 0 over them all (finite_n) */
    float z = (c->yaw_rad + c->throttle) * 0.0f;
    for (int k = 0; k < 3; k++)
        z += c->p_w_m[k] * 0.0f + c->v_w_m_s[k] * 0.0f + c->a_w_m_s2[k] * 0.0f + c->rate_b_rad_s[k] * 0.0f;
    for (int k = 0; k < 4; k++) z += c->q_bw[k] * 0.0f;
    return c->mode < FC_MODE_COUNT && z == 0.0f &&
           (c->q_bw[0] * c->q_bw[0] + c->q_bw[1] * c->q_bw[1] + c->q_bw[2] * c->q_bw[2] +
            c->q_bw[3] * c->q_bw[3]) > 0.25f;
}

static void push_event(fc_t *fc, fc_output_t *out, uint8_t kind, uint8_t from, uint8_t to, uint8_t reason,
                       uint32_t arg)
{
    tlm_event_t ev;
    ev.t_ms = fc_time_ms(fc);
    ev.kind = kind;
    ev.from = from;
    ev.to = to;
    ev.reason = reason;
    ev.arg = arg;
    tlm_add_event(&out->tlm, &fc->events, &ev);
}

/* the build's default priorities of the allocator for an actuation (see actuation_from_mixer) */
static int set_priority_for(fc_t *fc, const ctl_actuation_t *act)
{
    int rc = mixer_set_priority(&fc->mix, flight_priority(act));
    /* the fixed-point copy is quantised from the float set-up: again */
    if (fc->mix_be->prepare(&fc->mix_fx, &fc->mix, fc->prm.dt_s) != 0) fc->mix_be = &mixer_backend_float;
    return rc == MIXER_OK ? 0 : -1;
}

/* One candidate hover axis d (unit, body) after a failure: the allocation
 * of m g along d at zero torque with the flight priorities (roll/pitch >
 * forces > yaw). Returns its score, or -1e30 when the force or roll/pitch is
 * missed by more than 1e-3 m g; *lo = the smallest share of a working
 * rotor's thrust range left free below its thrust. Score: the headroom
 * above (the smallest share free above: climb and attitude authority) less
 * the unmet yaw torque (what spins the frame up) in units of the torque
 * that spins it up at FC_DEGRADE_SPIN_RAD_S2 (j_u: inertia about d). */
static float hover_probe(fc_t *fc, const float d[3], const float *fmin, const float *fmax, float *lo)
{
    mixer_t *mx = &fc->mix;
    const model_params_f *mp = &mx->mp;
    const float weight = mp->mass_kg * G_F;
    float w[ALLOC_AXES] = {0};
    for (int k = 0; k < 3; k++) w[k] = weight * d[k];
    alloc_result_t res;
    float miss = cold_alloc_miss(mx, w, fmin, fmax, 5, &res);
    if (res.status < 0 || !(miss < 1e-3f * weight)) return -1e30f;
    float m_lo = 1.0f, m_hi = 1.0f;
    for (int i = 0; i < fc->n; i++) {
        float range = fmax[i] - fmin[i];
        if ((fc->failed_mask & (1u << i)) || !(range > 0.0f)) continue;
        float l = (res.f_n[i] - fmin[i]) / range, h = (fmax[i] - res.f_n[i]) / range;
        if (l < m_lo) m_lo = l;
        if (h < m_hi) m_hi = h;
    }
    float id[3];
    mat3_mul_vec_f(mp->inertia_kg_m2, d, id);
    float j_u = vec3_dot_f(d, id);
    *lo = m_lo;
    return m_hi - fm_fabsf(res.unmet[5]) / (j_u * FC_DEGRADE_SPIN_RAD_S2);
}

/* rank of a candidate: the best score among those that keep
 * FC_DEGRADE_MARGIN of every rotor's range free below, else the largest
 * such margin */
static int hover_better(float score, float lo, float best_score, float best_lo)
{
    int ok = lo >= FC_DEGRADE_MARGIN, best_ok = best_lo >= FC_DEGRADE_MARGIN;
    if (ok != best_ok) return ok;
    return ok ? score > best_score : lo > best_lo;
}

/* A fully actuated frame lost rotors (failed_mask): the rank report of B
 * without their columns. While three force directions are left at zero
 * torque nothing changes. Fewer: the frame flies as an underactuated one,
 * along the thrust axis u it hovers along best. Such a frame may have no
 * hover at zero torque with any thrust to spare (the tilted hexa without
 * rotor 1: at zero yaw torque the opposite rotor sits on its lower bound),
 * so u trades yaw for margin, as a flat hexa without a rotor does: among the
 * body directions d within FC_DEGRADE_TILT_RAD of the old u whose hover
 * allocation (roll/pitch > forces > yaw) keeps FC_DEGRADE_MARGIN of every
 * rotor's range free below its thrust, the best score of hover_probe
 * (headroom above less the yaw spin-up the unmet yaw torque causes).
 * Search: a grid of 8 tilts x 16 azimuths, then two finer 5 x 5 grids
 * around the best (161 allocations, once per failure). thrust_max is the
 * allocator's largest force along u. The allocator keeps roll/pitch >
 * forces > yaw, as for flat frames. A frame still fully actuated without
 * the rotor keeps its actuation if it can still hover as it did (m g along
 * the old axis at zero torque), else it too flies along the u found, with
 * that one force direction. Returns the number of force directions the
 * controller now uses (1, 2; 3: unchanged), or -1 when no hover is left
 * (the actuation is then kept: it flies as well as it can). */
__attribute__((noinline)) static int degrade_actuation(fc_t *fc)
{
    mixer_t *mx = &fc->mix;
    const int n = fc->n;
    float b_left[ALLOC_AXES][AR_MAX_ROTORS];
    memcpy(b_left, mx->B, sizeof b_left);
    for (int i = 0; i < n; i++)
        if (fc->failed_mask & (1u << i))
            for (int k = 0; k < ALLOC_AXES; k++) b_left[k][i] = 0.0f;
    alloc_rank_t rk;
    if (alloc_rank_report(b_left, n, 0.0f, &rk) < 0) return -1;
    ctl_actuation_t act = fc->act;
    /* eigenvalue 1 strictly: 1 - |c_f|^2 for a lost direction c can be
     * near 1 when c is mostly torque (0.91 on the tilted hexa) */
    force_dirs(&rk, &act, 0.999f);
    if (act.force_rank == 0 || act.torque_rank < 3) return -1;
    float fmin[AR_MAX_ROTORS], fmax[AR_MAX_ROTORS];
    const model_params_f *mp = &mx->mp;
    for (int i = 0; i < n; i++) {
        thrust_bounds_steady(mp, mx->inv.duty_min, mx->inv.duty_max, mp->vcc_v, &fmin[i], &fmax[i]);
        if (fc->failed_mask & (1u << i)) { fmin[i] = 0.0f; fmax[i] = 0.0f; }
    }
    const float weight = mp->mass_kg * G_F;
    const float *u0 = fc->act.thrust_axis_b;
    alloc_result_t res;
    if (act.force_rank >= 3) {
        /* still fully actuated: unchanged while it can hover as it did
         * (m g along the old axis at zero torque); otherwise (the omnicopter
         * without a rotor) it flies along the axis it can hover along */
        float w0[ALLOC_AXES] = {weight * u0[0], weight * u0[1], weight * u0[2], 0.0f, 0.0f, 0.0f};
        float miss = cold_alloc_miss(mx, w0, fmin, fmax, ALLOC_AXES, &res);
        alloc_reset(&mx->al);
        if (res.status >= 0 && miss < 1e-3f * weight) return 3;
        act.force_rank = 1; /* along u only: the controller's underactuated path */
    }
    if (set_priority_for(fc, &act) != 0) return -1;
    /* an orthonormal frame (e1, e2, u0) around the old axis */
    float e1[3] = {1.0f, 0.0f, 0.0f}, e2[3];
    if (fm_fabsf(u0[0]) > 0.7f) { e1[0] = 0.0f; e1[1] = 1.0f; }
    float d0 = vec3_dot_f(e1, u0);
    for (int k = 0; k < 3; k++) e1[k] -= d0 * u0[k];
    float ne = vec3_norm_f(e1);
    for (int k = 0; k < 3; k++) e1[k] /= ne;
    vec3_cross_f(u0, e1, e2);
    float best_sc = -1e30f, best_lo = -1e30f, best_tilt = 0.0f, best_az = 0.0f, u[3] = {u0[0], u0[1], u0[2]};
    float tilt_step = FC_DEGRADE_TILT_RAD / 7.0f, az_step = 2.0f * FM_PI_F / 16.0f;
    int found = 0;
    for (int pass = 0; pass < 3; pass++) {
        int nt = pass ? 5 : 8, na = pass ? 5 : 16;
        float t0 = pass ? best_tilt - 2.0f * tilt_step : 0.0f, a0 = pass ? best_az - 2.0f * az_step : 0.0f;
        for (int it = 0; it < nt; it++)
            for (int ia = 0; ia < na; ia++) {
                float tilt = t0 + tilt_step * (float)it, az = a0 + az_step * (float)ia;
                if (tilt < 0.0f || (tilt == 0.0f && ia > 0) || (pass && it == 2 && ia == 2)) continue;
                float st, ct, sa, ca, d[3], lo;
                fm_sincosf(tilt, &st, &ct);
                fm_sincosf(az, &sa, &ca);
                for (int k = 0; k < 3; k++) d[k] = ct * u0[k] + st * (ca * e1[k] + sa * e2[k]);
                float sc = hover_probe(fc, d, fmin, fmax, &lo);
                if (sc < -1e29f || (found && !hover_better(sc, lo, best_sc, best_lo))) continue;
                found = 1;
                best_sc = sc; best_lo = lo; best_tilt = tilt; best_az = az;
                for (int k = 0; k < 3; k++) u[k] = d[k];
            }
        tilt_step *= 0.4f;
        az_step *= 0.4f;
    }
    /* the thrust limit along u: a far demand, roll/pitch held first */
    float w[ALLOC_AXES] = {0};
    if (found) {
        for (int k = 0; k < 3; k++) w[k] = 10.0f * weight * u[k];
        alloc_reset(&mx->al);
        alloc_solve(&mx->al, w, fmin, fmax, &res);
    }
    alloc_reset(&mx->al);
    float t_max = found ? vec3_dot_f(res.wrench, u) : 0.0f;
    if (!(t_max > weight)) {
        (void)set_priority_for(fc, &fc->act);
        return -1;
    }
    /* the controller pushes along u and the rest of the zero-torque plane */
    float v[3] = {0.0f, 0.0f, 0.0f};
    if (act.force_rank == 2) {
        int r = fm_fabsf(vec3_dot_f(act.force_basis_b[0], u)) < fm_fabsf(vec3_dot_f(act.force_basis_b[1], u)) ? 0 : 1;
        float dv = vec3_dot_f(act.force_basis_b[r], u);
        for (int k = 0; k < 3; k++) v[k] = act.force_basis_b[r][k] - dv * u[k];
        float nv = vec3_norm_f(v);
        if (nv > 0.1f) for (int k = 0; k < 3; k++) v[k] /= nv;
        else act.force_rank = 1;
    }
    memset(act.force_basis_b, 0, sizeof act.force_basis_b);
    for (int k = 0; k < 3; k++) {
        act.force_basis_b[0][k] = u[k];
        act.force_basis_b[1][k] = act.force_rank == 2 ? v[k] : 0.0f;
        act.thrust_axis_b[k] = u[k];
    }
    act.thrust_max_n = t_max;
    act.lateral_max_n = 0.0f;
    fc->act = act;
    ctl_set_actuation(&fc->ctl, &act);
    fc->degraded = 1;
    return act.force_rank;
}

/* back to the actuation of fc_init, on disarming: the arming check measures
 * the tilt of the thrust axis the frame will take off with, and a degraded
 * axis can lie beyond arm_tilt_max_rad of the level frame (tilted_hexa
 * without rotor 1: 30.9 deg), which would refuse every later arm request.
 * The failures themselves are forgotten on arming (telemetry shows them
 * until then). */
static void restore_actuation(fc_t *fc)
{
    if (!fc->degraded) return;
    fc->act = fc->act_init;
    ctl_set_actuation(&fc->ctl, &fc->act);
    (void)set_priority_for(fc, &fc->act);
    fc->degraded = 0;
}

/* residual of the rotor observer below -(abs + rel phi) for fail_detect_s: failed */
static void detect_failures(fc_t *fc, fc_output_t *out, int armed)
{
    const fc_params_t *p = &fc->prm;
    /* the numbers in locals: the stores below are floats too, so the
     * compiler would otherwise load them again for every rotor */
    const float a = fm_clampf(p->fail_lpf_rad_s * p->dt_s, 0.0f, 1.0f), dt = p->dt_s;
    const float thr_abs = p->fail_abs_rad_s, thr_rel = p->fail_rel, detect_s = p->fail_detect_s;
    const float *resid = fc->mix.obs.residual_rad_s, *phi = fc->mix.obs.phi_rad_s;
    const int n = fc->n;
    int n_failed = 0;
    for (uint32_t m = fc->failed_mask; m; m &= m - 1u) n_failed++; /* bits set */
    /* rotors not watched: all of them on the ground, else the failed ones */
    const uint32_t unwatched = (armed && fc->ctl.air.airborne) ? fc->failed_mask : 0xffffffffu;
    const uint32_t measured = fc->mix.obs.measured_mask;
    float *lpf = fc->resid_lpf, *fail_s = fc->fail_s;
    for (int i = 0; i < n; i++) {
        uint32_t bit = 1u << i;
        if (!(measured & bit)) continue;
        float r = lpf[i] + a * (resid[i] - lpf[i]);
        lpf[i] = r;
        if (unwatched & bit) { fail_s[i] = 0.0f; continue; }
        float thr = thr_abs + thr_rel * phi[i];
        float t_fail = r < -thr ? fail_s[i] + dt : 0.0f;
        fail_s[i] = t_fail;
        if (t_fail >= detect_s && n_failed + 3 < n) {
            fc->failed_mask |= bit;
            n_failed++;
            push_event(fc, out, TLM_EV_ROTOR_FAILED, fc->fs.state, fc->fs.state, FS_R_NONE, (uint32_t)i);
            if (fc->act.force_rank >= 3) {
                int rank = degrade_actuation(fc);
                if (rank < 3)
                    push_event(fc, out, TLM_EV_ACTUATION, fc->fs.state, fc->fs.state, FS_R_NONE,
                               rank < 0 ? 0xffffffffu : (uint32_t)rank | ((uint32_t)i << 8));
            }
        }
    }
}

/* One bench-mode period: the profile's duties to the ESCs (the driven ones
 * as running motors, the others stopped), the rotor observer advanced under
 * them, the log record out. */
static void bench_drive(fc_t *fc, const fc_input_t *in, float vcc, fc_output_t *out)
{
    bench_in_t bi;
    memset(&bi, 0, sizeof bi);
    bi.t_us = fc->t_ms * 1000u + fc->t_us_frac;
    bi.link_frame = in->cmd.link_alive;
    bi.stop_cmd = in->bench_stop;
    bi.armed = fs_is_armed(fc->fs.state);
    bi.vbat_v = in->vbat_v;
    bi.current_a = in->ibat_a;
    /* eRPM = phi (rad/s) x pole pairs x 60 / (2 pi) */
    float k_erpm = 0.5f * (float)fc->motor_poles * 60.0f / (2.0f * FM_PI_F);
    for (int i = 0; i < AR_MAX_ROTORS; i++)
        bi.erpm[i] = (i < fc->n && (in->rotor_speed_valid & (1u << i))) ? in->rotor_speed_rad_s[i] * k_erpm
                                                                         : -1.0f;
    float duty[AR_MAX_ROTORS];
    bench_step(&fc->bench, &bi, duty, &out->bench_record);
    out->bench_record_new = 1;
    out->bench_active = (uint8_t)bench_active(&fc->bench);
    for (int i = 0; i < fc->n; i++) {
        /* once the run ends (done or aborted) every ESC gets its stop value */
        int driven = out->bench_active && ((fc->bench.cfg.motor_mask >> i) & 1u);
        out->duty[i] = driven ? duty[i] : 0.0f;
        mixer_esc_value(&fc->mix, out->duty[i], driven, &out->dshot_value[i], &out->pulse_us[i]);
    }
    fc->mix_be->advance(&fc->mix, &fc->mix_fx, out->duty, vcc, fc->prm.dt_s);
}

void fc_step(fc_t *fc, const fc_input_t *in, fc_output_t *out)
{
    const fc_params_t *p = &fc->prm;
    float dt = p->dt_s;
    int n = fc->n;
    /* every other field of the record is written below */
    out->tlm.n_events = 0;
    for (int k = 0; k < TLM_EVENTS_PER_STEP; k++) tlm_event_clear(&out->tlm.events[k]);
    out->n_rotors = n;
    fc->steps++;
    fc_clock_tick(fc);

    /* 1. sensor health */
    uint32_t faults = fs_sensors_check(&fc->sens, &p->fs, in->gyro_rad_s, in->accel_m_s2, in->vbat_v);
    int pos_sample = in->ext_pos_new && finite_n(in->ext_pos_w_m, 3) && fm_fabsf(in->ext_pos_w_m[0]) < 1e4f &&
                     fm_fabsf(in->ext_pos_w_m[1]) < 1e4f && fm_fabsf(in->ext_pos_w_m[2]) < 1e4f;
    if (in->ext_pos_new && !pos_sample) faults |= FS_SENS_POS_BAD;
    float vcc = (faults & FS_SENS_VBAT) ? fc->mix.mp.vcc_v : in->vbat_v;
    vcc = fc->vcc_prev_v + fm_clampf(100.0f * dt, 0.0f, 1.0f) * (vcc - fc->vcc_prev_v);
    fc->vcc_prev_v = vcc;

    /* 2. rotor observer: correct with measured speeds, watch the residual */
    uint32_t valid = in->rotor_speed_valid & ((n >= 32) ? 0xffffffffu : ((1u << n) - 1u));
    fc->mix_be->observe(&fc->mix, &fc->mix_fx, in->rotor_speed_rad_s, valid);
    detect_failures(fc, out, fs_is_armed(fc->fs.state));

    /* 3. estimate */
    int gyro_ok = !(faults & FS_SENS_GYRO_ANY), acc_ok = !(faults & FS_SENS_ACC_ANY);
    if (gyro_ok) est_predict(&fc->est, in->gyro_rad_s, acc_ok ? in->accel_m_s2 : NULL, fc->fs.state == FS_DISARMED);
    if (pos_sample) est_update_pos(&fc->est, in->ext_pos_w_m);
    if (in->ext_vel_new && finite_n(in->ext_vel_w_m_s, 3)) est_update_vel(&fc->est, in->ext_vel_w_m_s);
    if (in->ext_yaw_new && fm_isfinitef(in->ext_yaw_rad)) est_update_yaw(&fc->est, in->ext_yaw_rad);
    int pos_ok = est_pos_ok(&fc->est);
    if (fc->est.have_pos && !pos_ok) faults |= FS_SENS_POS_STALE;
    if (faults & ~fc->faults_prev)
        push_event(fc, out, TLM_EV_SENSOR, fc->fs.state, fc->fs.state, FS_R_NONE, faults & ~fc->faults_prev);
    fc->faults_prev = faults;

    /* 4. arming and failsafe */
    const fc_cmd_t *cmd = &in->cmd;
    int cmd_ok = cmd_valid(cmd);
    fs_inputs_t fi; /* every field set below (field by field: a memset call costs more) */
    fi.thrust_low = 0;
    fi.tilt_rad = 0.0f;
    fi.landed = 0;
    fi.land_request = 0;
    /* bench mode: started only while disarmed; while it runs, arming is ignored */
    if (in->bench_start && fc->fs.state == FS_DISARMED && !bench_active(&fc->bench)) {
        uint32_t t_us = fc->t_ms * 1000u + fc->t_us_frac;
        if (bench_start(&fc->bench, in->bench_start, t_us, 0) != 0)
            push_event(fc, out, TLM_EV_BENCH, fc->fs.state, fc->fs.state, FS_R_NONE, 0xffffffffu);
    }
    int benching = bench_active(&fc->bench);
    fi.arm_request = benching ? 0 : (cmd_ok ? cmd->arm : (fs_is_armed(fc->fs.state) ? 1 : 0));
    fi.link_alive = cmd->link_alive && cmd_ok;
    fi.land_request = cmd_ok && cmd->land;
    fi.airframe_ok = fc->ok;
    fi.estimate_ready = fc->est.att_init;
    fi.pos_ok = pos_ok;
    fi.sensor_faults = faults;
    fi.needs_position = cmd_ok && cmd->mode == FC_MODE_POSITION &&
                        (fc->fs.state == FS_DISARMED || fc->fs.state == FS_ARMED);
    if (fc->fs.state == FS_DISARMED) { /* only the arming check reads these (fi is zeroed) */
        if (cmd_ok && cmd->mode == FC_MODE_POSITION)
            fi.thrust_low = cmd->p_w_m[2] <= fc->est.p_w_m[2] + 0.3f;
        else
            fi.thrust_low = cmd_ok && cmd->throttle <= p->arm_throttle_max;
        float u_w[3];
        quat_rotate_f(fc->est.q_bw, fc->act.thrust_axis_b, u_w);
        fi.tilt_rad = fm_atan2f(fm_sqrtf(u_w[0] * u_w[0] + u_w[1] * u_w[1]), u_w[2]);
    }
    fi.att_error_rad = fc->att_err_prev;
    if (fc->fs.state == FS_LAND) /* only the landing check reads it */
        fi.landed = fc->thrust_up_prev_n < p->landed_thrust_frac * fc->mix.mp.mass_kg * G_F &&
                    vec3_norm_f(fc->est.v_w_m_s) < p->landed_speed_m_s;
    fs_event_t ev;
    if (fs_step(&fc->fs, &fi, &ev))
        push_event(fc, out, ev.from == ev.to ? TLM_EV_ARM_REFUSED : TLM_EV_STATE, (uint8_t)ev.from,
                   (uint8_t)ev.to, (uint8_t)ev.reason, 0);
    fs_state_t st = fc->fs.state;

    ctl_state_t cs;
    memcpy(cs.q_bw, fc->est.q_bw, sizeof cs.q_bw);
    memcpy(cs.w_b_rad_s, fc->est.w_b_rad_s, sizeof cs.w_b_rad_s);
    memcpy(cs.p_w_m, fc->est.p_w_m, sizeof cs.p_w_m);
    memcpy(cs.v_w_m_s, fc->est.v_w_m_s, sizeof cs.v_w_m_s);
    /* the specific force less the accelerometer error the position fusion
     * learned, so the disturbance observer does not take a bias for a push */
    float err_b[3];
    quat_rotate_inv_f(fc->est.q_bw, fc->est.acc_err_w_m_s2, err_b);
    for (int k = 0; k < 3; k++) cs.f_b_m_s2[k] = fc->est.f_b_m_s2[k] - (pos_ok ? err_b[k] : 0.0f);
    cs.pos_ok = pos_ok;
    if (st != fc->state_prev) {
        if (st == FS_DISARMED) {
            restore_actuation(fc);
            fc->yaw_free = 0;
        }
        if (st == FS_ARMED && fc->state_prev == FS_DISARMED) {
            ctl_reset(&fc->ctl, &cs);
            fc->failed_mask = 0;
            memset(fc->fail_s, 0, sizeof fc->fail_s);
        }
        if ((st == FS_HOLD) || (st == FS_LAND && fc->state_prev != FS_HOLD)) {
            memcpy(fc->hold_p, fc->est.p_w_m, sizeof fc->hold_p);
            fc->hold_yaw = est_yaw_of(fc->est.q_bw);
        }
        fc->state_prev = (uint8_t)st;
    }

    /* 5. controller */
    ctl_cmd_t cc;
    ctl_cmd_clear(&cc);
    if (st == FS_DISARMED) {
        cc.mode = CTL_IDLE;
    } else if (st == FS_ARMED && cmd_ok) {
        cc.yaw_rad = cmd->yaw_rad;
        memcpy(cc.q_bw, cmd->q_bw, sizeof cc.q_bw);
        cc.throttle = cmd->throttle;
        if (cmd->mode == FC_MODE_POSITION) {
            cc.mode = CTL_POSITION;
            cc.waypoint = cmd->waypoint;
            memcpy(cc.p_w_m, cmd->p_w_m, sizeof cc.p_w_m);
            memcpy(cc.v_w_m_s, cmd->v_w_m_s, sizeof cc.v_w_m_s);
            memcpy(cc.a_w_m_s2, cmd->a_w_m_s2, sizeof cc.a_w_m_s2);
            cc.use_q = cmd->use_q;
        } else if (cmd->mode == FC_MODE_ATTITUDE) {
            cc.mode = CTL_ATTITUDE;
        } else {
            cc.mode = CTL_RATE;
            memcpy(cc.rate_b_rad_s, cmd->rate_b_rad_s, sizeof cc.rate_b_rad_s);
        }
    } else if (st == FS_ARMED || st == FS_HOLD) {
        /* hold where the link was lost (or the command went bad) */
        if (st == FS_ARMED && !fc->cmd_bad_prev) {
            memcpy(fc->hold_p, fc->est.p_w_m, sizeof fc->hold_p);
            fc->hold_yaw = est_yaw_of(fc->est.q_bw);
        }
        cc.mode = pos_ok ? CTL_POSITION : CTL_LAND_BLIND;
        cc.waypoint = 1;
        memcpy(cc.p_w_m, fc->hold_p, sizeof cc.p_w_m);
        cc.yaw_rad = fc->hold_yaw;
    } else {
        cc.mode = pos_ok ? CTL_LAND : CTL_LAND_BLIND;
        cc.yaw_rad = fc->hold_yaw;
    }
    /* A frame that lost a rotor may have lost its heading too (a flat PNPNPN
     * hexa: the remaining rotors cannot cancel their reaction torque). Once
     * yaw stays saturated for FC_YAW_FREE_S after a failure, the heading is
     * let go until it is disarmed (cleared with the actuation above): no
     * heading error, the yaw loop keeps only its rate damping, instead of a
     * heading error that grows, wraps through 180 deg and flips the wanted
     * yaw torque (the allocation then jumps between its extremes). */
    if (fc->failed_mask && fs_is_armed(st) && (fc->fb.unmet_axes & (1u << ALLOC_TZ))) fc->yaw_sat_s += fc->prm.dt_s;
    else fc->yaw_sat_s = 0.0f;
    if (fc->yaw_sat_s >= FC_YAW_FREE_S) fc->yaw_free = 1;
    cc.heading_free = fc->yaw_free;
    fc->cmd_bad_prev = (uint8_t)(st == FS_ARMED && !cmd_ok);
    ctl_out_t co;
    ctl_step(&fc->ctl, &cc, &cs, &fc->fb, &co);
    fc->att_err_prev = st == FS_DISARMED ? 0.0f : co.att_err_rad;
    fc->thrust_up_prev_n = co.f_w_n[2];

    /* 6. mixer */
    int armed = fs_is_armed(st);
    mixer_input_t mi;
    mixer_output_t mo;
    memcpy(mi.wrench, co.force_b_n, sizeof co.force_b_n);
    memcpy(mi.wrench + 3, co.torque_b_nm, sizeof co.torque_b_nm);
    mi.vcc_v = vcc;
    mi.phi_est_rad_s = NULL; /* the mixer's own observer, corrected above */
    mi.dt_s = dt;
    mi.failed_mask = fc->failed_mask;
    mi.armed = armed;
    float phi0[AR_MAX_ROTORS], phim[AR_MAX_ROTORS];
    memcpy(phi0, fc->mix.obs.phi_rad_s, sizeof phi0);
    out->bench_active = 0;
    out->bench_record_new = 0;
    if (benching && !armed) {
        bench_drive(fc, in, vcc, out);
        memset(&mo, 0, sizeof mo);
        for (int i = n; i < AR_MAX_ROTORS; i++) { out->duty[i] = 0.0f; out->dshot_value[i] = 0; out->pulse_us[i] = 0.0f; }
    } else {
        fc->mix_be->step(&fc->mix, &fc->mix_fx, &mi, &mo); /* also advances the observer over the period */
        /* whole arrays: the mixer's are 0 beyond rotor n */
        memcpy(out->duty, mo.duty, sizeof out->duty);
        memcpy(out->dshot_value, mo.dshot_value, sizeof out->dshot_value);
        memcpy(out->pulse_us, mo.pulse_us, sizeof out->pulse_us);
    }
    if (fc->bench.state != fc->bench_state_prev) {
        push_event(fc, out, TLM_EV_BENCH, fc->fs.state, fc->fs.state, FS_R_NONE,
                   (uint32_t)fc->bench.state | ((uint32_t)fc->bench.abort_reason << 8));
        fc->bench_state_prev = (uint8_t)fc->bench.state;
    }
    fc->fb.unmet_axes = armed ? mo.sat_axes : 0;

    /* 7. the predicted actual wrench at the observer's mid-period speeds feeds
     * the next period's disturbance observer */
    for (int i = 0; i < n; i++) phim[i] = 0.5f * (phi0[i] + fc->mix.obs.phi_rad_s[i]);
    model_wrench_f(&fc->mix.mp, phim, out->duty, vcc, fc->fb.force_pred_b_n, fc->fb.torque_pred_b_nm);

    /* 8. telemetry */
    fc_telemetry_t *t = &out->tlm;
    t->t_ms = fc_time_ms(fc);
    t->state = (uint8_t)st;
    t->reason = (uint8_t)fc->fs.reason;
    t->mode = cmd_ok ? cmd->mode : 0xff;
    t->ctl_mode = (uint8_t)cc.mode;
    t->sensor_faults = faults;
    t->failed_rotors = fc->failed_mask;
    t->unmet_axes = fc->fb.unmet_axes;
    t->saturated = armed && (mo.at_max_mask || mo.duty_sat_mask || mo.sat_axes);
    t->pos_ok = (uint8_t)pos_ok;
    t->airborne = (uint8_t)fc->ctl.air.airborne;
    memcpy(t->q_est, fc->est.q_bw, sizeof t->q_est);
    memcpy(t->p_est_m, fc->est.p_w_m, sizeof t->p_est_m);
    memcpy(t->v_est_m_s, fc->est.v_w_m_s, sizeof t->v_est_m_s);
    memcpy(t->gyro_bias_rad_s, fc->est.gyro_bias_rad_s, sizeof t->gyro_bias_rad_s);
    memcpy(t->ref_p_m, co.ref_p_w_m, sizeof t->ref_p_m);
    memcpy(t->ref_v_m_s, co.ref_v_w_m_s, sizeof t->ref_v_m_s);
    memcpy(t->q_d, co.q_d, sizeof t->q_d);
    t->att_err_rad = fc->att_err_prev;
    memcpy(t->wrench_wanted, mi.wrench, sizeof t->wrench_wanted);
    memcpy(t->wrench_achieved, mo.wrench_achieved, sizeof t->wrench_achieved);
    memcpy(t->dist_force_b_n, fc->ctl.dob.f_b_n, sizeof t->dist_force_b_n);
    memcpy(t->dist_torque_b_nm, fc->ctl.dob.tau_b_nm, sizeof t->dist_torque_b_nm);
    t->vbat_v = vcc;
    t->n_rotors = n;
    memcpy(t->phi_est_rad_s, fc->mix.obs.phi_rad_s, sizeof t->phi_est_rad_s);
    memcpy(t->residual_rad_s, fc->resid_lpf, sizeof t->residual_rad_s);
}
