/* host_sim/metrics.c - on-line flight metrics (metrics.h). */
#include <math.h>
#include <string.h>
#include "host_sim/metrics.h"
#include "model/model.h"

void metric_err_add(metric_err_t *m, double e)
{
    m->sum_sq += e * e;
    if (!(e <= m->max)) m->max = e; /* NaN propagates into max */
    m->n++;
}

double metric_err_rms(const metric_err_t *m) { return m->n ? sqrt(m->sum_sq / (double)m->n) : 0.0; }

void settle_begin(settle_t *s, double t_start, const double *target, int dims, double tol)
{
    memset(s, 0, sizeof *s);
    s->active = 1;
    s->t_start = t_start;
    s->tol = tol;
    s->dims = dims == 3 ? 3 : 1;
    for (int k = 0; k < s->dims; k++) s->target[k] = target[k];
    s->t_last_out = t_start - 1.0;
}

double settle_update(settle_t *s, double t, const double *x)
{
    if (!s->active) return s->err_last;
    double e2 = 0.0;
    for (int k = 0; k < s->dims; k++) {
        double d = x[k] - s->target[k];
        e2 += d * d;
    }
    double e = sqrt(e2);
    if (!(e <= s->tol)) s->t_last_out = t;
    if (!(e <= s->err_max)) s->err_max = e;
    s->err_last = e;
    return e;
}

double settle_time(const settle_t *s, double dt)
{
    if (!(s->err_last <= s->tol)) return -1.0;
    if (s->t_last_out < s->t_start) return 0.0;
    return s->t_last_out + dt - s->t_start;
}

void settle_end(settle_t *s) { s->active = 0; }

/* atan2(s, c) for s >= 0. The metrics take one per control period, nearly
 * always of a small angle: there atan(x), x = s/c <= 1/16, is its Taylor
 * series to x^15 (the first term left out, x^17/17 < 2e-22 x, is below half
 * an ulp), a fifth of libm's cost; elsewhere libm. */
static double angle_atan2(double s, double c)
{
    if (c > 0.0 && s <= 0.0625 * c) {
        double x = s / c, y = x * x;
        double p = 1.0 / 13.0 - y * (1.0 / 15.0);
        p = -1.0 / 11.0 + y * p;
        p = 1.0 / 9.0 + y * p;
        p = -1.0 / 7.0 + y * p;
        p = 1.0 / 5.0 + y * p;
        p = -1.0 / 3.0 + y * p;
        return x + x * (y * p);
    }
    return atan2(s, c);
}

double quat_angle_between(const double a[4], const double b[4])
{
    double d = fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
    if (d > 1.0) d = 1.0;
    /* 2 acos(d), via atan2 for accuracy near 0 */
    return 2.0 * angle_atan2(sqrt(fmax(0.0, 1.0 - d * d)), d);
}

/* R(q) e_z, the third column of R(q) */
static void rotate_e_z(const double q[4], double out[3])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    out[0] = 2.0 * (x * z + w * y);
    out[1] = 2.0 * (y * z - w * x);
    out[2] = 1.0 - 2.0 * (x * x + y * y);
}

double axis_angle_between(const double a[4], const double b[4], const double u[3])
{
    double ua[3], ub[3], c[3];
    if (u[0] == 0.0 && u[1] == 0.0 && u[2] == 1.0) { /* a flat frame's thrust axis */
        rotate_e_z(a, ua);
        rotate_e_z(b, ub);
    } else {
        quat_rotate_d(a, u, ua);
        quat_rotate_d(b, u, ub);
    }
    vec3_cross_d(ua, ub, c);
    return angle_atan2(vec3_norm_d(c), vec3_dot_d(ua, ub));
}
