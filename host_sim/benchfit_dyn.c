/* host_sim/benchfit_dyn.c - the rotor inertia J from the transients of a bench
 * log: the loaded motor ODE J phi' = (K_t/R)(Vcc alpha - K_t phi) - kappa C_L phi^2
 * (model/: rotor_accel_rad_s2_d, the one definition) is integrated with RK4
 * along the logged duty (held from each row to the next, optionally delayed)
 * from the measured speed before every duty step, and theta = J R / K_t is
 * chosen to minimise the squared speed error: a log-spaced scan, then golden
 * section; with --fit-delay a Levenberg-Marquardt refinement of (theta, delay).
 * The other parameters (K_t, c2) stay at their steady-state fit. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/benchfit_fit.h"
#include "host_sim/benchfit_lsq.h"

typedef struct {
    size_t k0, k1;      /* samples; k0 is the last before the step */
    int motor;
    double phi0;
} win_t;

typedef struct {
    const bf_data_t *d;
    double kt, c2, r_ohm, c_lift, vcc_mean; /* the steady-state fit the ODE uses */
    double *duty, *vcc;  /* held per sample */
    win_t *win;
    size_t n_win, n_res;
    double phi_max;
    /* a sagging supply V = V0 - R_s I, I = i0 + n alpha (V alpha - K_t phi) / R,
     * fitted to the logged voltage and current: the ODE then sees the voltage
     * its own speed draws (used when R, V and I are known and R_s > 0) */
    int supply;
    double v0, r_s, i0;
    int n_motors;
} dyn_t;

/* the supply voltage for duty a at speed phi (all n motors alike) */
static double supply_v(const dyn_t *c, double phi, double a)
{
    double k = c->r_s / c->r_ohm, n = c->n_motors;
    return (c->v0 - c->r_s * c->i0 + k * n * a * c->kt * phi) / (1 + k * n * a * a);
}

static double accel(const dyn_t *c, const model_params_d *mp, double phi, double a, double v_logged)
{
    return rotor_accel_rad_s2_d(mp, phi, a, c->supply ? supply_v(c, phi, a) : v_logged);
}

/* Speeds of one window at its samples for theta and delay; out[k - k0]. */
static void simulate(const dyn_t *c, const win_t *w, double theta, double delay, double *out)
{
    const bf_data_t *d = c->d;
    model_params_d mp;
    bf_equivalent_params_of(c->kt, c->c2, c->r_ohm, c->c_lift, theta, c->vcc_mean, &mp);
    double tau_min = rotor_time_constant_s_d(&mp, c->phi_max);
    double h_max = fmin(1e-3, tau_min / 10);
    if (!(h_max > 1e-7)) h_max = 1e-7; /* nonsense parameters must still end */
    /* the 1-D motor contracts at least as fast as at phi = 0 (time constant
     * theta/K_t, stretched by a sagging supply): after 40 of those the start
     * no longer matters, so longer intervals integrate only their last part */
    double settle = 40 * rotor_time_constant_s_d(&mp, 0) *
                    (1 + (c->supply ? c->r_s / c->r_ohm * c->n_motors : 0));
    /* the duty applied at t is that of the last row i with t_i + delay <= t */
    size_t p = w->k0;
    double t = d->s[w->k0].t_s;
    while (p > 0 && d->s[p].t_s + delay > t) p--;
    double phi = w->phi0;
    out[0] = phi;
    for (size_t j = w->k0 + 1; j <= w->k1; j++) {
        double target = d->s[j].t_s;
        while (t < target) {
            double next = (p + 1 < d->n) ? d->s[p + 1].t_s + delay : INFINITY;
            double end = next < target ? next : target;
            double span = end - t;
            if (span > settle) span = settle;
            if (span > 0) {
                double nsd = ceil(span / h_max);
                long ns = nsd < 1 ? 1 : nsd > 1e5 ? 100000 : (long)nsd; /* bounded work per row */
                double h = span / (double)ns;
                double a = c->duty[p], v = c->vcc[p];
                for (long s = 0; s < ns; s++) { /* RK4 of the scalar rotor ODE */
                    double k1 = accel(c, &mp, phi, a, v);
                    double k2 = accel(c, &mp, phi + 0.5 * h * k1, a, v);
                    double k3 = accel(c, &mp, phi + 0.5 * h * k2, a, v);
                    double k4 = accel(c, &mp, phi + h * k3, a, v);
                    phi += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
                    if (phi < 0) phi = 0; /* the ESC does not reverse */
                    if (!(phi < 1e9)) break; /* diverged (NaN or runaway): no use going on */
                }
            }
            t = end;
            if (end == next) p++;
        }
        if (!(phi < 1e9)) phi = INFINITY;
        out[j - w->k0] = phi;
    }
}

