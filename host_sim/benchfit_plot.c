/* host_sim/benchfit_plot.c - benchfit_plot.h, drawn with host_sim/svg_plot.h.
 * Scatter points are lone points between NaN breaks (svg_plot draws them as dots). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/benchfit_plot.h"
#include "host_sim/svg_plot.h"

#define MAX_DOTS 6000   /* rows drawn per scatter (evenly thinned beyond) */
#define N_CURVE 200

typedef struct {
    double *x, *y;
    size_t n, cap;
    int fail;
} pts_t;

static void put(pts_t *p, double x, double y)
{
    if (p->n + 2 > p->cap) {
        size_t cap = p->cap ? 2 * p->cap : 256;
        double *nx = realloc(p->x, cap * sizeof *nx);
        if (nx) p->x = nx;
        double *ny = realloc(p->y, cap * sizeof *ny);
        if (ny) p->y = ny;
        if (!nx || !ny) { p->fail = 1; return; }
        p->cap = cap;
    }
    p->x[p->n] = x;
    p->y[p->n++] = y;
}

static void dot(pts_t *p, double x, double y)
{
    if (!isfinite(x) || !isfinite(y)) return;
    put(p, x, y);
    put(p, NAN, NAN);
}

static void clear(pts_t *p) { p->n = 0; }
static void release(pts_t *p) { free(p->x); free(p->y); memset(p, 0, sizeof *p); }

static int add(svg_panel_t *pn, const char *name, pts_t *p, int style)
{
    if (p->fail) { errno = ENOMEM; return -1; }
    if (!p->n) return 0;
    return svg_series(pn, name, p->x, p->y, p->n, 1, 1, style);
}

/* every k-th steady row so that at most MAX_DOTS are drawn */
static size_t thin(const bf_data_t *d, const bf_result_t *r)
{
    size_t n = 0;
    for (size_t k = 0; k < d->n; k++) n += r->steady[k] != 0;
    return n > MAX_DOTS ? (n + MAX_DOTS - 1) / MAX_DOTS : 1;
}

