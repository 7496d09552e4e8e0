/* host_sim/svg_plot.h - SVG figures of simulated flights (host only).
 *
 * A figure is a grid of panels, cols x rows, filled row by row (index 0 is top
 * left). A panel is either a time panel (x is time, series are decimated per
 * pixel column keeping each column's min and max, so peaks survive) or an XY
 * panel (e.g. the trajectory y over x, optionally with equal scales). Series
 * are lines: a name for the legend, a palette colour, solid or dashed
 * (setpoints; drawn beneath the solid lines). Ranges are automatic unless
 * set; ticks are 1, 2 or 5 x 10^k. The legend goes in the box corner that
 * covers the least line; if every corner covers some, the y range gets
 * headroom for it.
 * Non-finite points (NaN, inf) and |values| > SVG_MAX_ABS break a line.
 *
 * Typical use, with a row-major log of ncol doubles per row:
 *     svg_figure_t *f = svg_figure_new("hover, quad_x", 2, 3);
 *     svg_panel_t *p = svg_panel(f, 0, "Altitude", "time, s", "z, m");
 *     svg_series(p, "pz", &log[0], &log[3], rows, ncol, ncol, SVG_BLUE);
 *     svg_series(p, "pz setpoint", &log[0], &log[20], rows, ncol, ncol,
 *                SVG_BLUE | SVG_DASHED);
 *     if (svg_figure_write(f, "out/hover.svg") != 0) perror("out/hover.svg");
 *     svg_figure_free(f);
 * The figure copies the data (decimating series longer than SVG_KEEP_MAX
 * points), so the caller's arrays may be freed after svg_series returns.
 * Functions taking a panel accept NULL (a failed svg_panel) and return -1. */
#ifndef HOST_SIM_SVG_PLOT_H
#define HOST_SIM_SVG_PLOT_H

#include <stddef.h>

typedef struct svg_figure svg_figure_t;
typedef struct svg_panel svg_panel_t;

/* Series style: a colour, optionally | SVG_DASHED | SVG_MARKERS |
 * SVG_JOIN_GAPS. SVG_AUTO takes the next palette colour not yet used
 * explicitly or automatically in the panel. */
enum svg_colour {
    SVG_AUTO = 0,
    SVG_BLUE, SVG_RED, SVG_GREEN, SVG_ORANGE, SVG_PURPLE,
    SVG_BROWN, SVG_PINK, SVG_GREY, SVG_OLIVE, SVG_CYAN,
    SVG_N_COLOURS = SVG_CYAN /* number of palette colours */
};
#define SVG_DASHED 0x100
/* Marks the first point with a dot and the last with a square (where a
 * trajectory starts and ends). */
#define SVG_MARKERS 0x200
/* Joins the line across NaN/inf points instead of breaking it (a column
 * logged at a lower rate, NaN between its samples). */
#define SVG_JOIN_GAPS 0x400
#define SVG_COLOUR_MASK 0xff

/* Values beyond this magnitude are treated like NaN (keeps all tick and
 * pixel arithmetic finite). */
#define SVG_MAX_ABS 1e300
/* Series longer than this are decimated when added (to 4 points per 1/8192
 * of the x span for time panels, so the final per-pixel pass sees the same
 * peaks). */
#define SVG_KEEP_MAX 32768u

/* New empty figure; title may be NULL (no title line). cols, rows in 1..16.
 * Returns NULL with errno EINVAL or ENOMEM. */
svg_figure_t *svg_figure_new(const char *title, int cols, int rows);

/* Size of each panel's cell in pixels (default 540 x 300; 200..4000). */
int svg_figure_set_cell_size(svg_figure_t *fig, int width_px, int height_px);

/* Defines (or resets, dropping its series) the time panel in cell index
 * (0 .. cols*rows-1, row by row). Labels carry their unit, e.g. "time, s",
 * "z, m"; any of them may be NULL. Returns NULL (errno EINVAL/ENOMEM) on a
 * bad index or no memory. */
svg_panel_t *svg_panel(svg_figure_t *fig, int index, const char *title,
                       const char *xlabel, const char *ylabel);

/* The same for an XY panel (a path in the plane, points joined in order).
 * equal_aspect != 0: one metre is as long on both axes. */
svg_panel_t *svg_panel_xy(svg_figure_t *fig, int index, const char *title,
                          const char *xlabel, const char *ylabel,
                          int equal_aspect);

/* Adds a line of n points (x[i*stride_x], y[i*stride_y]); strides count
 * doubles (1 for a plain array, the column count for a column of a row-major
 * log). x == NULL means x = 0, 1, ..., n-1. name may be NULL (not in the
 * legend). Returns 0, or -1 with errno EINVAL (NULL panel, NULL y, a zero
 * stride) or ENOMEM. */
int svg_series(svg_panel_t *panel, const char *name, const double *x,
               const double *y, size_t n, size_t stride_x, size_t stride_y,
               int style);

/* Fixed axis ranges (lo < hi, finite) instead of automatic; lines leaving the
 * range are clipped at the box. For a time panel with a fixed x range the
 * automatic y range uses only the points inside it. */
int svg_panel_set_xlim(svg_panel_t *panel, double lo, double hi);
int svg_panel_set_ylim(svg_panel_t *panel, double lo, double hi);

/* Writes the figure as an SVG file. Returns 0, or -1 with errno set (from
 * fopen/fwrite/fclose, ENOMEM, or EINVAL for a NULL argument); the caller
 * prints the error. A failed write may leave a partial file. */
int svg_figure_write(const svg_figure_t *fig, const char *path);

void svg_figure_free(svg_figure_t *fig);

/* ---- exposed for tests and for other host tools ---- */

/* Nice ticks for an axis over [*lo, *hi] (finite, *lo < *hi, |.| <= 1e300,
 * span >= 1e-290 and >= 1e-12 of the magnitude so ticks are representable):
 * a step s = {1, 2, 5} x 10^k and the multiples of s inside the range, at
 * least min_n and at most max_n of them (2 <= min_n <= max_n), the count
 * nearest (min_n + max_n) / 2 preferred, ties to the larger step. When no
 * step gives such a count (e.g. step 2 gives 9 and step 5 gives 3), the
 * range is widened outward, by less than one step, to further multiples of
 * the larger step, the cheaper side first. So the ticks cover the range: no
 * gap of a full step at either end. Writes up to cap ticks, ascending, and
 * the step to *step; returns the tick count, or -1 on bad input. */
int svg_nice_ticks(double *lo, double *hi, int min_n, int max_n,
                   double *ticks, int cap, double *step);

/* Automatic axis range of data in [dmin, dmax] (dmin <= dmax, finite): the
 * data widened by margin (fraction of the span) each side; a zero or
 * round-off-sized span (< 1e-6 of the magnitude) is widened to a readable
 * one around the centre. Writes *lo < *hi. */
void svg_auto_range(double dmin, double dmax, double margin, double *lo,
                    double *hi);

/* Tick labels without float noise ("0.3", not "0.30000000000000004"): fixed
 * notation with as many decimals as the step needs, or scientific ("2.5e-7")
 * when the axis is very large or very small. One call per axis so all labels
 * share a notation. labels[i] gets up to SVG_LABEL_MAX bytes. */
#define SVG_LABEL_MAX 32
void svg_tick_labels(const double *ticks, int n, double step,
                     char labels[][SVG_LABEL_MAX]);

#endif
