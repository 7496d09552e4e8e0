/* firmware/fc.c - the flight stack: set-up (fc_init: actuation, authority,
 * the degraded actuation per rotor, parameters) and one control period
 * (fc_step: the named steps at the end of this file, in the order fc.h gives). */
#include <string.h>
#include "firmware/fc.h"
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

/* A set-up allocation of w on the allocator of order prio: *res, and the
 * sum of |unmet| over the first n_axes axes (the mixer drops its warm start). */
static float probe_miss(fc_t *fc, mixer_priority_t prio, const float w[ALLOC_AXES], const float *fmin,
                        const float *fmax, int n_axes, alloc_result_t *res)
{
    mixer_probe(&fc->mix, prio, w, fmin, fmax, res);
    float miss = 0.0f;
    for (int k = 0; k < n_axes; k++) miss += fm_fabsf(res->unmet[k]);
    return miss;
}

/* The largest demand along wrench axis `axis` (sign +-1), on top of `base`,
 * that the allocator meets within tol, by 24 bisection steps on [0, hi]. */
static float reach_at_hover(fc_t *fc, mixer_priority_t prio, const float base[ALLOC_AXES], int axis, float sign,
                            float hi, float tol, const float *fmin, const float *fmax)
{
    float lo = 0.0f;
    alloc_result_t res;
    for (int it = 0; it < 24; it++) {
        float mid = 0.5f * (lo + hi), ww[ALLOC_AXES];
        for (int k = 0; k < ALLOC_AXES; k++) ww[k] = base[k];
        ww[axis] = sign * mid;
        if (probe_miss(fc, prio, ww, fmin, fmax, ALLOC_AXES, &res) > tol) hi = mid; else lo = mid;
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

/* The controller's view of the mixer's controllable-directions report: the
 * force directions of force_dirs and the main thrust axis (the rotors'
 * summed axes in those directions); the mixer's priorities for flight with
 * them. Returns 0, or -1 for a frame that cannot fly. */
static int actuation_directions(fc_t *fc, ctl_actuation_t *act)
{
    const model_params_f *mp = mixer_model(&fc->mix);
    int n = fc->n;
    memset(act, 0, sizeof *act);
    alloc_rank_t rk;
    if (mixer_rank(&fc->mix, &rk) < 0) return -1;
    force_dirs(&rk, act, 0.9f);
    if (act->force_rank == 0 || act->torque_rank < 3) return -1;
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
    return mixer_set_priority(&fc->mix, flight_priority(act)) == MIXER_OK ? 0 : -1;
}

/* Authority by the allocator itself, with the flight priorities: the largest
 * thrust along u with zero torque, the mean rotor speed at hover, the torque
 * margin about each body axis at hover and (fully actuated) the side force
 * reachable at hover. */
static void actuation_authority(fc_t *fc, ctl_actuation_t *act, float *hover_speed)
{
    const model_params_f *mp = mixer_model(&fc->mix);
    const mixer_priority_t prio = flight_priority(act);
    int n = fc->n;
    float fmin[AR_MAX_ROTORS], fmax[AR_MAX_ROTORS];
    mixer_nominal_bounds(&fc->mix, 0, fmin, fmax);
    alloc_result_t res;
    float weight = mp->mass_kg * G_F, w[ALLOC_AXES] = {0};
    for (int k = 0; k < 3; k++) w[k] = 10.0f * weight * act->thrust_axis_b[k];
    mixer_probe(&fc->mix, prio, w, fmin, fmax, &res);
    act->thrust_max_n = vec3_dot_f(res.wrench, act->thrust_axis_b);
    for (int k = 0; k < 3; k++) w[k] = weight * act->thrust_axis_b[k];
    mixer_probe(&fc->mix, prio, w, fmin, fmax, &res);
    float sp = 0.0f;
    for (int i = 0; i < n; i++) sp += motor_speed_for_thrust_f(mp, res.f_n[i]);
    *hover_speed = sp / (float)n;
    /* the largest torque about each body axis (the smaller of the two signs)
     * the allocator meets while holding the weight */
    for (int ax = 0; ax < 3; ax++) {
        float m_ax = 1e30f;
        for (int sgn = 0; sgn < 2; sgn++) {
            float lo = reach_at_hover(fc, prio, w, 3 + ax, sgn ? -1.0f : 1.0f, weight, 1e-4f * weight, fmin, fmax);
            if (lo < m_ax) m_ax = lo;
        }
        act->torque_margin_nm[ax] = m_ax;
    }
    if (act->force_rank >= 3) {
        /* side force at hover on each horizontal body axis (both signs) */
        const float up[ALLOC_AXES] = {0, 0, weight, 0, 0, 0};
        float lat = 1e30f;
        for (int ax = 0; ax < 4; ax++) {
            float lo = reach_at_hover(fc, prio, up, ax & 1, (ax & 2) ? -1.0f : 1.0f, 2.0f * weight, 1e-3f * weight,
                                      fmin, fmax);
            if (lo < lat) lat = lo;
        }
        act->lateral_max_n = lat;
    }
}

/* One candidate hover axis d (unit, body) without the rotors of `failed`:
 * the allocation of m g along d at zero torque with the flight priorities
 * (roll/pitch > forces > yaw). Returns its score, or -1e30 when the force or
 * roll/pitch is missed by more than 1e-3 m g; *lo = the smallest share of a
 * working rotor's thrust range left free below its thrust. Score: the
 * headroom above (the smallest share free above: climb and attitude
 * authority) less the unmet yaw torque (what spins the frame up) in units of
 * the torque that spins it up at FC_DEGRADE_SPIN_RAD_S2 (j_u: inertia about d). */
static float hover_probe(fc_t *fc, mixer_priority_t prio, uint32_t failed, const float d[3], const float *fmin,
                         const float *fmax, float *lo)
{
    const model_params_f *mp = mixer_model(&fc->mix);
    const float weight = mp->mass_kg * G_F;
    float w[ALLOC_AXES] = {0};
    for (int k = 0; k < 3; k++) w[k] = weight * d[k];
    alloc_result_t res;
    float miss = probe_miss(fc, prio, w, fmin, fmax, 5, &res);
    if (res.status < 0 || !(miss < 1e-3f * weight)) return -1e30f;
    float m_lo = 1.0f, m_hi = 1.0f;
    for (int i = 0; i < fc->n; i++) {
        float range = fmax[i] - fmin[i];
        if ((failed & (1u << i)) || !(range > 0.0f)) continue;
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

/* The hover axis u (within FC_DEGRADE_TILT_RAD of u0) with the best
 * hover_probe: a grid of 8 tilts x 16 azimuths, then two finer 5 x 5 grids
 * around the best (161 allocations). Returns 1 and u, or 0 when none hovers. */
static int best_hover_axis(fc_t *fc, mixer_priority_t prio, uint32_t failed, const float u0[3], const float *fmin,
                           const float *fmax, float u[3])
{
    /* an orthonormal frame (e1, e2, u0) around the old axis */
    float e1[3] = {1.0f, 0.0f, 0.0f}, e2[3];
    if (fm_fabsf(u0[0]) > 0.7f) { e1[0] = 0.0f; e1[1] = 1.0f; }
    float d0 = vec3_dot_f(e1, u0);
    for (int k = 0; k < 3; k++) e1[k] -= d0 * u0[k];
    float ne = vec3_norm_f(e1);
    for (int k = 0; k < 3; k++) e1[k] /= ne;
    vec3_cross_f(u0, e1, e2);
    float best_sc = -1e30f, best_lo = -1e30f, best_tilt = 0.0f, best_az = 0.0f;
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
                float sc = hover_probe(fc, prio, failed, d, fmin, fmax, &lo);
                if (sc < -1e29f || (found && !hover_better(sc, lo, best_sc, best_lo))) continue;
                found = 1;
                best_sc = sc; best_lo = lo; best_tilt = tilt; best_az = az;
                for (int k = 0; k < 3; k++) u[k] = d[k];
            }
        tilt_step *= 0.4f;
        az_step *= 0.4f;
    }
    return found;
}

/* The actuation of a fully actuated frame (fc->act) without rotor i, into
 * *d. While three force directions are left at zero torque and it can still
 * hover as it did (m g along the old axis at zero torque, its own
 * priorities) nothing changes (3). Otherwise it flies as an underactuated
 * frame, along the hover axis u of best_hover_axis: such a frame may have no
 * hover at zero torque with thrust to spare (the tilted hexa without rotor
 * 1: at zero yaw torque the opposite rotor sits on its lower bound), so u
 * trades yaw for margin, as a flat hexa without a rotor does, with the
 * allocator's roll/pitch > forces > yaw. It pushes along u and, where the
 * zero-torque plane has a second direction, along that (force_rank 2).
 * thrust_max is the allocator's largest force along u. -1: no hover left. */
static void degraded_for_rotor(fc_t *fc, int i, fc_degraded_t *d)
{
    const uint32_t failed = 1u << i;
    const model_params_f *mp = mixer_model(&fc->mix);
    const float weight = mp->mass_kg * G_F, *u0 = fc->act.thrust_axis_b;
    memset(d, 0, sizeof *d);
    d->force_rank = -1;
    alloc_rank_t rk;
    if (mixer_rank_without(&fc->mix, failed, &rk) < 0) return;
    ctl_actuation_t act = fc->act;
    /* eigenvalue 1 strictly: 1 - |c_f|^2 for a lost direction c can be
     * near 1 when c is mostly torque (0.91 on the tilted hexa) */
    force_dirs(&rk, &act, 0.999f);
    if (act.force_rank == 0 || act.torque_rank < 3) return;
    float fmin[AR_MAX_ROTORS], fmax[AR_MAX_ROTORS];
    mixer_nominal_bounds(&fc->mix, failed, fmin, fmax);
    /* every probe here on the allocator of the degraded priorities, so that
     * the one flying now is left as the authority probes left it; whether
     * the old hover is still feasible does not depend on the order */
    const mixer_priority_t prio = MIXER_PRIO_FORCE_OVER_YAW;
    alloc_result_t res;
    if (act.force_rank >= 3) {
        const float w0[ALLOC_AXES] = {weight * u0[0], weight * u0[1], weight * u0[2], 0.0f, 0.0f, 0.0f};
        float miss = probe_miss(fc, prio, w0, fmin, fmax, ALLOC_AXES, &res);
        if (res.status >= 0 && miss < 1e-3f * weight) { d->force_rank = 3; return; }
        act.force_rank = 1; /* along u only: the controller's underactuated path */
    }
    float u[3] = {u0[0], u0[1], u0[2]};
    if (!best_hover_axis(fc, prio, failed, u0, fmin, fmax, u)) return;
    /* the thrust limit along u: a far demand, roll/pitch held first */
    float w[ALLOC_AXES] = {0};
    for (int k = 0; k < 3; k++) w[k] = 10.0f * weight * u[k];
    mixer_probe(&fc->mix, prio, w, fmin, fmax, &res);
    float t_max = vec3_dot_f(res.wrench, u);
    if (!(t_max > weight)) return;
    float v[3] = {0.0f, 0.0f, 0.0f};
    if (act.force_rank == 2) {
        int r = fm_fabsf(vec3_dot_f(act.force_basis_b[0], u)) < fm_fabsf(vec3_dot_f(act.force_basis_b[1], u)) ? 0 : 1;
        float dv = vec3_dot_f(act.force_basis_b[r], u);
        for (int k = 0; k < 3; k++) v[k] = act.force_basis_b[r][k] - dv * u[k];
        float nv = vec3_norm_f(v);
        if (nv > 0.1f) for (int k = 0; k < 3; k++) v[k] /= nv;
        else act.force_rank = 1;
    }
    d->force_rank = (int8_t)act.force_rank;
    for (int k = 0; k < 3; k++) {
        d->thrust_axis_b[k] = u[k];
        d->side_b[k] = act.force_rank == 2 ? v[k] : 0.0f;
    }
    d->thrust_max_n = t_max;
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
    int ok = fc->n > 0 && mixer_setup(fc, af) == 0; /* mixer_init makes the float model */
    const model_params_f *mp = mixer_model(&fc->mix);
    float hover = 0.0f;
    if (ok) {
        ok = actuation_directions(fc, &fc->act) == 0;
        if (ok) actuation_authority(fc, &fc->act, &hover);
        ok = ok && fc_params_default(&fc->prm, mp, &fc->act, hover, dt_s) == 0;
        /* a vehicle that cannot turn about some axis while it hovers is not flyable */
        for (int k = 0; k < 3 && ok; k++)
            if (!(fc->act.torque_margin_nm[k] >= FC_MIN_HOVER_ALPHA_RAD_S2 * mp->inertia_kg_m2[k][k])) ok = 0;
    }
    if (ok && fc->act.force_rank >= 3) {
        /* each rotor's degraded actuation, now: the period that declares a
         * failure only switches to it (the search is ~160 allocations). Last
         * rotor first, so that the allocator of the degraded priorities is
         * left as the search of rotor 1 leaves it. */
        for (int i = fc->n - 1; i >= 0; i--) degraded_for_rotor(fc, i, &fc->degrade.by_rotor[i]);
        fc->degrade.have_table = 1;
    }
    if (!ok) {
        params_fallback(&fc->prm, mp, dt_s);
        memset(&fc->act, 0, sizeof fc->act);
        fc->act.thrust_axis_b[2] = 1.0f;
        fc->act.force_rank = 1;
        fc->act.force_basis_b[0][2] = 1.0f;
        fc->degrade.have_table = 0;
    }
    fc->ok = ok;
    fc->degrade.act_init = fc->act;
    /* the per-period arithmetic, quantised from the configured float mixer
     * (a constant default: the backend not named is not linked) */
    if (!backend) backend = AR_MIXER_FIXED ? &mixer_backend_fixed : &mixer_backend_float;
    (void)mixer_use_backend(&fc->mix, backend, dt_s); /* falls back to float where fixed cannot run */
    fc->motor_poles = af->motor_poles > 0 ? af->motor_poles : 14;
    fc->prm.dt_s = dt_s;
    fc->clock.dt_us = (uint32_t)(dt_s * 1e6f + 0.5f);
    est_init(&fc->est, &fc->prm.est);
    ctl_init(&fc->ctl, &fc->prm.ctl, &fc->act);
    fs_init(&fc->fs, &fc->prm.fs);
    fs_sensors_init(&fc->sens.checks);
    tlm_queue_init(&fc->events);
    fc->sens.vcc_v = mp->vcc_v;
    return ok ? 0 : -1;
}

/* ---- one control period ------------------------------------------------ */

/* What the steps of one period hand each other: each member is written by
 * the step named before it is read. */
typedef struct {
    uint32_t faults;            /* FS_SENS_* of this period (check_sensors, estimate) */
    int pos_sample;             /* a usable external position sample (check_sensors) */
    float vcc_v;                /* rail voltage for the mixer (check_sensors) */
    int pos_ok;                 /* the estimate has a fresh position (estimate) */
    int cmd_ok;                 /* in->cmd is valid (run_failsafe) */
    int benching;               /* a bench profile drives the ESCs (run_failsafe) */
    fs_state_t st;              /* failsafe state of this period (run_failsafe) */
    int armed;                  /* fs_is_armed(st) */
    ctl_state_t cs;             /* the controller's view of the estimate (track_modes) */
    ctl_cmd_t cc;               /* what the controller is asked (controller_command) */
    ctl_out_t co;               /* what it wants (controller_command) */
    mixer_input_t mi;           /* the mixer's input and output (mix) */
    mixer_output_t mo;
} fc_period_t;

static void fc_clock_tick(fc_clock_t *c)
{
    c->t_us_frac += c->dt_us;
    while (c->t_us_frac >= 1000u) {
        c->t_us_frac -= 1000u;
        c->t_ms++;
    }
}

static void push_event(fc_t *fc, fc_output_t *out, uint8_t kind, uint8_t from, uint8_t to, uint8_t reason,
                       uint32_t arg)
{
    const tlm_event_t ev = {.t_ms = fc->clock.t_ms, .kind = kind, .from = from, .to = to, .reason = reason, .arg = arg};
    tlm_add_event(&out->tlm, &fc->events, &ev);
}

/* an event of the current state (no transition) */
static void push_note(fc_t *fc, fc_output_t *out, uint8_t kind, uint32_t arg)
{
    push_event(fc, out, kind, (uint8_t)fc->fs.state, (uint8_t)fc->fs.state, FS_R_NONE, arg);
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

/* A rotor was declared failed: a fully actuated frame switches to the
 * actuation fc_init worked out for it (fc_degraded_t) and the mixer to its
 * priorities (a switch: both orders are configured). Only a first failure
 * is in the table; after a second one on a frame still fully actuated the
 * actuation is kept. Returns the force directions flown now (1, 2; 3:
 * unchanged) or -1 (kept: no hover at zero torque, or not in the table). */
static int degrade_actuation(fc_t *fc, int rotor)
{
    const uint32_t failed = fc->failure.failed_mask;
    if (!fc->degrade.have_table || (failed & (failed - 1u))) return -1;
    const fc_degraded_t *d = &fc->degrade.by_rotor[rotor];
    if (d->force_rank != 1 && d->force_rank != 2) return d->force_rank;
    ctl_actuation_t act = fc->act;
    act.force_rank = d->force_rank;
    act.torque_rank = 3;
    memset(act.force_basis_b, 0, sizeof act.force_basis_b);
    for (int k = 0; k < 3; k++) {
        act.force_basis_b[0][k] = d->thrust_axis_b[k];
        act.force_basis_b[1][k] = d->side_b[k];
        act.thrust_axis_b[k] = d->thrust_axis_b[k];
    }
    act.thrust_max_n = d->thrust_max_n;
    act.lateral_max_n = 0.0f;
    if (mixer_set_priority(&fc->mix, flight_priority(&act)) != MIXER_OK) return -1;
    fc->act = act;
    ctl_set_actuation(&fc->ctl, &act);
    fc->degrade.degraded = 1;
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
    if (!fc->degrade.degraded) return;
    fc->act = fc->degrade.act_init;
    ctl_set_actuation(&fc->ctl, &fc->act);
    (void)mixer_set_priority(&fc->mix, flight_priority(&fc->act));
    fc->degrade.degraded = 0;
}

/* One bench-mode period: the profile's duties to the ESCs (the driven ones
 * as running motors, the others stopped), the rotor observer advanced under
 * them, the log record out. */
static void bench_drive(fc_t *fc, const fc_input_t *in, float vcc, fc_output_t *out)
{
    bench_in_t bi;
    memset(&bi, 0, sizeof bi);
    bi.t_us = fc->clock.t_ms * 1000u + fc->clock.t_us_frac;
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
    mixer_advance(&fc->mix, out->duty, vcc, fc->prm.dt_s);
}

/* 1. Sensor health: the monitors' faults, the external position sample's
 * sanity, and the rail voltage the mixer gets (nominal when the battery
 * reading is bad, low-passed at 100 rad/s). */
static void check_sensors(fc_t *fc, const fc_input_t *in, fc_period_t *pd)
{
    const fc_params_t *p = &fc->prm;
    pd->faults = fs_sensors_check(&fc->sens.checks, &p->fs, in->gyro_rad_s, in->accel_m_s2, in->vbat_v);
    pd->pos_sample = in->ext_pos_new && finite_n(in->ext_pos_w_m, 3) && fm_fabsf(in->ext_pos_w_m[0]) < 1e4f &&
                     fm_fabsf(in->ext_pos_w_m[1]) < 1e4f && fm_fabsf(in->ext_pos_w_m[2]) < 1e4f;
    if (in->ext_pos_new && !pd->pos_sample) pd->faults |= FS_SENS_POS_BAD;
    float vcc = (pd->faults & FS_SENS_VBAT) ? mixer_model(&fc->mix)->vcc_v : in->vbat_v;
    fc->sens.vcc_v += fm_clampf(100.0f * p->dt_s, 0.0f, 1.0f) * (vcc - fc->sens.vcc_v);
    pd->vcc_v = fc->sens.vcc_v;
}

/* 2. Rotor observer: correct with the measured speeds, then watch each
 * rotor's residual: below -(abs + rel phi) for fail_detect_s while airborne:
 * failed (at most n - 4 rotors: the rest must still hover). */
static void detect_failures(fc_t *fc, const fc_input_t *in, fc_output_t *out)
{
    const fc_params_t *p = &fc->prm;
    const int n = fc->n;
    uint32_t valid = in->rotor_speed_valid & ((n >= 32) ? 0xffffffffu : ((1u << n) - 1u));
    mixer_observe(&fc->mix, in->rotor_speed_rad_s, valid);
    /* the numbers in locals: the stores below are floats too, so the
     * compiler would otherwise load them again for every rotor */
    const float a = fm_clampf(p->fail_lpf_rad_s * p->dt_s, 0.0f, 1.0f), dt = p->dt_s;
    const float thr_abs = p->fail_abs_rad_s, thr_rel = p->fail_rel, detect_s = p->fail_detect_s;
    const float *resid = mixer_residuals(&fc->mix), *phi = mixer_speeds(&fc->mix);
    fc_failure_t *f = &fc->failure;
    int n_failed = 0;
    for (uint32_t m = f->failed_mask; m; m &= m - 1u) n_failed++; /* bits set */
    /* rotors not watched: all of them on the ground, else the failed ones */
    const int flying = fs_is_armed(fc->fs.state) && ctl_is_airborne(&fc->ctl);
    const uint32_t unwatched = flying ? f->failed_mask : 0xffffffffu;
    const uint32_t measured = mixer_measured_mask(&fc->mix);
    float *lpf = f->resid_lpf_rad_s, *below_s = f->below_s;
    for (int i = 0; i < n; i++) {
        uint32_t bit = 1u << i;
        if (!(measured & bit)) continue;
        float r = lpf[i] + a * (resid[i] - lpf[i]);
        lpf[i] = r;
        if (unwatched & bit) { below_s[i] = 0.0f; continue; }
        float thr = thr_abs + thr_rel * phi[i];
        float t_below = r < -thr ? below_s[i] + dt : 0.0f;
        below_s[i] = t_below;
        if (t_below >= detect_s && n_failed + 3 < n) {
            f->failed_mask |= bit;
            n_failed++;
            push_note(fc, out, TLM_EV_ROTOR_FAILED, (uint32_t)i);
            if (fc->act.force_rank >= 3) {
                int rank = degrade_actuation(fc, i);
                if (rank < 3)
                    push_note(fc, out, TLM_EV_ACTUATION, rank < 0 ? 0xffffffffu : (uint32_t)rank | ((uint32_t)i << 8));
            }
        }
    }
}

/* 3. Attitude and position estimate from the healthy sensors; a stale
 * external position is a fault; new faults are events. */
static void estimate(fc_t *fc, const fc_input_t *in, fc_output_t *out, fc_period_t *pd)
{
    int gyro_ok = !(pd->faults & FS_SENS_GYRO_ANY), acc_ok = !(pd->faults & FS_SENS_ACC_ANY);
    if (gyro_ok) est_predict(&fc->est, in->gyro_rad_s, acc_ok ? in->accel_m_s2 : NULL, fc->fs.state == FS_DISARMED);
    if (pd->pos_sample) est_update_pos(&fc->est, in->ext_pos_w_m);
    if (in->ext_vel_new && finite_n(in->ext_vel_w_m_s, 3)) est_update_vel(&fc->est, in->ext_vel_w_m_s);
    if (in->ext_yaw_new && fm_isfinitef(in->ext_yaw_rad)) est_update_yaw(&fc->est, in->ext_yaw_rad);
    pd->pos_ok = est_pos_ok(&fc->est);
    if (fc->est.have_pos && !pd->pos_ok) pd->faults |= FS_SENS_POS_STALE;
    uint32_t new_faults = pd->faults & ~fc->sens.faults_prev;
    if (new_faults) push_note(fc, out, TLM_EV_SENSOR, new_faults);
    fc->sens.faults_prev = pd->faults;
}

/* 4. Bench start and the arming/failsafe state machine. */
static void run_failsafe(fc_t *fc, const fc_input_t *in, fc_output_t *out, fc_period_t *pd)
{
    const fc_params_t *p = &fc->prm;
    const fc_cmd_t *cmd = &in->cmd;
    const fs_state_t st0 = fc->fs.state;
    pd->cmd_ok = cmd_valid(cmd);
    /* bench mode: started only while disarmed; while it runs, arming is ignored */
    if (in->bench_start && st0 == FS_DISARMED && !bench_active(&fc->bench)) {
        uint32_t t_us = fc->clock.t_ms * 1000u + fc->clock.t_us_frac;
        if (bench_start(&fc->bench, in->bench_start, t_us, 0) != 0) push_note(fc, out, TLM_EV_BENCH, 0xffffffffu);
    }
    pd->benching = bench_active(&fc->bench);
    /* the arming checks read thrust_low and tilt_rad (disarmed only), the
     * landing check landed (failsafe land only); a field not named is 0 */
    const int disarmed = st0 == FS_DISARMED, position = pd->cmd_ok && cmd->mode == FC_MODE_POSITION;
    float tilt = 0.0f;
    if (disarmed) {
        float u_w[3];
        quat_rotate_f(fc->est.q_bw, fc->act.thrust_axis_b, u_w);
        tilt = fm_atan2f(fm_sqrtf(u_w[0] * u_w[0] + u_w[1] * u_w[1]), u_w[2]);
    }
    const fs_inputs_t fi = {
        .arm_request = pd->benching ? 0 : (pd->cmd_ok ? cmd->arm : (fs_is_armed(st0) ? 1 : 0)),
        .link_alive = cmd->link_alive && pd->cmd_ok,
        .thrust_low = disarmed && (position ? cmd->p_w_m[2] <= fc->est.p_w_m[2] + 0.3f
                                            : pd->cmd_ok && cmd->throttle <= p->arm_throttle_max),
        .airframe_ok = fc->ok,
        .estimate_ready = fc->est.att_init,
        .needs_position = position && (disarmed || st0 == FS_ARMED),
        .pos_ok = pd->pos_ok,
        .sensor_faults = pd->faults,
        .tilt_rad = tilt,
        .att_error_rad = fc->fb.att_err_rad,
        .landed = st0 == FS_LAND && fc->fb.thrust_up_n < p->landed_thrust_frac * mixer_model(&fc->mix)->mass_kg * G_F &&
                  vec3_norm_f(fc->est.v_w_m_s) < p->landed_speed_m_s,
        .land_request = pd->cmd_ok && cmd->land,
    };
    fs_event_t ev;
    if (fs_step(&fc->fs, &fi, &ev))
        push_event(fc, out, ev.from == ev.to ? TLM_EV_ARM_REFUSED : TLM_EV_STATE, (uint8_t)ev.from,
                   (uint8_t)ev.to, (uint8_t)ev.reason, 0);
    pd->st = fc->fs.state;
    pd->armed = fs_is_armed(pd->st);
}

/* 5. The controller's view of the estimate, and what the state changes
 * reset: disarmed - the actuation of fc_init, the heading held again; armed
 * from the ground - the controller and the failure memory; hold or
 * failsafe land - the point to hold. */
static void track_modes(fc_t *fc, fc_period_t *pd)
{
    ctl_state_t *cs = &pd->cs;
    memcpy(cs->q_bw, fc->est.q_bw, sizeof cs->q_bw);
    memcpy(cs->w_b_rad_s, fc->est.w_b_rad_s, sizeof cs->w_b_rad_s);
    memcpy(cs->p_w_m, fc->est.p_w_m, sizeof cs->p_w_m);
    memcpy(cs->v_w_m_s, fc->est.v_w_m_s, sizeof cs->v_w_m_s);
    /* the specific force less the accelerometer error the position fusion
     * learned, so the disturbance observer does not take a bias for a push */
    float err_b[3];
    quat_rotate_inv_f(fc->est.q_bw, fc->est.acc_err_w_m_s2, err_b);
    for (int k = 0; k < 3; k++) cs->f_b_m_s2[k] = fc->est.f_b_m_s2[k] - (pd->pos_ok ? err_b[k] : 0.0f);
    cs->pos_ok = pd->pos_ok;
    const fs_state_t st = pd->st, prev = (fs_state_t)fc->hold.state_prev;
    if (st == prev) return;
    if (st == FS_DISARMED) {
        restore_actuation(fc);
        fc->yaw.released = 0;
    }
    if (st == FS_ARMED && prev == FS_DISARMED) {
        ctl_reset(&fc->ctl, cs);
        fc->failure.failed_mask = 0;
        memset(fc->failure.below_s, 0, sizeof fc->failure.below_s);
    }
    if (st == FS_HOLD || (st == FS_LAND && prev != FS_HOLD)) {
        memcpy(fc->hold.p_w_m, fc->est.p_w_m, sizeof fc->hold.p_w_m);
        fc->hold.yaw_rad = est_yaw_of(fc->est.q_bw);
    }
    fc->hold.state_prev = (uint8_t)st;
}

/* A frame that lost a rotor may have lost its heading too (a flat PNPNPN
 * hexa: the remaining rotors cannot cancel their reaction torque). Once yaw
 * stays saturated for FC_YAW_FREE_S after a failure, the heading is let go
 * until it is disarmed (track_modes): no heading error, the yaw loop keeps
 * only its rate damping, instead of a heading error that grows, wraps
 * through 180 deg and flips the wanted yaw torque (the allocation then jumps
 * between its extremes). Returns 1 while it is let go. */
static int yaw_release(fc_t *fc, int armed)
{
    fc_yaw_release_t *y = &fc->yaw;
    if (fc->failure.failed_mask && armed && (fc->fb.ctl.unmet_axes & (1u << ALLOC_TZ))) y->saturated_s += fc->prm.dt_s;
    else y->saturated_s = 0.0f;
    if (y->saturated_s >= FC_YAW_FREE_S) y->released = 1;
    return y->released;
}

/* 6. The controller's command - the pilot's or link's while armed with a
 * good command, else hold where it was (position or blind descent), or land
 * - and its step: the wanted body wrench. */
static void controller_command(fc_t *fc, const fc_input_t *in, fc_period_t *pd)
{
    const fc_cmd_t *cmd = &in->cmd;
    const fs_state_t st = pd->st;
    static const ctl_cmd_t idle = {.mode = CTL_IDLE, .q_bw = {1.0f, 0.0f, 0.0f, 0.0f}}; /* the rest 0 */
    ctl_cmd_t *cc = &pd->cc;
    *cc = idle;
    if (st == FS_DISARMED) {
        cc->mode = CTL_IDLE;
    } else if (st == FS_ARMED && pd->cmd_ok) {
        cc->yaw_rad = cmd->yaw_rad;
        memcpy(cc->q_bw, cmd->q_bw, sizeof cc->q_bw);
        cc->throttle = cmd->throttle;
        if (cmd->mode == FC_MODE_POSITION) {
            cc->mode = CTL_POSITION;
            cc->waypoint = cmd->waypoint;
            memcpy(cc->p_w_m, cmd->p_w_m, sizeof cc->p_w_m);
            memcpy(cc->v_w_m_s, cmd->v_w_m_s, sizeof cc->v_w_m_s);
            memcpy(cc->a_w_m_s2, cmd->a_w_m_s2, sizeof cc->a_w_m_s2);
            cc->use_q = cmd->use_q;
        } else if (cmd->mode == FC_MODE_ATTITUDE) {
            cc->mode = CTL_ATTITUDE;
        } else {
            cc->mode = CTL_RATE;
            memcpy(cc->rate_b_rad_s, cmd->rate_b_rad_s, sizeof cc->rate_b_rad_s);
        }
    } else if (st == FS_ARMED || st == FS_HOLD) {
        /* hold where the link was lost (or the command went bad) */
        if (st == FS_ARMED && !fc->hold.cmd_bad_prev) {
            memcpy(fc->hold.p_w_m, fc->est.p_w_m, sizeof fc->hold.p_w_m);
            fc->hold.yaw_rad = est_yaw_of(fc->est.q_bw);
        }
        cc->mode = pd->pos_ok ? CTL_POSITION : CTL_LAND_BLIND;
        cc->waypoint = 1;
        memcpy(cc->p_w_m, fc->hold.p_w_m, sizeof cc->p_w_m);
        cc->yaw_rad = fc->hold.yaw_rad;
    } else {
        cc->mode = pd->pos_ok ? CTL_LAND : CTL_LAND_BLIND;
        cc->yaw_rad = fc->hold.yaw_rad;
    }
    cc->heading_free = yaw_release(fc, pd->armed);
    fc->hold.cmd_bad_prev = (uint8_t)(st == FS_ARMED && !pd->cmd_ok);
    ctl_step(&fc->ctl, cc, &pd->cs, &fc->fb.ctl, &pd->co);
}

/* 7. Mixer (or the bench profile): thrusts, duties, ESC values; the rotor
 * observer advances over the period. */
static void mix(fc_t *fc, const fc_input_t *in, fc_output_t *out, fc_period_t *pd)
{
    mixer_input_t *mi = &pd->mi;
    memcpy(mi->wrench, pd->co.force_b_n, sizeof pd->co.force_b_n);
    memcpy(mi->wrench + 3, pd->co.torque_b_nm, sizeof pd->co.torque_b_nm);
    mi->vcc_v = pd->vcc_v;
    mi->phi_est_rad_s = NULL; /* the mixer's own observer, corrected in detect_failures */
    mi->dt_s = fc->prm.dt_s;
    mi->failed_mask = fc->failure.failed_mask;
    mi->armed = pd->armed;
    out->bench_active = 0;
    out->bench_record_new = 0;
    if (pd->benching && !pd->armed) {
        bench_drive(fc, in, pd->vcc_v, out);
        memset(&pd->mo, 0, sizeof pd->mo);
        for (int i = fc->n; i < AR_MAX_ROTORS; i++) {
            out->duty[i] = 0.0f;
            out->dshot_value[i] = 0;
            out->pulse_us[i] = 0.0f;
        }
    } else {
        mixer_step(&fc->mix, mi, &pd->mo);
        /* whole arrays: the mixer's are 0 beyond rotor n */
        memcpy(out->duty, pd->mo.duty, sizeof out->duty);
        memcpy(out->dshot_value, pd->mo.dshot_value, sizeof out->dshot_value);
        memcpy(out->pulse_us, pd->mo.pulse_us, sizeof out->pulse_us);
    }
    if (fc->bench.state != fc->bench_state_prev) {
        push_note(fc, out, TLM_EV_BENCH, (uint32_t)fc->bench.state | ((uint32_t)fc->bench.abort_reason << 8));
        fc->bench_state_prev = (uint8_t)fc->bench.state;
    }
}

/* 8. For the next period: the predicted actual wrench at the observer's
 * mid-period speeds (the disturbance observer's), the axes the mixer left
 * unmet (anti-windup, yaw release), the attitude error and the upward force
 * (failsafe checks). phi0: the speeds at the start of the period. */
static void feedback(fc_t *fc, const fc_output_t *out, const fc_period_t *pd, const float *phi0)
{
    const float *phi1 = mixer_speeds(&fc->mix);
    float phim[AR_MAX_ROTORS];
    for (int i = 0; i < fc->n; i++) phim[i] = 0.5f * (phi0[i] + phi1[i]);
    fc->fb.ctl.unmet_axes = pd->armed ? pd->mo.sat_axes : 0;
    model_wrench_f(mixer_model(&fc->mix), phim, out->duty, pd->vcc_v, fc->fb.ctl.force_pred_b_n,
                   fc->fb.ctl.torque_pred_b_nm);
    fc->fb.att_err_rad = pd->st == FS_DISARMED ? 0.0f : pd->co.att_err_rad;
    fc->fb.thrust_up_n = pd->co.f_w_n[2];
}

/* 9. The telemetry record of the period. */
static void telemetry(const fc_t *fc, const fc_input_t *in, const fc_period_t *pd, fc_output_t *out)
{
    fc_telemetry_t *t = &out->tlm;
    t->t_ms = fc->clock.t_ms;
    t->state = (uint8_t)pd->st;
    t->reason = (uint8_t)fc->fs.reason;
    t->mode = pd->cmd_ok ? in->cmd.mode : 0xff;
    t->ctl_mode = (uint8_t)pd->cc.mode;
    t->sensor_faults = pd->faults;
    t->failed_rotors = fc->failure.failed_mask;
    t->unmet_axes = fc->fb.ctl.unmet_axes;
    t->saturated = pd->armed && (pd->mo.at_max_mask || pd->mo.duty_sat_mask || pd->mo.sat_axes);
    t->pos_ok = (uint8_t)pd->pos_ok;
    t->airborne = (uint8_t)ctl_is_airborne(&fc->ctl);
    memcpy(t->q_est, fc->est.q_bw, sizeof t->q_est);
    memcpy(t->p_est_m, fc->est.p_w_m, sizeof t->p_est_m);
    memcpy(t->v_est_m_s, fc->est.v_w_m_s, sizeof t->v_est_m_s);
    memcpy(t->gyro_bias_rad_s, fc->est.gyro_bias_rad_s, sizeof t->gyro_bias_rad_s);
    memcpy(t->ref_p_m, pd->co.ref_p_w_m, sizeof t->ref_p_m);
    memcpy(t->ref_v_m_s, pd->co.ref_v_w_m_s, sizeof t->ref_v_m_s);
    memcpy(t->q_d, pd->co.q_d, sizeof t->q_d);
    t->att_err_rad = fc->fb.att_err_rad;
    memcpy(t->wrench_wanted, pd->mi.wrench, sizeof t->wrench_wanted);
    memcpy(t->wrench_achieved, pd->mo.wrench_achieved, sizeof t->wrench_achieved);
    ctl_disturbance(&fc->ctl, t->dist_force_b_n, t->dist_torque_b_nm);
    t->vbat_v = pd->vcc_v;
    t->n_rotors = fc->n;
    memcpy(t->phi_est_rad_s, mixer_speeds(&fc->mix), sizeof t->phi_est_rad_s);
    memcpy(t->residual_rad_s, fc->failure.resid_lpf_rad_s, sizeof t->residual_rad_s);
}

void fc_step(fc_t *fc, const fc_input_t *in, fc_output_t *out)
{
    fc_period_t pd;
    /* this period's events; every other field of *out is written below */
    static const tlm_event_t no_event = {0};
    out->tlm.n_events = 0;
    for (int k = 0; k < TLM_EVENTS_PER_STEP; k++) out->tlm.events[k] = no_event;
    out->n_rotors = fc->n;
    fc_clock_tick(&fc->clock);

    check_sensors(fc, in, &pd);
    detect_failures(fc, in, out);
    estimate(fc, in, out, &pd);
    run_failsafe(fc, in, out, &pd);
    track_modes(fc, &pd);
    controller_command(fc, in, &pd);
    float phi0[AR_MAX_ROTORS];
    memcpy(phi0, mixer_speeds(&fc->mix), sizeof phi0);
    mix(fc, in, out, &pd);
    feedback(fc, out, &pd, phi0);
    telemetry(fc, in, &pd, out);
}
