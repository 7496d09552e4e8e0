/* host_sim/fly_plot.c - the fly figure (fly_plot.h) on host_sim/svg_plot. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include "host_sim/fly_plot.h"
#include "host_sim/scenarios.h"
#include "host_sim/svg_plot.h"

/* a column of the log as a strided series; -1 when the column is missing */
static int add(svg_panel_t *p, const flight_log_t *log, const char *xname, const char *yname,
               const char *label, int style)
{
    int cx = flight_log_col(log, xname), cy = flight_log_col(log, yname);
    if (cx < 0 || cy < 0 || log->n_rows == 0) return -1;
    size_t nc = (size_t)log->n_cols;
    return svg_series(p, label, log->data + cx, log->data + cy, log->n_rows, nc, nc, style);
}

int fly_plot(const flight_log_t *log, int n_rotors, const char *title, const char *path)
{
    svg_figure_t *f = svg_figure_new(title, 2, 3);
    if (!f) return -1;
    int rc = 0;
    svg_panel_t *p = svg_panel_xy(f, 0, "Trajectory (top view)", "x, m", "y, m", 1);
    rc |= add(p, log, "ref_x", "ref_y", "reference", SVG_GREY | SVG_DASHED);
    rc |= add(p, log, "px", "py", "flown", SVG_BLUE | SVG_MARKERS);

    p = svg_panel(f, 1, "Position against reference", "time, s", "m");
    rc |= add(p, log, "t", "ref_x", "x ref", SVG_BLUE | SVG_DASHED);
    rc |= add(p, log, "t", "ref_y", "y ref", SVG_RED | SVG_DASHED);
    rc |= add(p, log, "t", "ref_z", "z ref", SVG_GREEN | SVG_DASHED);
    rc |= add(p, log, "t", "px", "x", SVG_BLUE);
    rc |= add(p, log, "t", "py", "y", SVG_RED);
    rc |= add(p, log, "t", "pz", "z", SVG_GREEN);

    p = svg_panel_xy(f, 2, "Trajectory (side view)", "x, m", "z, m", 1);
    rc |= add(p, log, "ref_x", "ref_z", "reference", SVG_GREY | SVG_DASHED);
    rc |= add(p, log, "px", "pz", "flown", SVG_BLUE | SVG_MARKERS);

    p = svg_panel(f, 3, "Attitude error (true vs wanted)", "time, s", "deg");
    rc |= add(p, log, "t", "att_err_deg", "error", SVG_PURPLE);

    p = svg_panel(f, 4, "Rotor speeds", "time, s", "rad/s");
    char name[16];
    for (int i = 0; i < n_rotors; i++) {
        snprintf(name, sizeof name, "phi%d", i + 1);
        rc |= add(p, log, "t", name, name, SVG_AUTO);
    }
    p = svg_panel(f, 5, "Failsafe state (0 disarmed 1 armed 2 hold 3 land), saturation", "time, s", "");
    rc |= add(p, log, "t", "state", "state", SVG_BLUE);
    rc |= add(p, log, "t", "saturated", "saturated", SVG_RED);
    if (rc) {
        svg_figure_free(f);
        errno = EINVAL;
        return -1;
    }
    rc = svg_figure_write(f, path);
    svg_figure_free(f);
    return rc;
}

flight_log_t *fly_log_begin(flight_log_t *log, int n_rotors, const char *csv, const char *svg)
{
    flight_log_init(log);
    if (!csv && !svg) return NULL;
    scen_log_add_cols(log, n_rotors);
    return log;
}

int fly_write_outputs(const flight_log_t *log, int n_rotors, const char *title, const char *csv, const char *svg,
                      const char *cmd)
{
    int rc = 0;
    if (csv) {
        if (flight_log_write_csv(log, csv)) {
            fprintf(stderr, "anyrotor %s: cannot write %s: %s\n", cmd, csv, strerror(errno));
            rc = 1;
        } else {
            printf("  wrote %s\n", csv);
        }
    }
    if (svg) {
        if (fly_plot(log, n_rotors, title, svg)) {
            fprintf(stderr, "anyrotor %s: cannot write %s: %s\n", cmd, svg, strerror(errno));
            rc = 1;
        } else {
            printf("  wrote %s\n", svg);
        }
    }
    return rc;
}
