/* host_sim/open_loop_plot.c - the seed's Figures 2-4 as one SVG: position,
 * body velocity, ZYX Euler angles, body rates, rotor speeds and duties against
 * time, from the DESIGN.md columns of a flight log. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include "host_sim/open_loop_plot.h"
#include "host_sim/svg_plot.h"
#include "model/model.h"

static void add_cols(svg_panel_t *p, const flight_log_t *log, const char *const *cols,
                     const char *const *labels, int n)
{
    int ct = flight_log_col(log, "t");
    for (int i = 0; i < n; i++) {
        int c = flight_log_col(log, cols[i]);
        if (c < 0) continue;
        svg_series(p, labels[i], log->data + ct, log->data + c, log->n_rows, (size_t)log->n_cols,
                   (size_t)log->n_cols, SVG_AUTO);
    }
}

int open_loop_plot(const flight_log_t *log, int n_rotors, const char *title, const char *path)
{
    svg_figure_t *f = svg_figure_new(title, 2, 3);
    if (!f) return -1;
    static const char *const pos[] = {"px", "py", "pz"}, *const pos_l[] = {"x", "y", "z"};
    static const char *const vel[] = {"vx", "vy", "vz"}, *const vel_l[] = {"v_x^b", "v_y^b", "v_z^b"};
    static const char *const rate[] = {"wx", "wy", "wz"}, *const rate_l[] = {"p (x)", "q (y)", "r (z)"};
    add_cols(svg_panel(f, 0, "Position (world)", "time, s", "position, m"), log, pos, pos_l, 3);
    add_cols(svg_panel(f, 1, "Velocity (body axes)", "time, s", "velocity, m/s"), log, vel, vel_l, 3);

    /* Euler angles from the quaternion columns, in degrees */
    size_t n = log->n_rows;
    double *eul = malloc((n ? n : 1) * 4 * sizeof(double));
    if (!eul) { svg_figure_free(f); errno = ENOMEM; return -1; }
    int ct = flight_log_col(log, "t"), cq = flight_log_col(log, "qw");
    for (size_t r = 0; r < n; r++) {
        const double *row = log->data + r * (size_t)log->n_cols;
        double rpy[3];
        quat_to_euler_zyx_d(row + cq, rpy);
        eul[4 * r] = row[ct];
        for (int k = 0; k < 3; k++) eul[4 * r + 1 + k] = rpy[k] * 57.29577951308232;
    }
    svg_panel_t *pe = svg_panel(f, 2, "Attitude (ZYX Euler)", "time, s", "angle, deg");
    svg_series(pe, "roll", eul, eul + 1, n, 4, 4, SVG_AUTO);
    svg_series(pe, "pitch", eul, eul + 2, n, 4, 4, SVG_AUTO);
    svg_series(pe, "yaw", eul, eul + 3, n, 4, 4, SVG_AUTO);
    free(eul);

    add_cols(svg_panel(f, 3, "Body rates", "time, s", "rate, rad/s"), log, rate, rate_l, 3);
    svg_panel_t *pr = svg_panel(f, 4, "Rotor speeds", "time, s", "speed, rad/s");
    svg_panel_t *pu = svg_panel(f, 5, "Duty commands", "time, s", "duty");
    for (int i = 0; i < n_rotors; i++) {
        char c[24], l[24];
        snprintf(c, sizeof c, "phi%d", i + 1);
        snprintf(l, sizeof l, "rotor %d", i + 1);
        const char *cc = c, *ll = l;
        add_cols(pr, log, &cc, &ll, 1);
        snprintf(c, sizeof c, "u%d", i + 1);
        add_cols(pu, log, &cc, &ll, 1);
    }
    int rc = svg_figure_write(f, path);
    svg_figure_free(f);
    return rc;
}
