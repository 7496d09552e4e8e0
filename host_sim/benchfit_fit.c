/* host_sim/benchfit_fit.c - the steady-state fits of benchfit_fit.h: C_L,
 * kappa, K_t and c2 (loaded steady state), R and i0 (current), the effective
 * K_t(alpha) table of the seed's Section 3.2.1, and what follows from them. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/benchfit_fit.h"
#include "host_sim/benchfit_lsq.h"

void bf_fit_opts_default(bf_fit_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->settle_s = 0.4;
    o->steady_tol = 0.002;
    o->step_min = 0.02;
    o->bin_width = 0.05;
    o->tare = BF_TARE_NONE;
}

void bf_result_free(bf_result_t *r)
{
    free(r->phi_sim);
    free(r->steady);
    r->phi_sim = NULL;
    r->steady = NULL;
}

static void rnote(bf_result_t *r, const char *fmt, ...)
{
    size_t used = strlen(r->notes);
    if (used + 4 >= sizeof r->notes) return;
    if (used) { strcat(r->notes, "\n"); used++; }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->notes + used, sizeof r->notes - used, fmt, ap);
    va_end(ap);
}

static void missing(bf_est_t *e, const char *fmt, ...)
{
    e->ok = 0;
    e->value = e->ci95 = e->rms = NAN;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->how, sizeof e->how, fmt, ap);
    va_end(ap);
}

static void got(bf_est_t *e, double v, double ci, double rms, size_t n, const char *fmt, ...)
{
    e->ok = 1;
    e->value = v;
    e->ci95 = ci;
    e->rms = rms;
    e->n = n;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->how, sizeof e->how, fmt, ap);
    va_end(ap);
}

void bf_equivalent_params_of(double k_t, double c2, double r_ohm, double c_lift, double theta,
                             double vcc_v, model_params_d *mp)
{
    /* through the model's own constructor (it derives 1/J, K_t/R, ... once):
     * a one-rotor airframe carrying the fitted motor */
    airframe_t af;
    airframe_defaults(&af);
    af.mass_kg = 1;
    af.inertia_kg_m2[0] = af.inertia_kg_m2[1] = af.inertia_kg_m2[2] = 1;
    af.k_t = k_t;
    af.r_motor_ohm = r_ohm > 0 ? r_ohm : 1.0;
    af.c_lift = c_lift > 0 ? c_lift : 1.0;
    /* (R/K_t) kappa C_L = c2 keeps the fitted steady state exactly */
    af.kappa_m = c2 * k_t / (af.r_motor_ohm * af.c_lift);
    /* J R / K_t = theta keeps the fitted dynamics exactly */
    af.j_rotor_kg_m2 = theta * k_t / af.r_motor_ohm;
    af.vcc_v = vcc_v;
    af.n_rotors = 1;
    af.rotor[0].axis[2] = 1;
    af.rotor[0].spin = 1;
    if (model_params_from_airframe_d(mp, &af) != 0) memset(mp, 0, sizeof *mp); /* identity inertia: never */
}

void bf_equivalent_params(const bf_result_t *r, double theta, model_params_d *mp)
{
    bf_equivalent_params_of(r->k_t.value, r->c2.value, r->r_motor.ok ? r->r_motor.value : 0,
                            r->c_lift.ok ? r->c_lift.value : 0, theta, r->vcc_mean, mp);
}

/* all motor speeds of sample s finite; their sum of squares in *ss */
static int speeds(const bf_data_t *d, const bf_sample_t *s, double *ss)
{
    double acc = 0;
    for (int m = 0; m < d->n_motors; m++) {
        if (!isfinite(s->phi_rad_s[m])) return 0;
        acc += s->phi_rad_s[m] * s->phi_rad_s[m];
    }
    *ss = acc;
    return 1;
}

/* steady samples: the duty has held within steady_tol for settle_s; each hold
 * gets its own id (1, 2, ...) in r->steady. Logs without time are quasi-static
 * sweeps: every row is steady and its own point. */
