/* host_sim/benchfit_report.c - benchfit_report.h. */
#include <math.h>
#include <string.h>
#include "host_sim/benchfit_report.h"

static void line(FILE *f, const char *name, const char *unit, const bf_est_t *e, const char *rms_unit)
{
    if (!e->ok) {
        fprintf(f, "  %-22s %-12s %s\n", name, "-", e->how);
        return;
    }
    char ci[48], rms[32];
    if (isfinite(e->ci95) && e->ci95 < fabs(e->value))
        snprintf(ci, sizeof ci, "+- %.3g (%.2g %%)", e->ci95, 100 * e->ci95 / fabs(e->value));
    else if (isfinite(e->ci95))
        snprintf(ci, sizeof ci, "+- %.3g", e->ci95);
    else
        snprintf(ci, sizeof ci, "-");
    if (isfinite(e->rms) && rms_unit) snprintf(rms, sizeof rms, "%.3g %s", e->rms, rms_unit);
    else snprintf(rms, sizeof rms, "-");
    fprintf(f, "  %-22s %-12.6g %-24s %-14s %s [%s]\n", name, e->value, ci, rms, e->how, unit);
}

void bf_report(FILE *f, const bf_data_t *d, const bf_fit_opts_t *o, const bf_result_t *r)
{
    fprintf(f, "benchfit %s: %s, %zu rows, %d motor%s\n", d->source, d->layout, d->n, d->n_motors,
            d->n_motors == 1 ? "" : "s");
    fprintf(f, "  columns: %s\n", d->columns);
    if (d->notes[0]) fprintf(f, "  reader: %s\n", d->notes);
    if (d->has_time)
        fprintf(f, "  steady: %zu rows in %zu points (duty held %g s within %g)%s\n", r->n_steady,
                r->n_points, o->settle_s, o->steady_tol, r->steady_fallback ? ", fallback: all rows" : "");
    else
        fprintf(f, "  steady: quasi-static sweep, every row a point (%zu)\n", r->n_points);
    if (r->n_thrust_zero)
        fprintf(f, "  thrust at zero speed: mean %.4g N over %zu rows (%s)\n", r->thrust_zero_n,
                r->n_thrust_zero, o->tare == BF_TARE_NONE ? "kept: fit through the origin; --tare zero removes it"
                : o->tare == BF_TARE_ZERO ? "removed (--tare zero)" : "offset fitted (--tare fit)");
    fprintf(f, "\n  %-22s %-12s %-24s %-14s %s\n", "parameter", "value", "95 % interval", "RMS residual",
            "from [unit]");
    line(f, "C_L", "N/(rad/s)^2", &r->c_lift, "N");
    if (r->thrust_offset.ok) line(f, "thrust offset", "N", &r->thrust_offset, NULL);
    line(f, "kappa (torque)", "m", &r->kappa, "N m");
    if (r->torque_offset.ok) line(f, "torque offset", "N m", &r->torque_offset, NULL);
    line(f, "K_t", "V s/rad", &r->k_t, "V");
    line(f, "c2 = (R/K_t) kappa C_L", "V/(rad/s)^2", &r->c2, "V");
    line(f, "R (current)", "ohm", &r->r_current, "A");
    if (r->i0_a.ok) line(f, "i0 (current at 0 duty)", "A", &r->i0_a, "A");
    if (d->has_current) line(f, "K_t (current alone)", "V s/rad", &r->k_t_current, "A");
    line(f, "R", "ohm", &r->r_motor, NULL);
    line(f, "kappa", "m", &r->kappa_final, NULL);
    line(f, "J R / K_t", "kg m^2 ohm rad/(V s)", &r->theta, "rad/s");
    line(f, "J", "kg m^2", &r->j_rotor, NULL);
    if (r->delay.ok || o->delay_s > 0) line(f, "input delay", "s", &r->delay, NULL);
    line(f, "time constant at hover", "s", &r->tau_hover, NULL);
    if (isfinite(r->phi_hover))
        fprintf(f, "  hover: %.4g N per rotor at %.1f rad/s (%.0f rpm), duty %.4f at %.3g V\n",
                o->hover_thrust_n, r->phi_hover, r->phi_hover * 60 / (2 * 3.14159265358979323846),
                r->duty_hover, r->vcc_mean);
    if (r->notes[0]) {
        fprintf(f, "\n");
        const char *s = r->notes;
        while (*s) {
            size_t n = strcspn(s, "\n");
            fprintf(f, "  note: %.*s\n", (int)n, s);
            s += n;
            if (*s) s++;
        }
    }
    if (r->n_bins) {
        fprintf(f, "\n  effective K_t(alpha) = Vcc alpha / phi (seed Section 3.2.1): the unloaded Eq. 20\n"
                   "  reads the propeller's load as a K_t that grows with speed; the loaded steady state\n"
                   "  K_t + c2 phi explains it with one K_t.\n");
        fprintf(f, "  %-11s %6s %12s %14s %10s %16s\n", "duty", "points", "phi rad/s", "Vcc alpha/phi",
                "sd", "K_t + c2 phi");
        for (int i = 0; i < r->n_bins; i++) {
            const bf_bin_t *b = &r->bin[i];
            fprintf(f, "  %.2f-%.2f  %6zu %12.1f %14.6g %10.2g %16.6g\n", b->duty_lo, b->duty_hi, b->n,
                    b->phi_mean, b->kt_eff_mean, b->kt_eff_sd, b->kt_loaded);
        }
    }
    if (r->n_steps) {
        fprintf(f, "\n  step responses (63 %% times after the first row at the new duty; tau_lin is the\n"
                   "  linearised time constant J / (K_t^2/R + 2 kappa C_L phi) at the settled speed)\n");
        fprintf(f, "  %9s %5s %11s %11s %11s %12s %10s %10s\n", "t s", "motor", "duty", "phi0 rad/s",
                "phi_inf", "t63 meas ms", "t63 model", "tau_lin");
        for (int i = 0; i < r->n_steps; i++) {
            const bf_step_t *s = &r->step[i];
            fprintf(f, "  %9.3f %5d %5.3f->%5.3f %11.1f %11.1f %12.2f %10.2f %10.2f\n", s->t_s,
                    s->motor + 1, s->duty0, s->duty1, s->phi0, s->phi_inf, 1e3 * s->t63_meas_s,
                    1e3 * s->t63_model_s, 1e3 * s->tau_lin_s);
        }
    }
    fprintf(f, "\n  airframe keys (paste into the airframe file):\n");
    bf_report_keys(f, d, r);
}

static void key(FILE *f, const char *name, const bf_est_t *e, const char *what)
{
    if (e->ok)
        fprintf(f, "%-9s %-12.5g # %s, 95 %% +- %.2g (%s)\n", name, e->value, what, e->ci95, e->how);
    else
        fprintf(f, "# %-7s not identifiable from this log: %s\n", name, e->how);
}

void bf_report_keys(FILE *f, const bf_data_t *d, const bf_result_t *r)
{
    fprintf(f, "# fitted by anyrotor benchfit from %s (%s)\n", d->source, d->layout);
    key(f, "c_lift", &r->c_lift, "C_L, N/(rad/s)^2");
    key(f, "kappa", &r->kappa_final, "C_D/C_L, m");
    key(f, "k_t", &r->k_t, "K_t, V s/rad");
    key(f, "r_motor", &r->r_motor, "R, ohm");
    key(f, "j_rotor", &r->j_rotor, "J, kg m^2");
    if (!r->j_rotor.ok && r->theta.ok)
        fprintf(f, "#         the transients give J R / K_t = %.5g: J = %.5g / R_ohm kg m^2\n", r->theta.value,
                r->theta.value * r->k_t.value);
}