int bf_plot_svg(const bf_data_t *d, const bf_fit_opts_t *o, const bf_result_t *r, const char *path)
{
    char title[sizeof d->source + sizeof d->layout + 16];
    snprintf(title, sizeof title, "benchfit %s (%s)", d->source, d->layout);
    svg_figure_t *fig = svg_figure_new(title, 3, 2);
    if (!fig) return -1;
    pts_t a = {0}, b = {0};
    int rc = 0;
    size_t every = thin(d, r);
    int nm = d->n_motors;
    model_params_d mp;
    bf_equivalent_params(r, r->theta.ok ? r->theta.value : 1.0, &mp);

    /* 1: thrust per rotor vs rms speed */
    svg_panel_t *p = svg_panel_xy(fig, 0, "Thrust vs speed", "speed (rms over motors), rad/s",
                                  "thrust per rotor, N", 0);
    double phi_top = 0;
    for (size_t k = 0, i = 0; k < d->n; k++) {
        const bf_sample_t *s = &d->s[k];
        double ss = 0;
        int ok = 1;
        for (int m = 0; m < nm; m++) {
            ok &= isfinite(s->phi_rad_s[m]);
            ss += s->phi_rad_s[m] * s->phi_rad_s[m];
            if (s->phi_rad_s[m] > phi_top) phi_top = s->phi_rad_s[m];
        }
        if (!ok || !r->steady[k] || (i++ % every)) continue;
        if (d->has_thrust) dot(&a, sqrt(ss / nm), s->thrust_n / nm);
    }
    rc |= add(p, "steady rows", &a, SVG_BLUE);
    if (r->c_lift.ok) {
        double off = r->thrust_offset.ok ? r->thrust_offset.value : 0;
        double sum = 0; /* draw the curve with the sign the thrust was logged with */
        for (size_t k = 0; k < d->n; k++)
            if (isfinite(d->s[k].thrust_n)) sum += d->s[k].thrust_n;
        double sgn = sum < 0 ? -1 : 1;
        for (int i = 0; i <= N_CURVE; i++) {
            double phi = phi_top * i / N_CURVE;
            put(&b, phi, sgn * rotor_thrust_n_d(&mp, phi) + off / nm);
        }
        rc |= add(p, "C_L phi^2", &b, SVG_RED);
    }
    clear(&a);
    clear(&b);

    /* 2: torque vs thrust */
    p = svg_panel_xy(fig, 1, "Torque vs thrust", "thrust, N", "torque, N m", 0);
    double f_top = 0;
    for (size_t k = 0, i = 0; k < d->n; k++) {
        const bf_sample_t *s = &d->s[k];
        if (!r->steady[k] || !isfinite(s->torque_nm) || !isfinite(s->thrust_n) || (i++ % every)) continue;
        dot(&a, s->thrust_n, s->torque_nm);
        if (fabs(s->thrust_n) > f_top) f_top = fabs(s->thrust_n);
    }
    rc |= add(p, "steady rows", &a, SVG_BLUE);
    if (r->kappa.ok && f_top > 0) {
        /* the fitted line, with the sign of the logged data */
        double sf = 0, st = 0;
        for (size_t k = 0; k < d->n; k++)
            if (isfinite(d->s[k].torque_nm) && isfinite(d->s[k].thrust_n)) {
                sf += d->s[k].thrust_n;
                st += d->s[k].torque_nm;
            }
        double fs = sf < 0 ? -1 : 1, ts = st < 0 ? -1 : 1;
        put(&b, 0, r->torque_offset.ok ? r->torque_offset.value : 0);
        put(&b, fs * f_top, ts * r->kappa.value * f_top + (r->torque_offset.ok ? r->torque_offset.value : 0));
        rc |= add(p, "kappa thrust", &b, SVG_RED);
    }
    clear(&a);
    clear(&b);

    /* 3: speed vs duty, loaded fit and the unloaded reading */
    p = svg_panel_xy(fig, 2, "Speed vs duty (steady)", "duty", "speed, rad/s", 0);
    for (size_t k = 0, i = 0; k < d->n; k++) {
        const bf_sample_t *s = &d->s[k];
        if (!r->steady[k] || !isfinite(s->duty) || (i++ % every)) continue;
        for (int m = 0; m < nm; m++) dot(&a, s->duty, s->phi_rad_s[m]);
    }
    rc |= add(p, "steady rows", &a, SVG_BLUE);
    if (r->k_t.ok && isfinite(r->vcc_mean)) {
        for (int i = 0; i <= N_CURVE; i++) {
            double duty = (double)i / N_CURVE;
            put(&b, duty, rotor_speed_steady_rad_s_d(&mp, duty, r->vcc_mean));
        }
        char nmb[64];
        snprintf(nmb, sizeof nmb, "loaded fit at %.3g V", r->vcc_mean);
        rc |= add(p, nmb, &b, SVG_RED);
        clear(&b);
        /* Eq. 20 with the K_t of the lowest bin: where the unloaded model would go */
        double kt0 = r->n_bins ? r->bin[0].kt_eff_mean : r->k_t.value;
        for (int i = 0; i <= N_CURVE; i++) {
            double duty = (double)i / N_CURVE, phi = r->vcc_mean * duty / kt0;
            if (phi > 1.3 * phi_top) break;
            put(&b, duty, phi);
        }
        rc |= add(p, "unloaded Eq. 20 (low-duty K_t)", &b, SVG_GREY | SVG_DASHED);
    }
    clear(&a);
    clear(&b);

    /* 4: effective K_t(alpha) */
    p = svg_panel_xy(fig, 3, "Effective K_t(alpha) = Vcc alpha / phi", "duty", "K_t, V s/rad", 0);
    for (size_t k = 0, i = 0; k < d->n; k++) {
        const bf_sample_t *s = &d->s[k];
        if (!r->steady[k] || !isfinite(s->duty) || !isfinite(s->vcc_v) || !(s->duty > 0) || (i++ % every))
            continue;
        for (int m = 0; m < nm; m++)
            if (s->phi_rad_s[m] > 0) dot(&a, s->duty, s->vcc_v * s->duty / s->phi_rad_s[m]);
    }
    rc |= add(p, "rows", &a, SVG_BLUE);
    clear(&a);
    for (int i = 0; i < r->n_bins; i++) dot(&a, 0.5 * (r->bin[i].duty_lo + r->bin[i].duty_hi), r->bin[i].kt_eff_mean);
    rc |= add(p, "bin means", &a, SVG_ORANGE);
    if (r->k_t.ok) {
        for (int i = 0; i < r->n_bins; i++)
            put(&b, 0.5 * (r->bin[i].duty_lo + r->bin[i].duty_hi), r->bin[i].kt_loaded);
        rc |= add(p, "K_t + c2 phi (loaded fit)", &b, SVG_RED);
        clear(&b);
        put(&b, 0, r->k_t.value);
        put(&b, 1, r->k_t.value);
        rc |= add(p, "K_t", &b, SVG_RED | SVG_DASHED);
    }
    clear(&a);
    clear(&b);

    /* 5: step responses, time from each step */
    p = svg_panel(fig, 4, "Step responses (dots: log, lines: fitted ODE)", "time from step, s", "speed, rad/s");
    int shown = 0;
    for (int i = 0; i < r->n_steps && shown < 8; i++) {
        const bf_step_t *st = &r->step[i];
        if (st->motor != 0 || !r->phi_sim) continue;
        double t_end = st->t_s + (isfinite(st->tau_lin_s) ? 8 * st->tau_lin_s : 0.2);
        size_t n_in = 0;
        for (size_t k = st->k0; k <= st->k1 && d->s[k].t_s <= t_end; k++) n_in++;
        size_t step_every = n_in > 50 ? n_in / 50 : 1; /* about 50 dots: the line stays visible */
        for (size_t k = st->k0; k <= st->k1 && d->s[k].t_s <= t_end; k++) {
            if ((k - st->k0) % step_every == 0) dot(&a, d->s[k].t_s - st->t_s, d->s[k].phi_rad_s[0]);
            put(&b, d->s[k].t_s - st->t_s, r->phi_sim[k * (size_t)nm]);
        }
        char nmb[48];
        snprintf(nmb, sizeof nmb, "%.2f -> %.2f", st->duty0, st->duty1);
        int colour = 1 + shown % SVG_N_COLOURS;
        rc |= add(p, NULL, &a, colour);
        rc |= add(p, nmb, &b, colour);
        clear(&a);
        clear(&b);
        shown++;
    }
    if (!shown) {
        put(&a, 0, 0);
        put(&a, 1, 0);
        rc |= add(p, "no duty steps in this log", &a, SVG_GREY | SVG_DASHED);
        clear(&a);
    }

    /* 6: the whole log */
    if (d->has_time) {
        p = svg_panel(fig, 5, "Speed over the log", "time, s", "speed, rad/s");
        for (size_t k = 0; k < d->n; k++) put(&a, d->s[k].t_s, d->s[k].phi_rad_s[0]);
        rc |= add(p, "motor 1", &a, SVG_BLUE | SVG_JOIN_GAPS);
        if (r->phi_sim) {
            for (size_t k = 0; k < d->n; k++) put(&b, d->s[k].t_s, r->phi_sim[k * (size_t)nm]);
            rc |= add(p, "fitted ODE (after each step)", &b, SVG_RED);
        }
    } else {
        p = svg_panel_xy(fig, 5, "Speed vs row (no time column)", "row", "speed, rad/s", 0);
        for (size_t k = 0; k < d->n; k++) put(&a, (double)k, d->s[k].phi_rad_s[0]);
        rc |= add(p, "motor 1", &a, SVG_BLUE);
    }
    (void)o;
    release(&a);
    release(&b);
    if (rc == 0) rc = svg_figure_write(fig, path);
    else errno = ENOMEM;
    svg_figure_free(fig);
    return rc ? -1 : 0;
}