static void mark_steady(const bf_data_t *d, const bf_fit_opts_t *o, bf_result_t *r, int *hold)
{
    r->n_steady = 0;
    if (!d->has_time || !d->has_duty) {
        for (size_t k = 0; k < d->n; k++) { r->steady[k] = 1; hold[k] = (int)k + 1; }
        r->n_steady = d->n;
        if (d->has_time) rnote(r, "no duty column: every row taken as steady");
        return;
    }
    double duty = NAN, ref = NAN, hold_t0 = NAN;
    int id = 0, counted = 0;
    for (size_t k = 0; k < d->n; k++) {
        const bf_sample_t *s = &d->s[k];
        if (!isnan(s->duty)) duty = s->duty;
        r->steady[k] = 0;
        hold[k] = 0;
        if (isnan(s->t_s) || isnan(duty)) continue;
        if (isnan(ref) || fabs(duty - ref) > o->steady_tol) {
            ref = duty;
            hold_t0 = s->t_s;
            counted = 0;
        }
        if (s->t_s - hold_t0 >= o->settle_s) {
            if (!counted) { id++; counted = 1; }
            r->steady[k] = 1;
            hold[k] = id;
            r->n_steady++;
        }
    }
    if (id < 3) {
        for (size_t k = 0; k < d->n; k++) { r->steady[k] = 1; hold[k] = (int)k + 1; }
        r->n_steady = d->n;
        r->steady_fallback = 1;
        rnote(r, "fewer than 3 duty holds of %g s found: every row treated as quasi-static (the "
                 "steady fits then ignore the rotor's lag; --settle sets the hold)", o->settle_s);
    }
}

/* one point per hold: the mean of every quantity over its steady rows (the
 * noise of the speed then hardly biases fits that use it as a regressor) */
static bf_sample_t *build_points(const bf_data_t *d, const int *hold, size_t *np)
{
    int n_holds = 0;
    for (size_t k = 0; k < d->n; k++)
        if (hold[k] > n_holds) n_holds = hold[k];
    *np = 0;
    bf_sample_t *p = calloc((size_t)n_holds + 1, sizeof *p);
    int (*cnt)[6 + BF_MAX_MOTORS] = calloc((size_t)n_holds + 1, sizeof *cnt);
    if (!p || !cnt) { free(p); free(cnt); return NULL; }
    for (size_t k = 0; k < d->n; k++) {
        if (!hold[k]) continue;
        int h = hold[k] - 1;
        const bf_sample_t *s = &d->s[k];
        const double v[6] = {s->t_s, s->duty, s->vcc_v, s->current_a, s->thrust_n, s->torque_nm};
        double *dst[6] = {&p[h].t_s, &p[h].duty, &p[h].vcc_v, &p[h].current_a, &p[h].thrust_n, &p[h].torque_nm};
        for (int i = 0; i < 6; i++)
            if (isfinite(v[i])) { *dst[i] += v[i]; cnt[h][i]++; }
        for (int m = 0; m < d->n_motors; m++)
            if (isfinite(s->phi_rad_s[m])) { p[h].phi_rad_s[m] += s->phi_rad_s[m]; cnt[h][6 + m]++; }
        if (!p[h].line) p[h].line = s->line;
    }
    for (int h = 0; h < n_holds; h++) {
        double *dst[6] = {&p[h].t_s, &p[h].duty, &p[h].vcc_v, &p[h].current_a, &p[h].thrust_n, &p[h].torque_nm};
        for (int i = 0; i < 6; i++) *dst[i] = cnt[h][i] ? *dst[i] / cnt[h][i] : NAN;
        for (int m = 0; m < BF_MAX_MOTORS; m++)
            p[h].phi_rad_s[m] = (m < d->n_motors && cnt[h][6 + m]) ? p[h].phi_rad_s[m] / cnt[h][6 + m] : NAN;
    }
    free(cnt);
    *np = (size_t)n_holds;
    return p;
}