/* residuals (simulated - measured) of every window; returns SSE */
static double residuals(const dyn_t *c, double theta, double delay, double *res, double *scratch)
{
    double sse = 0;
    size_t n = 0;
    for (size_t i = 0; i < c->n_win; i++) {
        const win_t *w = &c->win[i];
        simulate(c, w, theta, delay, scratch);
        for (size_t k = w->k0 + 1; k <= w->k1; k++) {
            double m = c->d->s[k].phi_rad_s[w->motor];
            if (!isfinite(m)) continue;
            double e = scratch[k - w->k0] - m;
            if (res) res[n] = e;
            n++;
            sse += e * e;
        }
    }
    return sse;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* build the held duty/voltage and the step windows */
static int setup(dyn_t *c, const bf_data_t *d, const bf_fit_opts_t *o, bf_result_t *r, char *why,
                 size_t why_len)
{
    memset(c, 0, sizeof *c);
    c->d = d;
    c->kt = r->k_t.value;
    c->c2 = r->c2.value;
    c->r_ohm = r->r_motor.ok ? r->r_motor.value : 0;
    c->c_lift = r->c_lift.ok ? r->c_lift.value : 0;
    c->vcc_mean = r->vcc_mean;
    if (!d->has_time || !d->has_duty) {
        snprintf(why, why_len, "needs a log with time and duty (a quasi-static sweep has no transients)");
        return -1;
    }
    c->duty = malloc(d->n * sizeof *c->duty);
    c->vcc = malloc(d->n * sizeof *c->vcc);
    c->win = malloc((d->n * (size_t)d->n_motors + 1) * sizeof *c->win);
    if (!c->duty || !c->vcc || !c->win) {
        snprintf(why, why_len, "out of memory");
        return -1;
    }
    /* the duty of row k holds until row k+1; the supply voltage over that
     * interval is the one logged at its end (row k+1, or the next row that has
     * one): a sagging battery shows the new duty's load only there */
    double vcc = isfinite(r->vcc_mean) ? r->vcc_mean : NAN;
    for (size_t k = d->n; k-- > 0;) {
        c->vcc[k] = vcc;
        if (isfinite(d->s[k].vcc_v)) vcc = d->s[k].vcc_v;
    }
    double duty = NAN;
    for (size_t k = 0; k < d->n; k++) {
        if (isfinite(d->s[k].duty)) duty = d->s[k].duty;
        c->duty[k] = duty;
        for (int m = 0; m < d->n_motors; m++)
            if (isfinite(d->s[k].phi_rad_s[m]) && d->s[k].phi_rad_s[m] > c->phi_max)
                c->phi_max = d->s[k].phi_rad_s[m];
    }
    /* the supply's source resistance from the logged voltage and current */
    c->n_motors = d->n_motors;
    if (d->has_current && d->has_vcc && c->r_ohm > 0) {
        double sn = 0, si = 0, sv = 0, sii = 0, siv = 0;
        for (size_t k = 0; k < d->n; k++)
            if (isfinite(d->s[k].current_a) && isfinite(d->s[k].vcc_v)) {
                double i = d->s[k].current_a, v = d->s[k].vcc_v;
                sn++; si += i; sv += v; sii += i * i; siv += i * v;
            }
        double det = sn * sii - si * si;
        if (sn > 10 && det > 0) {
            double slope = (sn * siv - si * sv) / det;
            c->r_s = -slope;
            c->v0 = (sv - slope * si) / sn;
            c->i0 = r->i0_a.ok ? r->i0_a.value : 0;
            /* worth modelling when the sag across the logged currents exceeds 0.1 % */
            double i_span = sqrt(fmax(0, sii / sn - (si / sn) * (si / sn)));
            c->supply = c->r_s > 0 && c->r_s * i_span > 1e-3 * (sv / sn);
        }
    }
    /* median time step, for gaps */
    double dt_med = 0;
    {
        size_t m = 0;
        double *dts = malloc((d->n + 1) * sizeof *dts);
        if (!dts) { snprintf(why, why_len, "out of memory"); return -1; }
        for (size_t k = 1; k < d->n; k++)
            if (isfinite(d->s[k].t_s) && isfinite(d->s[k - 1].t_s)) dts[m++] = d->s[k].t_s - d->s[k - 1].t_s;
        qsort(dts, m, sizeof *dts, cmp_double);
        dt_med = m ? dts[m / 2] : 0;
        free(dts);
    }
    double hold_min = fmax(o->settle_s / 4, 3 * dt_med);
    /* step starts: |duty change| >= step_min after a hold of hold_min */
    size_t *start = malloc((d->n + 1) * sizeof *start), n_start = 0;
    if (!start) { snprintf(why, why_len, "out of memory"); return -1; }
    double ref = NAN, hold_t0 = NAN;
    for (size_t k = 0; k < d->n; k++) {
        double t = d->s[k].t_s;
        if (!isfinite(t) || isnan(c->duty[k]) || isnan(c->vcc[k])) { ref = NAN; continue; }
        if (k > 0 && isfinite(d->s[k - 1].t_s) && dt_med > 0 && t - d->s[k - 1].t_s > 20 * dt_med) ref = NAN;
        if (!isnan(ref) && fabs(c->duty[k] - ref) > o->steady_tol) {
            if (fabs(c->duty[k] - c->duty[k - 1]) >= o->step_min && d->s[k - 1].t_s - hold_t0 >= hold_min)
                start[n_start++] = k;
            ref = c->duty[k];
            hold_t0 = t;
        } else if (isnan(ref)) {
            ref = c->duty[k];
            hold_t0 = t;
        }
    }
    /* windows from each step start to the next (or a gap, or the end) */
    for (size_t i = 0; i < n_start; i++) {
        size_t k = start[i], k0 = k - 1, k1 = (i + 1 < n_start) ? start[i + 1] - 1 : d->n - 1;
        for (size_t j = k; j <= k1; j++)
            if (!isfinite(d->s[j].t_s) || isnan(c->duty[j]) ||
                (dt_med > 0 && d->s[j].t_s - d->s[j - 1].t_s > 20 * dt_med)) {
                k1 = j - 1;
                break;
            }
        if (k1 <= k) continue;
        for (int m = 0; m < d->n_motors; m++) {
            /* start speed: mean of the measured speed over the last 50 ms of the hold */
            double s = 0;
            size_t n = 0;
            for (size_t j = k0 + 1; j-- > 0;) {
                if (d->s[k0].t_s - d->s[j].t_s > 0.05 && n > 0) break;
                if (fabs(c->duty[j] - c->duty[k0]) > o->steady_tol) break;
                if (isfinite(d->s[j].phi_rad_s[m])) { s += d->s[j].phi_rad_s[m]; n++; }
            }
            if (!n) continue;
            win_t *w = &c->win[c->n_win++];
            w->k0 = k0;
            w->k1 = k1;
            w->motor = m;
            w->phi0 = s / (double)n;
            for (size_t j = k0 + 1; j <= k1; j++)
                if (isfinite(d->s[j].phi_rad_s[m])) c->n_res++;
        }
    }
    free(start);
    if (c->n_win == 0) {
        snprintf(why, why_len, "no duty steps of at least %g from a hold of %.3g s", o->step_min, hold_min);
        return -1;
    }
    return 0;
}

static void teardown(dyn_t *c)
{
    free(c->duty);
    free(c->vcc);
    free(c->win);
}

static size_t max_window(const dyn_t *c)
{
    size_t m = 0;
    for (size_t i = 0; i < c->n_win; i++)
        if (c->win[i].k1 - c->win[i].k0 + 1 > m) m = c->win[i].k1 - c->win[i].k0 + 1;
    return m;
}

/* first time after t_step at which v (at the window's samples) crosses target */
static double crossing(const bf_data_t *d, const win_t *w, size_t k_step, const double *v, double target,
                       int up)
{
    for (size_t j = k_step; j <= w->k1; j++) {
        double a = v[j - w->k0];
        if (!isfinite(a)) continue;
        if (up ? a >= target : a <= target) {
            size_t i = j;
            while (i > w->k0 && !isfinite(v[i - 1 - w->k0])) i--;
            if (i == w->k0 || j == k_step) return d->s[j].t_s - d->s[k_step].t_s;
            double b = v[i - 1 - w->k0], tb = d->s[i - 1].t_s, ta = d->s[j].t_s;
            double f = (target - b) / (a - b);
            return tb + f * (ta - tb) - d->s[k_step].t_s;
        }
    }
    return NAN;
}

/* centred 5-point mean over the finite values: the 63 % crossing of noisy
 * speeds would otherwise come early */
static void smooth5(double *v, size_t n)
{
    double *c = malloc(n * sizeof *c);
    if (!c) return;
    memcpy(c, v, n * sizeof *c);
    for (size_t i = 0; i < n; i++) {
        double s = 0;
        int k = 0;
        for (size_t j = i >= 2 ? i - 2 : 0; j <= i + 2 && j < n; j++)
            if (isfinite(c[j])) { s += c[j]; k++; }
        v[i] = k ? s / k : NAN;
    }
    free(c);
}

static void step_table(const dyn_t *c, const bf_fit_opts_t *o, bf_result_t *r, double theta,
                       double delay, double *sim, double *meas)
{
    const bf_data_t *d = c->d;
    model_params_d mp;
    bf_equivalent_params(r, theta, &mp);
    r->n_steps = 0;
    for (size_t i = 0; i < c->n_win && r->n_steps < BF_MAX_STEPS; i++) {
        const win_t *w = &c->win[i];
        size_t ks = w->k0 + 1;
        bf_step_t *st = &r->step[r->n_steps++];
        memset(st, 0, sizeof *st);
        st->t_s = d->s[ks].t_s;
        st->duty0 = c->duty[w->k0];
        st->duty1 = c->duty[ks];
        st->motor = w->motor;
        st->k0 = w->k0;
        st->k1 = w->k1;
        st->phi0 = w->phi0;
        st->t63_meas_s = st->t63_model_s = st->tau_lin_s = st->phi_inf = NAN;
        simulate(c, w, theta, delay, sim);
        for (size_t k = w->k0; k <= w->k1; k++) {
            meas[k - w->k0] = d->s[k].phi_rad_s[w->motor];
            if (r->phi_sim) r->phi_sim[k * (size_t)d->n_motors + (size_t)w->motor] = sim[k - w->k0];
        }
        /* the step metrics need the new duty held to the end of the window */
        size_t khold = w->k1;
        for (size_t k = ks; k <= w->k1; k++)
            if (fabs(c->duty[k] - st->duty1) > o->steady_tol) { khold = k - 1; break; }
        double t_end = d->s[khold].t_s, t_tail = st->t_s + 0.75 * (t_end - st->t_s);
        double sm = 0, ss = 0;
        size_t n = 0;
        for (size_t k = ks; k <= khold; k++)
            if (d->s[k].t_s >= t_tail && isfinite(meas[k - w->k0])) {
                sm += meas[k - w->k0];
                ss += sim[k - w->k0];
                n++;
            }
        if (n < 3) continue;
        st->phi_inf = sm / (double)n;
        double sim_inf = ss / (double)n;
        st->tau_lin_s = rotor_time_constant_s_d(&mp, sim_inf);
        if (t_end - st->t_s < 4 * st->tau_lin_s) continue; /* not settled within the hold */
        if (fabs(st->phi_inf - st->phi0) < 0.02 * fmax(st->phi_inf, st->phi0)) continue;
        int up = st->phi_inf > st->phi0;
        smooth5(meas, w->k1 - w->k0 + 1);
        smooth5(sim, w->k1 - w->k0 + 1);
        win_t wh = *w;
        wh.k1 = khold;
        st->t63_meas_s = crossing(d, &wh, ks, meas, st->phi0 + 0.632 * (st->phi_inf - st->phi0), up);
        st->t63_model_s = crossing(d, &wh, ks, sim, w->phi0 + 0.632 * (sim_inf - w->phi0), up);
    }
}

/* ln theta minimising the SSE at a fixed delay: a log-spaced scan over time
 * constants 0.1 ms .. 10 s, then golden section around the best */
static double fit_u(const dyn_t *c, double delay, double *scratch, int *edge, double u_near)
{
    double a, b;
    *edge = 0;
    if (isfinite(u_near)) { /* a refit close to a known optimum: +-10 % in theta */
        a = u_near - 0.1;
        b = u_near + 0.1;
    } else {
        double gain = c->kt + 2 * fmax(c->c2, 0) * 0.5 * c->phi_max;
        double u_lo = log(1e-4 * gain), u_hi = log(10 * gain);
        enum { N_SCAN = 28 };
        double best = INFINITY;
        int ib = 0;
        for (int i = 0; i < N_SCAN; i++) {
            double u = u_lo + (u_hi - u_lo) * i / (N_SCAN - 1);
            double e = residuals(c, exp(u), delay, NULL, scratch);
            if (e < best) { best = e; ib = i; }
        }
        *edge = ib == 0 || ib == N_SCAN - 1;
        a = u_lo + (u_hi - u_lo) * (ib > 0 ? ib - 1 : 0) / (N_SCAN - 1);
        b = u_lo + (u_hi - u_lo) * (ib < N_SCAN - 1 ? ib + 1 : N_SCAN - 1) / (N_SCAN - 1);
    }
    const double gr = 0.6180339887498949;
    double x1 = b - gr * (b - a), x2 = a + gr * (b - a);
    double f1 = residuals(c, exp(x1), delay, NULL, scratch), f2 = residuals(c, exp(x2), delay, NULL, scratch);
    for (int it = 0; it < 80 && b - a > 1e-8; it++) {
        if (f1 < f2) {
            b = x2; x2 = x1; f2 = f1; x1 = b - gr * (b - a);
            f1 = residuals(c, exp(x1), delay, NULL, scratch);
        } else {
            a = x1; x1 = x2; f1 = f2; x2 = a + gr * (b - a);
            f2 = residuals(c, exp(x2), delay, NULL, scratch);
        }
    }
    return 0.5 * (a + b);
}

void bf_fit_dynamics(const bf_data_t *d, const bf_fit_opts_t *o, bf_result_t *r)
{
    bf_est_t *th = &r->theta;
    memset(th, 0, sizeof *th);
    memset(&r->j_rotor, 0, sizeof r->j_rotor);
    memset(&r->delay, 0, sizeof r->delay);
    th->value = th->ci95 = r->j_rotor.value = r->j_rotor.ci95 = r->delay.value = r->delay.ci95 = NAN;
    r->n_steps = 0;
    if (!r->k_t.ok || !r->c2.ok || !(r->k_t.value > 0) || !(r->c2.value >= 0)) {
        snprintf(th->how, sizeof th->how, r->k_t.ok && r->c2.ok ? "needs a physical steady state "
                 "(K_t > 0, c2 >= 0)" : "needs K_t and c2 from the steady state");
        snprintf(r->j_rotor.how, sizeof r->j_rotor.how, "%s", th->how);
        return;
    }
    dyn_t c;
    char why[200];
    if (setup(&c, d, o, r, why, sizeof why)) {
        snprintf(th->how, sizeof th->how, "%s", why);
        snprintf(r->j_rotor.how, sizeof r->j_rotor.how, "%s", why);
        teardown(&c);
        return;
    }
    size_t wmax = max_window(&c);
    double *s1 = malloc(wmax * sizeof *s1), *s2 = malloc(wmax * sizeof *s2);
    double *ra = malloc((c.n_res + 1) * sizeof *ra), *rb = malloc((c.n_res + 1) * sizeof *rb);
    double *rc_ = malloc((c.n_res + 1) * sizeof *rc_);
    r->phi_sim = malloc(d->n * (size_t)d->n_motors * sizeof *r->phi_sim);
    if (!s1 || !s2 || !ra || !rb || !rc_ || !r->phi_sim) {
        snprintf(th->how, sizeof th->how, "out of memory");
        goto out;
    }
    for (size_t k = 0; k < d->n * (size_t)d->n_motors; k++) r->phi_sim[k] = NAN;

    double delay = o->delay_s > 0 ? o->delay_s : 0;
    int edge = 0;
    double u = fit_u(&c, delay, s1, &edge, NAN);

    size_t n = c.n_res;
    int n_par = o->fit_delay ? 2 : 1;
    if (o->fit_delay) {
        /* Levenberg-Marquardt on (u, delay), forward-difference Jacobian */
        double lambda = 1e-3, sse = residuals(&c, exp(u), delay, ra, s1);
        for (int it = 0; it < 40; it++) {
            const double hu = 1e-5, hd = 1e-6;
            residuals(&c, exp(u + hu), delay, rb, s1);
            residuals(&c, exp(u), delay + hd, rc_, s1);
            double jtj[2][2] = {{0, 0}, {0, 0}}, jtr[2] = {0, 0};
            for (size_t k = 0; k < n; k++) {
                double ju = (rb[k] - ra[k]) / hu, jd = (rc_[k] - ra[k]) / hd;
                jtj[0][0] += ju * ju; jtj[0][1] += ju * jd; jtj[1][1] += jd * jd;
                jtr[0] += ju * ra[k]; jtr[1] += jd * ra[k];
            }
            int improved = 0;
            for (int tries = 0; tries < 12 && !improved; tries++) {
                double m00 = jtj[0][0] * (1 + lambda), m11 = jtj[1][1] * (1 + lambda), m01 = jtj[0][1];
                double det = m00 * m11 - m01 * m01;
                if (!(fabs(det) > 0)) break;
                double du = -(m11 * jtr[0] - m01 * jtr[1]) / det, dd = -(m00 * jtr[1] - m01 * jtr[0]) / det;
                double nd = delay + dd;
                if (nd < 0) nd = 0;
                if (nd > 0.5) nd = 0.5;
                double e = residuals(&c, exp(u + du), nd, rb, s1);
                if (e < sse) {
                    improved = 1;
                    double step = fabs(du) + fabs(nd - delay) / 1e-3;
                    u += du;
                    delay = nd;
                    sse = e;
                    memcpy(ra, rb, n * sizeof *ra);
                    lambda *= 0.3;
                    if (step < 1e-9) it = 1000;
                } else {
                    lambda *= 10;
                }
            }
            if (!improved) break;
        }
    }

    /* covariance from the Gauss-Newton Jacobian at the optimum */
    double sse = residuals(&c, exp(u), delay, ra, s1);
    double jtj[2][2] = {{0, 0}, {0, 0}};
    {
        const double hu = 1e-5, hd = 1e-6;
        residuals(&c, exp(u + hu), delay, rb, s1);
        residuals(&c, exp(u - hu), delay, rc_, s1);
        for (size_t k = 0; k < n; k++) {
            double ju = (rb[k] - rc_[k]) / (2 * hu);
            jtj[0][0] += ju * ju;
        }
        if (o->fit_delay) {
            residuals(&c, exp(u), delay + hd, rb, s1);
            residuals(&c, exp(u), delay > hd ? delay - hd : 0, rc_, s1);
            double span = delay > hd ? 2 * hd : hd;
            double *rp = malloc(n * sizeof *rp), *rm = malloc(n * sizeof *rm);
            if (rp && rm) {
                residuals(&c, exp(u + hu), delay, rp, s1);
                residuals(&c, exp(u - hu), delay, rm, s1);
                for (size_t k = 0; k < n; k++) {
                    double ju = (rp[k] - rm[k]) / (2 * hu), jd = (rb[k] - rc_[k]) / span;
                    jtj[0][1] += ju * jd;
                    jtj[1][1] += jd * jd;
                }
            }
            free(rp);
            free(rm);
        }
    }
    double theta = exp(u);
    double sigma2 = n > (size_t)n_par ? sse / (double)(n - (size_t)n_par) : NAN;
    double tq = bf_t975((double)n - n_par);
    double var_u, var_d = NAN;
    if (n_par == 1) {
        var_u = sigma2 / jtj[0][0];
    } else {
        double det = jtj[0][0] * jtj[1][1] - jtj[0][1] * jtj[0][1];
        var_u = sigma2 * jtj[1][1] / det;
        var_d = sigma2 * jtj[0][0] / det;
    }
    /* theta leans on K_t and c2 (the ODE's steady state): add g^T Cov g, with
     * g = d(ln theta)/d(K_t, c2) from refits at +- one standard error */
    {
        double se[2] = {sqrt(r->kt_c2_cov[0][0]), sqrt(r->kt_c2_cov[1][1])}, g[2] = {0, 0};
        for (int i = 0; i < 2; i++) {
            if (!(se[i] > 0)) continue;
            double *par = i == 0 ? &c.kt : &c.c2, keep = *par;
            int e2;
            *par = keep + se[i];
            double up = fit_u(&c, delay, s1, &e2, u);
            *par = keep - se[i];
            double um = fit_u(&c, delay, s1, &e2, u);
            *par = keep;
            g[i] = (up - um) / (2 * se[i]);
        }
        double prop = g[0] * g[0] * r->kt_c2_cov[0][0] + 2 * g[0] * g[1] * r->kt_c2_cov[0][1] +
                      g[1] * g[1] * r->kt_c2_cov[1][1];
        if (prop > 0) var_u += prop;
    }
    if (!(n > (size_t)n_par) || !(var_u >= 0) || !isfinite(theta)) {
        snprintf(th->how, sizeof th->how, "the transient fit did not converge");
        goto out;
    }
    if (edge) {
        size_t used = strlen(r->notes);
        snprintf(r->notes + used, sizeof r->notes - used, "%sJ fit: best time constant at the edge of "
                 "the search range (0.1 ms .. 10 s): check the log", used ? "\n" : "");
    }
    th->ok = 1;
    th->value = theta;
    th->ci95 = theta * tq * sqrt(var_u);
    th->rms = sqrt(sse / (double)n);
    th->n = n;
    snprintf(th->how, sizeof th->how, "motor ODE fitted to %zu speed samples after %zu duty steps%s", n,
             c.n_win, d->n_motors > 1 ? " (all motors)" : "");
    if (o->fit_delay) {
        r->delay.ok = 1;
        r->delay.value = delay;
        r->delay.ci95 = tq * sqrt(var_d);
        r->delay.n = n;
        snprintf(r->delay.how, sizeof r->delay.how, "input delay fitted with J");
    } else {
        r->delay.ok = 0;
        r->delay.value = delay;
        snprintf(r->delay.how, sizeof r->delay.how, "fixed at %g s", delay);
    }
    if (r->r_motor.ok) {
        double j = theta * r->k_t.value / r->r_motor.value;
        double q = sqrt(pow(th->ci95 / theta, 2) + pow(r->k_t.ci95 / r->k_t.value, 2) +
                        pow(r->r_motor.ci95 / r->r_motor.value, 2));
        r->j_rotor.ok = 1;
        r->j_rotor.value = j;
        r->j_rotor.ci95 = j * q;
        r->j_rotor.rms = th->rms;
        r->j_rotor.n = n;
        snprintf(r->j_rotor.how, sizeof r->j_rotor.how, "J = theta K_t / R from the transient fit");
    } else {
        snprintf(r->j_rotor.how, sizeof r->j_rotor.how,
                 "not identifiable without R: the dynamics fix J R / K_t = %.4g only", theta);
    }
    step_table(&c, o, r, theta, delay, s1, s2);
out:
    free(s1);
    free(s2);
    free(ra);
    free(rb);
    free(rc_);
    teardown(&c);
}
