/* host_sim/metrics.h - flight metrics computed on line, step by step, so a
 * run of any length needs no stored trace: RMS and maximum of an error,
 * share of time saturated, and settling times (the time after which an error
 * stays inside a tolerance for the rest of the watch). */
#ifndef HOST_SIM_METRICS_H
#define HOST_SIM_METRICS_H

typedef struct {
    double sum_sq, max;
    long n;
} metric_err_t;

void metric_err_add(metric_err_t *m, double e);
double metric_err_rms(const metric_err_t *m);   /* 0 with no samples */

/* Settling of |x - target| below tol, watched from t_start. */
typedef struct {
    int active;
    double t_start, tol, target[3];
    int dims;                 /* 1: scalar (target[0]), 3: a point */
    double t_last_out;        /* last time the error was outside tol (< t_start: never) */
    double err_last, err_max;
} settle_t;

void settle_begin(settle_t *s, double t_start, const double *target, int dims, double tol);
/* Feed the value at time t (x has dims entries); returns the current error. */
double settle_update(settle_t *s, double t, const double *x);
/* Watch over at t_end: settling time (first time after which it stayed inside),
 * measured from t_start; -1 if it was outside at the end. */
double settle_time(const settle_t *s, double dt);
void settle_end(settle_t *s);

/* angle between two unit quaternions [w,x,y,z], rad */
double quat_angle_between(const double a[4], const double b[4]);
/* angle between the directions R(a) u and R(b) u, rad */
double axis_angle_between(const double a[4], const double b[4], const double u[3]);

#endif