/* y ~ c x (+ b with tare fit); zero-x rows give the tare with BF_TARE_ZERO */
static void fit_through_origin(const double *x, const double *y, size_t n, bf_tare_t tare,
                               double *c, bf_est_t *est, bf_est_t *offset, const char *what,
                               bf_result_t *r)
{
    size_t n_zero = 0;
    double zero_sum = 0;
    for (size_t i = 0; i < n; i++)
        if (x[i] == 0) { n_zero++; zero_sum += y[i]; }
    double y0 = 0;
    if (tare == BF_TARE_ZERO) {
        if (n_zero == 0) {
            rnote(r, "%s: --tare zero but no zero-speed rows: no offset removed", what);
        } else {
            y0 = zero_sum / (double)n_zero;
        }
    }
    int p = tare == BF_TARE_FIT ? 2 : 1;
    double *a = malloc(n * 2 * sizeof *a), *b = malloc(n * sizeof *b);
    if (!a || !b) {
        free(a);
        free(b);
        missing(est, "out of memory");
        return;
    }
    size_t m = 0;
    for (size_t i = 0; i < n; i++) {
        if (p == 1 && x[i] == 0) continue; /* no information on the slope */
        a[m * (size_t)p] = x[i];
        if (p == 2) a[m * 2 + 1] = 1.0;
        b[m] = y[i] - y0;
        m++;
    }
    bf_lsq_t ls;
    int rc = bf_lsq_solve(a, b, m, p, &ls);
    free(a);
    free(b);
    if (rc) {
        missing(est, rc == -1 ? "%zu usable rows, need more than %d" : "rows at one speed only",
                m, p);
        return;
    }
    double v = ls.x[0];
    *c = v;
    got(est, fabs(v), ls.ci95[0], ls.rms, m, "%s, %zu steady points%s", what, m,
        v < 0 ? " (logged with negative sign: magnitude used)" : "");
    if (offset) {
        if (p == 2) got(offset, ls.x[1], ls.ci95[1], ls.rms, m, "fitted offset");
        else if (tare == BF_TARE_ZERO && n_zero) got(offset, y0, NAN, NAN, n_zero, "mean of %zu zero-speed rows", n_zero);
        else missing(offset, "none");
    }
}

static void fit_thrust(const bf_data_t *d, const bf_sample_t *pt, size_t np, const bf_fit_opts_t *o,
                       bf_result_t *r, double *thrust_sign)
{
    *thrust_sign = 1;
    r->thrust_zero_n = NAN;
    if (!d->has_thrust) {
        missing(&r->c_lift, "no thrust column");
        missing(&r->thrust_offset, "none");
        return;
    }
    double *x = malloc((np + 1) * sizeof *x), *y = malloc((np + 1) * sizeof *y);
    if (!x || !y) { free(x); free(y); missing(&r->c_lift, "out of memory"); return; }
    size_t n = 0, nz = 0;
    double zsum = 0;
    for (size_t k = 0; k < np; k++) {
        double ss;
        if (!isfinite(pt[k].thrust_n) || !speeds(d, &pt[k], &ss)) continue;
        x[n] = ss;
        y[n] = pt[k].thrust_n;
        if (ss == 0) { nz++; zsum += y[n]; }
        n++;
    }
    r->n_thrust_zero = nz;
    if (nz) r->thrust_zero_n = zsum / (double)nz;
    double c = 0;
    fit_through_origin(x, y, n, o->tare, &c, &r->c_lift, &r->thrust_offset,
                       "thrust vs sum of speed^2", r);
    if (r->c_lift.ok && c < 0) *thrust_sign = -1;
    free(x);
    free(y);
}

static void fit_torque(const bf_data_t *d, const bf_sample_t *pt, size_t np, const bf_fit_opts_t *o,
                       bf_result_t *r, double thrust_sign)
{
    if (!d->has_torque) {
        missing(&r->kappa, "no torque column");
        missing(&r->torque_offset, "none");
        return;
    }
    if (!d->has_thrust) {
        missing(&r->kappa, "torque but no thrust column");
        missing(&r->torque_offset, "none");
        return;
    }
    /* the tare of torque and thrust: fit torque against tare-corrected thrust */
    double f0 = 0;
    if (o->tare == BF_TARE_ZERO && r->n_thrust_zero) f0 = r->thrust_zero_n;
    if (o->tare == BF_TARE_FIT && r->thrust_offset.ok) f0 = r->thrust_offset.value;
    double *x = malloc((np + 1) * sizeof *x), *y = malloc((np + 1) * sizeof *y);
    if (!x || !y) { free(x); free(y); missing(&r->kappa, "out of memory"); return; }
    size_t n = 0;
    for (size_t k = 0; k < np; k++) {
        const bf_sample_t *s = &pt[k];
        double ss;
        if (!isfinite(s->torque_nm) || !isfinite(s->thrust_n)) continue;
        int have_speed = speeds(d, s, &ss);
        x[n] = (have_speed && ss == 0) ? 0 : thrust_sign * (s->thrust_n - f0);
        y[n] = s->torque_nm;
        n++;
    }
    double c = 0;
    fit_through_origin(x, y, n, o->tare, &c, &r->kappa, &r->torque_offset, "torque vs thrust", r);
    free(x);
    free(y);
}

static void fit_steady_motor(const bf_data_t *d, const bf_sample_t *pt, size_t np, const bf_fit_opts_t *o,
                             bf_result_t *r)
{
    if (!d->has_duty) { missing(&r->k_t, "no duty column"); missing(&r->c2, "no duty column"); return; }
    if (!d->has_vcc) {
        missing(&r->k_t, "no supply voltage in the log (give --vcc V)");
        missing(&r->c2, "no supply voltage");
        return;
    }
    size_t cap = (np + 1) * (size_t)d->n_motors;
    double *a = malloc(cap * 2 * sizeof *a), *y = malloc(cap * sizeof *y);
    if (!a || !y) { free(a); free(y); missing(&r->k_t, "out of memory"); return; }
    size_t n = 0, n_stalled = 0;
    for (size_t k = 0; k < np; k++) {
        const bf_sample_t *s = &pt[k];
        if (!isfinite(s->duty) || !isfinite(s->vcc_v) || !(s->duty > 0) || s->duty < o->duty_min) continue;
        for (int m = 0; m < d->n_motors; m++) {
            double phi = s->phi_rad_s[m];
            if (!isfinite(phi)) continue;
            if (!(phi > 0)) { n_stalled++; continue; }
            a[n * 2] = phi;
            a[n * 2 + 1] = phi * phi;
            y[n] = s->vcc_v * s->duty;
            n++;
        }
    }
    if (n_stalled)
        rnote(r, "%zu motor points with duty > 0 but speed 0 (stalled or not started) left out of "
                 "the K_t fit", n_stalled);
    bf_lsq_t ls;
    int rc = bf_lsq_solve(a, y, n, 2, &ls);
    free(a);
    free(y);
    if (rc) {
        const char *why = rc == -1 ? "too few steady rows with speed > 0 (need 3)" : "rows at one speed only";
        missing(&r->k_t, "%s", why);
        missing(&r->c2, "%s", why);
        return;
    }
    got(&r->k_t, ls.x[0], ls.ci95[0], ls.rms, n,
        "loaded steady state Vcc alpha = K_t phi + c2 phi^2, %zu motor points", n);
    got(&r->c2, ls.x[1], ls.ci95[1], ls.rms, n, "same fit");
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) r->kt_c2_cov[i][j] = ls.cov[i][j];
    if (ls.x[1] < 0) rnote(r, "c2 = (R/K_t) kappa C_L came out negative: the load is not seen in the data");
}

/* i = i0 + g sum_m alpha (Vcc alpha - K_t phi_m), g = 1/R, for a given K_t */
static int current_fit(const bf_data_t *d, const bf_sample_t *pt, size_t np, double duty_min, double kt,
                       bf_lsq_t *ls)
{
    double *b = malloc((np + 1) * 2 * sizeof *b), *y = malloc((np + 1) * sizeof *y);
    if (!b || !y) { free(b); free(y); return -1; }
    size_t n = 0;
    for (size_t k = 0; k < np; k++) {
        const bf_sample_t *s = &pt[k];
        double ss;
        if (!isfinite(s->current_a) || !isfinite(s->duty) || !isfinite(s->vcc_v) || !speeds(d, s, &ss) ||
            s->duty < duty_min)
            continue;
        double x = 0;
        for (int m = 0; m < d->n_motors; m++) x += s->duty * (s->vcc_v * s->duty - kt * s->phi_rad_s[m]);
        b[n * 2] = x;
        b[n * 2 + 1] = 1.0;
        y[n] = s->current_a;
        n++;
    }
    int rc = bf_lsq_solve(b, y, n, 2, ls);
    free(b);
    free(y);
    return rc;
}

static void fit_current(const bf_data_t *d, const bf_sample_t *pt, size_t np, const bf_fit_opts_t *o,
                        bf_result_t *r)
{
    missing(&r->r_current, "no current column");
    missing(&r->i0_a, "no current column");
    missing(&r->k_t_current, "no current column");
    if (!d->has_current) return;
    if (!r->k_t.ok) {
        missing(&r->r_current, "needs K_t");
        return;
    }
    bf_lsq_t ls;
    int rc = current_fit(d, pt, np, o->duty_min, r->k_t.value, &ls);
    if (rc) {
        missing(&r->r_current, rc == -1 ? "too few steady points with current (need 3)"
                                        : "current points at one operating point");
    } else if (!(ls.x[0] > 0)) {
        missing(&r->r_current, "current does not rise with Vcc alpha - K_t phi (slope %.3g): R not identifiable",
                ls.x[0]);
    } else {
        double g = ls.x[0], t = bf_t975((double)ls.n - 2);
        /* R leans on K_t (Vcc alpha - K_t phi is a small difference): add the
         * spread from K_t's own standard error to the conditional interval */
        double se_kt = r->k_t.ci95 / bf_t975((double)r->k_t.n - 2), dr = 0;
        bf_lsq_t lp, lm;
        if (se_kt > 0 && current_fit(d, pt, np, o->duty_min, r->k_t.value + se_kt, &lp) == 0 &&
            current_fit(d, pt, np, o->duty_min, r->k_t.value - se_kt, &lm) == 0 && lp.x[0] > 0 && lm.x[0] > 0)
            dr = 0.5 * (1 / lp.x[0] - 1 / lm.x[0]);
        double se_r = sqrt(pow(ls.ci95[0] / t / (g * g), 2) + dr * dr);
        got(&r->r_current, 1 / g, t * se_r, ls.rms, ls.n,
            "current i = i0 + sum alpha (Vcc alpha - K_t phi)/R, %zu points", ls.n);
        got(&r->i0_a, ls.x[1], ls.ci95[1], ls.rms, ls.n, "same fit (current drawn at zero duty)");
    }
    /* K_t and R from the current alone: i = i0 + (1/R) sum alpha^2 Vcc - (K_t/R) sum alpha phi */
    double *a = malloc((np + 1) * 3 * sizeof *a), *y = malloc((np + 1) * sizeof *y);
    if (!a || !y) { free(a); free(y); return; }
    size_t n = 0;
    for (size_t k = 0; k < np; k++) {
        const bf_sample_t *s = &pt[k];
        double ss;
        if (!isfinite(s->current_a) || !isfinite(s->duty) || !isfinite(s->vcc_v) || !speeds(d, s, &ss) ||
            s->duty < o->duty_min)
            continue;
        double sum_phi = 0;
        for (int m = 0; m < d->n_motors; m++) sum_phi += s->phi_rad_s[m];
        a[n * 3] = d->n_motors * s->duty * s->duty * s->vcc_v;
        a[n * 3 + 1] = -s->duty * sum_phi;
        a[n * 3 + 2] = 1.0;
        y[n] = s->current_a;
        n++;
    }
    rc = bf_lsq_solve(a, y, n, 3, &ls);
    if (rc == 0 && ls.x[0] > 0) {
        double kt_c = ls.x[1] / ls.x[0];
        double v00 = ls.cov[0][0], v11 = ls.cov[1][1], v01 = ls.cov[0][1];
        double var = v11 / (ls.x[0] * ls.x[0]) + ls.x[1] * ls.x[1] * v00 / pow(ls.x[0], 4) -
                     2 * ls.x[1] * v01 / pow(ls.x[0], 3);
        got(&r->k_t_current, kt_c, bf_t975((double)n - 3) * sqrt(fabs(var)), ls.rms, n,
            "current alone (K_t, R, i0 together), R %.4g ohm", 1 / ls.x[0]);
    } else {
        missing(&r->k_t_current, "current alone does not separate K_t and R");
    }
    free(a);
    free(y);
}

static double rel(const bf_est_t *e) { return e->ci95 / e->value; }

/* kappa, R and c2 = (R/K_t) kappa C_L: the airframe values and the third from two */
static void combine(bf_result_t *r)
{
    int have_c2 = r->c2.ok && r->k_t.ok && r->c2.value > 0;
    if (r->r_current.ok) {
        r->r_motor = r->r_current;
        snprintf(r->r_motor.how, sizeof r->r_motor.how, "from the current fit");
    } else if (have_c2 && r->kappa.ok && r->c_lift.ok) {
        double v = r->c2.value * r->k_t.value / (r->kappa.value * r->c_lift.value);
        double q = sqrt(pow(rel(&r->c2), 2) + pow(rel(&r->k_t), 2) + pow(rel(&r->kappa), 2) +
                        pow(rel(&r->c_lift), 2));
        got(&r->r_motor, v, v * q, NAN, r->c2.n, "from c2 K_t / (kappa C_L) (no current logged)");
    } else {
        missing(&r->r_motor, "not identifiable: needs logged current, or torque (kappa) and thrust (C_L) "
                             "with the steady fit");
    }
    if (r->kappa.ok) {
        r->kappa_final = r->kappa;
        snprintf(r->kappa_final.how, sizeof r->kappa_final.how, "from torque vs thrust");
    } else if (have_c2 && r->r_current.ok && r->c_lift.ok) {
        double v = r->c2.value * r->k_t.value / (r->r_current.value * r->c_lift.value);
        double q = sqrt(pow(rel(&r->c2), 2) + pow(rel(&r->k_t), 2) + pow(rel(&r->r_current), 2) +
                        pow(rel(&r->c_lift), 2));
        got(&r->kappa_final, v, v * q, NAN, r->c2.n, "from c2 K_t / (R C_L) (no torque logged)");
    } else {
        missing(&r->kappa_final, "not identifiable: needs logged torque, or current (R) and thrust "
                                 "(C_L) with the steady fit");
    }
    if (have_c2 && r->kappa.ok && r->r_current.ok && r->c_lift.ok) {
        double c2_pred = r->r_current.value / r->k_t.value * r->kappa.value * r->c_lift.value;
        rnote(r, "check: (R/K_t) kappa C_L = %.4g vs the fitted c2 = %.4g (ratio %.4f)", c2_pred,
              r->c2.value, c2_pred / r->c2.value);
    }
}

static void kt_table(const bf_data_t *d, const bf_sample_t *pt, size_t np, const bf_fit_opts_t *o,
                     bf_result_t *r)
{
    double w = o->bin_width;
    int nb = (int)ceil(1.0 / w - 1e-9);
    if (nb > BF_MAX_BINS) nb = BF_MAX_BINS;
    r->n_bins = 0;
    if (!d->has_duty || !d->has_vcc || nb < 1) return;
    double s[BF_MAX_BINS] = {0}, s2[BF_MAX_BINS] = {0}, sphi[BF_MAX_BINS] = {0}, sl[BF_MAX_BINS] = {0};
    size_t cnt[BF_MAX_BINS] = {0};
    for (size_t k = 0; k < np; k++) {
        const bf_sample_t *p = &pt[k];
        if (!isfinite(p->duty) || !isfinite(p->vcc_v) || !(p->duty > 0)) continue;
        int b = (int)(p->duty / w + 1e-6); /* a logged 0.79999 belongs with 0.8 */
        if (b >= nb) b = nb - 1;
        for (int m = 0; m < d->n_motors; m++) {
            double phi = p->phi_rad_s[m];
            if (!(phi > 0)) continue;
            double ke = p->vcc_v * p->duty / phi;
            s[b] += ke;
            s2[b] += ke * ke;
            sphi[b] += phi;
            if (r->k_t.ok) sl[b] += r->k_t.value + r->c2.value * phi;
            cnt[b]++;
        }
    }
    for (int b = 0; b < nb; b++) {
        if (!cnt[b]) continue;
        bf_bin_t *o2 = &r->bin[r->n_bins++];
        double n = (double)cnt[b];
        o2->duty_lo = b * w;
        o2->duty_hi = (b + 1) * w > 1 ? 1 : (b + 1) * w;
        o2->n = cnt[b];
        o2->phi_mean = sphi[b] / n;
        o2->kt_eff_mean = s[b] / n;
        o2->kt_eff_sd = n > 1 ? sqrt(fmax(0, (s2[b] - s[b] * s[b] / n) / (n - 1))) : 0;
        o2->kt_loaded = r->k_t.ok ? sl[b] / n : NAN;
    }
}

int bf_fit(const bf_data_t *d, const bf_fit_opts_t *o, bf_result_t *r)
{
    memset(r, 0, sizeof *r);
    r->n_samples = d->n;
    r->phi_hover = r->duty_hover = NAN;
    r->steady = calloc(d->n ? d->n : 1, 1);
    if (!r->steady) {
        rnote(r, "out of memory");
        return -1;
    }
    int *hold = malloc((d->n + 1) * sizeof *hold);
    if (!hold) {
        rnote(r, "out of memory");
        return -1;
    }
    mark_steady(d, o, r, hold);
    size_t np = 0;
    bf_sample_t *pt = build_points(d, hold, &np);
    free(hold);
    if (!pt) {
        rnote(r, "out of memory");
        return -1;
    }
    r->n_points = np;
    double vs = 0;
    size_t vn = 0;
    for (size_t k = 0; k < d->n; k++)
        if (r->steady[k] && isfinite(d->s[k].vcc_v)) { vs += d->s[k].vcc_v; vn++; }
    r->vcc_mean = vn ? vs / (double)vn : NAN;

    double thrust_sign;
    fit_thrust(d, pt, np, o, r, &thrust_sign);
    fit_torque(d, pt, np, o, r, thrust_sign);
    fit_steady_motor(d, pt, np, o, r);
    fit_current(d, pt, np, o, r);
    combine(r);
    kt_table(d, pt, np, o, r);
    free(pt);
    bf_fit_dynamics(d, o, r);

    if (o->hover_thrust_n > 0 && r->c_lift.ok && r->k_t.ok) {
        r->phi_hover = sqrt(o->hover_thrust_n / r->c_lift.value);
        model_params_d mp;
        bf_equivalent_params(r, r->theta.ok ? r->theta.value : 1.0, &mp);
        if (isfinite(r->vcc_mean)) r->duty_hover = rotor_duty_for_speed_d(&mp, r->phi_hover, r->vcc_mean);
        if (r->theta.ok) {
            double tau = rotor_time_constant_s_d(&mp, r->phi_hover);
            got(&r->tau_hover, tau, tau * rel(&r->theta), NAN, r->theta.n,
                "J / (K_t^2/R + 2 kappa C_L phi) at hover (%.4g N per rotor, %.1f rad/s)",
                o->hover_thrust_n, r->phi_hover);
        } else {
            missing(&r->tau_hover, "needs the dynamics fit");
        }
    } else {
        missing(&r->tau_hover, o->hover_thrust_n > 0 ? "needs C_L and K_t" : "give --hover-thrust N or --airframe F");
    }
    int any = r->c_lift.ok || r->kappa.ok || r->k_t.ok || r->r_motor.ok || r->theta.ok;
    return any ? 0 : -1;
}
