/* host_sim/svg_plot.c - SVG figures of simulated flights (see svg_plot.h).
 *
 * Writing a figure goes, per panel: data ranges -> nice ticks -> box geometry
 * (the left margin of a column of panels fits its widest y tick label) ->
 * each series decimated in data space (time panels: first, min, max and last
 * point of every run of points in one pixel column, so peaks and the joins
 * between columns survive) -> clipped to the box (Liang-Barsky) -> mapped to
 * pixels -> legend put in the box corner that covers the least line length.
 * Tick steps are 1, 2 or 5 x 10^k with 4..8 ticks (Heckbert's "nice numbers"
 * idea, counting the multiples inside the range). */
#include "host_sim/svg_plot.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- types ---------------------------------------------------------------- */

enum { PANEL_UNUSED = 0, PANEL_TIME, PANEL_XY };

typedef struct {
    char *name;        /* NULL: not in the legend */
    int colour;        /* 1..SVG_N_COLOURS */
    int dashed, markers;
    double *x, *y;     /* n points; a NaN y marks a break */
    size_t n;
} series_t;

struct svg_panel {
    int kind;
    int equal_aspect;
    char *title, *xlabel, *ylabel;
    series_t *series;
    size_t n_series, cap_series;
    unsigned colours_used;    /* bit c set: palette colour c taken */
    int xlim_set, ylim_set;
    double xlim[2], ylim[2];
};

struct svg_figure {
    char *title;
    int cols, rows;
    int cell_w, cell_h;
    svg_panel_t *panels;      /* cols * rows */
};

/* Tableau 10, in the order of enum svg_colour (index 0 unused). */
static const char *const palette[SVG_N_COLOURS + 1] = {
    "#000000", "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
};

/* Layout, pixels and font sizes. */
#define CELL_W_DEFAULT 540
#define CELL_H_DEFAULT 300
#define FIG_TITLE_H 34
#define FS_FIG_TITLE 17
#define FS_TITLE 13
#define FS_LABEL 12
#define FS_TICK 11
#define FS_LEGEND 11
#define MARGIN_TOP 28       /* panel title above the box */
#define MARGIN_BOTTOM 46    /* x tick labels and the x label */
#define MARGIN_RIGHT 18
#define YLABEL_W 20         /* rotated y label left of the tick labels */
#define TICK_LEN 4
#define MAX_TICKS 16
#define FONT_FAMILY "DejaVu Sans, Liberation Sans, Arial, Helvetica, sans-serif"

/* ---- small helpers -------------------------------------------------------- */

static char *dup_or_null(const char *s, int *fail)
{
    if (!s) return NULL;
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (!d) { *fail = 1; return NULL; }
    memcpy(d, s, n);
    return d;
}

static int usable(double v) { return isfinite(v) && fabs(v) <= SVG_MAX_ABS; }

/* Estimated advance of text in DejaVu Sans, pixels (per-glyph classes are
 * close enough to size legend boxes and margins). */
static double text_width(const char *s, double font_px)
{
    double em = 0.0;
    if (!s) return 0.0;
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        unsigned c = *p;
        if ((c & 0xC0) == 0x80) continue;            /* UTF-8 continuation */
        if (strchr(".,:;il|!'I ", (int)c)) em += 0.32;
        else if (strchr("-()[]ftjr", (int)c)) em += 0.40;
        else if (strchr("mwMW", (int)c)) em += 0.92;
        else if (c >= 'A' && c <= 'Z') em += 0.70;
        else em += 0.62;
    }
    return em * font_px;
}

/* ---- ticks ----------------------------------------------------------------- */

static double pow10i(int e) { return pow(10.0, (double)e); }

/* Value of k * m * 10^e as the double nearest the decimal number, so 3 * 0.1
 * becomes 0.3 and not 0.30000000000000004. */
static double tick_value(double k, int m, int e)
{
    double km = k * (double)m;
    return e >= 0 ? km * pow10i(e) : km / pow10i(-e);
}

/* Multiples of s = m*10^e inside [lo, hi] (a 1e-9 step tolerance keeps a tick
 * that round-off puts just outside an end). */
static void inside_range(double lo, double hi, int m, int e, double *kmin,
                         double *kmax)
{
    double s = (double)m * pow10i(e);
    *kmin = ceil(lo / s - 1e-9);
    *kmax = floor(hi / s + 1e-9);
}

static int nice_ticks_impl(double *lo, double *hi, int min_n, int max_n,
                           int may_widen, double *ticks, int cap,
                           double *step_out)
{
    static const int mant[3] = {1, 2, 5};
    double a = *lo, b = *hi;
    if (!(isfinite(a) && isfinite(b) && a < b) || fabs(a) > SVG_MAX_ABS ||
        fabs(b) > SVG_MAX_ABS || min_n < 2 || max_n < min_n || cap < 0)
        return -1;
    double span = b - a;
    double mag = fmax(fabs(a), fabs(b));
    /* Ticks must be representable: k * step exact enough, step normal. */
    if (span < mag * 1e-12 || span < 1e-290) return -1;

    /* Candidates from a step giving about 2*max_n ticks upward until fewer
     * than min_n (at most ~10 candidates). */
    int e = (int)floor(log10(span / (2.0 * max_n + 2.0))) - 1;
    int best_m = 0, best_e = 0, best_c = -1;
    double best_dist = 1e9;
    int few_m = 0, few_e = 0, few_c = -1;      /* first step with too few */
    double target = 0.5 * (min_n + max_n);
    for (int it = 0; it < 40 && few_c < 0; it++) {
        int m = mant[it % 3];
        int ee = e + it / 3;
        double kmin, kmax;
        inside_range(a, b, m, ee, &kmin, &kmax);
        double c = kmax - kmin + 1.0;
        if (c >= min_n && c <= max_n) {
            double d = fabs(c - target);
            if (d <= best_dist) {  /* ties: the larger step (fewer ticks) */
                best_dist = d; best_m = m; best_e = ee; best_c = (int)c;
            }
        } else if (c < min_n) {
            few_m = m; few_e = ee; few_c = (int)c;
        }
    }
    int m, ee;
    double kmin, kmax;
    if (best_c >= 0) {
        m = best_m; ee = best_e;
        inside_range(a, b, m, ee, &kmin, &kmax);
    } else if (few_c >= 0) {
        /* The 2 -> 5 gap: no step gives a count in range. Use the larger
         * step and add ticks outside, the cheaper side first. */
        m = few_m; ee = few_e;
        inside_range(a, b, m, ee, &kmin, &kmax);
        double s = (double)m * pow10i(ee);
        if (may_widen) {
            while (kmax - kmin + 1.0 < min_n) {
                double cost_lo = a - (kmin - 1.0) * s;
                double cost_hi = (kmax + 1.0) * s - b;
                if (cost_lo <= cost_hi) kmin -= 1.0; else kmax += 1.0;
            }
        }
    } else {
        return -1;
    }
    int n = (int)(kmax - kmin + 1.0);
    if (n < 0) n = 0;
    for (int i = 0; i < n && i < cap; i++)
        ticks[i] = tick_value(kmin + i, m, ee);
    if (n > 0) {
        double first = tick_value(kmin, m, ee), last = tick_value(kmax, m, ee);
        if (first < *lo) *lo = first;   /* widened, or a 1e-9 step tolerance */
        if (last > *hi) *hi = last;
    }
    *step_out = tick_value(1.0, m, ee);
    return n;
}

int svg_nice_ticks(double *lo, double *hi, int min_n, int max_n,
                   double *ticks, int cap, double *step)
{
    if (!lo || !hi || !step || (!ticks && cap > 0)) return -1;
    return nice_ticks_impl(lo, hi, min_n, max_n, 1, ticks, cap, step);
}

void svg_auto_range(double dmin, double dmax, double margin, double *lo,
                    double *hi)
{
    double mag = fmax(fabs(dmin), fabs(dmax));
    double span = dmax - dmin;
    if (!(margin >= 0.0) || margin > 10.0) margin = 0.0;
    if (!(span >= fmax(mag * 1e-6, 1e-280))) {
        /* Constant (or round-off-flat) data: a readable range around it. */
        double c = 0.5 * dmin + 0.5 * dmax;
        double half = fabs(c) * 0.1;
        if (!(half >= 1e-280)) half = 1.0;
        *lo = c - half;
        *hi = c + half;
        return;
    }
    *lo = dmin - margin * span;
    *hi = dmax + margin * span;
    if (*lo < -SVG_MAX_ABS) *lo = -SVG_MAX_ABS;
    if (*hi > SVG_MAX_ABS) *hi = SVG_MAX_ABS;
}

/* "1.50e+06" -> "1.5e6", "2.0e-07" -> "2e-7". */
static void tidy_scientific(char *s)
{
    char *e = strchr(s, 'e');
    if (!e) return;
    char exp_part[16];
    int ex = atoi(e + 1);
    snprintf(exp_part, sizeof exp_part, "e%d", ex);
    char *end = e;                          /* strip mantissa zeros */
    if (memchr(s, '.', (size_t)(e - s))) {
        while (end > s && end[-1] == '0') end--;
        if (end > s && end[-1] == '.') end--;
    }
    *end = '\0';
    strcat(s, exp_part);
}

void svg_tick_labels(const double *ticks, int n, double step,
                     char labels[][SVG_LABEL_MAX])
{
    if (!ticks || !labels || n <= 0) return;
    double maxabs = 0.0;
    for (int i = 0; i < n; i++) maxabs = fmax(maxabs, fabs(ticks[i]));
    int e = (isfinite(step) && step > 0) ? (int)floor(log10(step) + 1e-9) : 0;
    int sci = maxabs >= 1e6 || (maxabs > 0 && maxabs < 1e-4) || e < -8;
    for (int i = 0; i < n; i++) {
        double v = ticks[i];
        char *out = labels[i];
        if (!isfinite(v)) { snprintf(out, SVG_LABEL_MAX, "?"); continue; }
        if (fabs(v) < fabs(step) * 1e-6) v = 0.0;   /* no "-0" or "1e-17" */
        if (!sci) {   /* zero too gets the axis' decimals: "0.0", "0.5" */
            int d = e < 0 ? -e : 0;
            snprintf(out, SVG_LABEL_MAX, "%.*f", d, v);
        } else if (v == 0.0) {
            snprintf(out, SVG_LABEL_MAX, "0");
        } else {
            int ev = (int)floor(log10(fabs(v)) + 1e-12);
            int p = ev - e;
            if (p < 0) p = 0;
            if (p > 15) p = 15;
            snprintf(out, SVG_LABEL_MAX, "%.*e", p, v);
            tidy_scientific(out);
        }
    }
}

/* ---- figure and panel construction ----------------------------------------- */

svg_figure_t *svg_figure_new(const char *title, int cols, int rows)
{
    if (cols < 1 || cols > 16 || rows < 1 || rows > 16) {
        errno = EINVAL;
        return NULL;
    }
    svg_figure_t *f = calloc(1, sizeof *f);
    if (!f) { errno = ENOMEM; return NULL; }
    int fail = 0;
    f->title = dup_or_null(title, &fail);
    f->panels = calloc((size_t)cols * (size_t)rows, sizeof *f->panels);
    if (fail || !f->panels) {
        free(f->title); free(f->panels); free(f);
        errno = ENOMEM;
        return NULL;
    }
    f->cols = cols;
    f->rows = rows;
    f->cell_w = CELL_W_DEFAULT;
    f->cell_h = CELL_H_DEFAULT;
    return f;
}

int svg_figure_set_cell_size(svg_figure_t *fig, int width_px, int height_px)
{
    if (!fig || width_px < 200 || width_px > 4000 || height_px < 200 ||
        height_px > 4000) {
        errno = EINVAL;
        return -1;
    }
    fig->cell_w = width_px;
    fig->cell_h = height_px;
    return 0;
}

static void panel_clear(svg_panel_t *p)
{
    for (size_t i = 0; i < p->n_series; i++) {
        free(p->series[i].name);
        free(p->series[i].x);
        free(p->series[i].y);
    }
    free(p->series);
    free(p->title);
    free(p->xlabel);
    free(p->ylabel);
    memset(p, 0, sizeof *p);
}

static svg_panel_t *panel_define(svg_figure_t *fig, int index, int kind,
                                 const char *title, const char *xlabel,
                                 const char *ylabel, int equal_aspect)
{
    if (!fig || index < 0 || index >= fig->cols * fig->rows) {
        errno = EINVAL;
        return NULL;
    }
    svg_panel_t *p = &fig->panels[index];
    panel_clear(p);
    int fail = 0;
    p->title = dup_or_null(title, &fail);
    p->xlabel = dup_or_null(xlabel, &fail);
    p->ylabel = dup_or_null(ylabel, &fail);
    if (fail) {
        panel_clear(p);
        errno = ENOMEM;
        return NULL;
    }
    p->kind = kind;
    p->equal_aspect = equal_aspect != 0;
    return p;
}

svg_panel_t *svg_panel(svg_figure_t *fig, int index, const char *title,
                       const char *xlabel, const char *ylabel)
{
    return panel_define(fig, index, PANEL_TIME, title, xlabel, ylabel, 0);
}

svg_panel_t *svg_panel_xy(svg_figure_t *fig, int index, const char *title,
                          const char *xlabel, const char *ylabel,
                          int equal_aspect)
{
    return panel_define(fig, index, PANEL_XY, title, xlabel, ylabel,
                        equal_aspect);
}

static int set_lim(svg_panel_t *p, double lo, double hi, int is_x)
{
    if (!p || !usable(lo) || !usable(hi) || !(lo < hi) ||
        hi - lo < fmax(fabs(lo), fabs(hi)) * 1e-9) {
        errno = EINVAL;
        return -1;
    }
    if (is_x) { p->xlim_set = 1; p->xlim[0] = lo; p->xlim[1] = hi; }
    else      { p->ylim_set = 1; p->ylim[0] = lo; p->ylim[1] = hi; }
    return 0;
}

int svg_panel_set_xlim(svg_panel_t *p, double lo, double hi)
{
    return set_lim(p, lo, hi, 1);
}

int svg_panel_set_ylim(svg_panel_t *p, double lo, double hi)
{
    return set_lim(p, lo, hi, 0);
}

/* A growable list of points; NaN y marks a break in the line. */
typedef struct {
    double *x, *y;
    size_t n, cap;
    int fail;
} ptbuf_t;

static void pt_push(ptbuf_t *b, double x, double y)
{
    if (b->fail) return;
    if (b->n == b->cap) {
        size_t cap = b->cap ? b->cap * 2 : 256;
        double *nx = realloc(b->x, cap * sizeof *nx);
        if (!nx) { b->fail = 1; return; }
        b->x = nx;
        double *ny = realloc(b->y, cap * sizeof *ny);
        if (!ny) { b->fail = 1; return; }
        b->y = ny;
        b->cap = cap;
    }
    b->x[b->n] = x;
    b->y[b->n] = y;
    b->n++;
}

/* A break, collapsing repeats and never leading. */
static void pt_break(ptbuf_t *b)
{
    if (b->n > 0 && !isnan(b->y[b->n - 1])) pt_push(b, NAN, NAN);
}

static void pt_free(ptbuf_t *b)
{
    free(b->x);
    free(b->y);
    memset(b, 0, sizeof *b);
}

/* Emits, in index order and once each, the first, min, max and last point of
 * a run [i0, i1] (indices into get()). */
typedef struct {
    const double *x, *y;
    size_t sx, sy;
    int join_gaps;     /* skip unusable points instead of breaking */
} src_t;

static double src_x(const src_t *s, size_t i)
{
    return s->x ? s->x[i * s->sx] : (double)i;
}

static double src_y(const src_t *s, size_t i) { return s->y[i * s->sy]; }

static void emit_run(ptbuf_t *out, const src_t *s, size_t first, size_t imin,
                     size_t imax, size_t last)
{
    size_t idx[4] = {first, imin, imax, last};
    for (int i = 1; i < 4; i++)      /* insertion sort of four */
        for (int j = i; j > 0 && idx[j] < idx[j - 1]; j--) {
            size_t t = idx[j]; idx[j] = idx[j - 1]; idx[j - 1] = t;
        }
    for (int i = 0; i < 4; i++)
        if (i == 0 || idx[i] != idx[i - 1])
            pt_push(out, src_x(s, idx[i]), src_y(s, idx[i]));
}

/* Min/max decimation by columns: column(x) gives an integer column; runs of
 * consecutive usable points in one column keep first, min, max, last. */
typedef struct {
    double x0, scale;   /* column = floor((x - x0) * scale), clamped */
    long lo, hi;
} columns_t;

static long column_of(const columns_t *c, double x)
{
    double f = (x - c->x0) * c->scale;
    if (!(f > (double)c->lo)) return c->lo;   /* also catches NaN */
    if (f >= (double)c->hi) return c->hi;
    return (long)floor(f);
}

static void decimate_columns(ptbuf_t *out, const src_t *s, size_t n,
                             const columns_t *cols)
{
    int open = 0;
    long col = 0;
    size_t first = 0, imin = 0, imax = 0, last = 0;
    for (size_t i = 0; i < n; i++) {
        double x = src_x(s, i), y = src_y(s, i);
        if (!usable(x) || !usable(y)) {
            if (s->join_gaps) continue;
            if (open) emit_run(out, s, first, imin, imax, last);
            open = 0;
            pt_break(out);
            continue;
        }
        long c = column_of(cols, x);
        if (open && c == col) {
            if (y < src_y(s, imin)) imin = i;
            if (y > src_y(s, imax)) imax = i;
            last = i;
            continue;
        }
        if (open) emit_run(out, s, first, imin, imax, last);
        open = 1;
        col = c;
        first = imin = imax = last = i;
    }
    if (open) emit_run(out, s, first, imin, imax, last);
}

/* Keeps a point when it moved more than tol from the last kept one; always
 * keeps the last point before a break. */
static void decimate_distance(ptbuf_t *out, const src_t *s, size_t n,
                              double tol_x, double tol_y)
{
    int have = 0;          /* a kept point in the current run */
    double kx = 0, ky = 0;
    size_t pending = 0;
    int has_pending = 0;   /* a skipped point that may end the run */
    for (size_t i = 0; i < n; i++) {
        double x = src_x(s, i), y = src_y(s, i);
        if (!usable(x) || !usable(y)) {
            if (s->join_gaps) continue;
            if (has_pending) pt_push(out, src_x(s, pending), src_y(s, pending));
            has_pending = have = 0;
            pt_break(out);
            continue;
        }
        if (!have || fabs(x - kx) > tol_x || fabs(y - ky) > tol_y) {
            pt_push(out, x, y);
            kx = x; ky = y;
            have = 1;
            has_pending = 0;
        } else {
            pending = i;
            has_pending = 1;
        }
    }
    if (has_pending) pt_push(out, src_x(s, pending), src_y(s, pending));
}

int svg_series(svg_panel_t *p, const char *name, const double *x,
               const double *y, size_t n, size_t stride_x, size_t stride_y,
               int style)
{
    if (!p || p->kind == PANEL_UNUSED || !y || stride_y == 0 ||
        (x && stride_x == 0)) {
        errno = EINVAL;
        return -1;
    }
    if (p->n_series == p->cap_series) {
        size_t cap = p->cap_series ? p->cap_series * 2 : 4;
        series_t *ns = realloc(p->series, cap * sizeof *ns);
        if (!ns) { errno = ENOMEM; return -1; }
        p->series = ns;
        p->cap_series = cap;
    }
    src_t s = {x, y, stride_x, stride_y, (style & SVG_JOIN_GAPS) != 0};
    ptbuf_t b = {0};
    size_t n_usable = 0;
    double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
    int monotone = 1;
    double xprev = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        double xi = src_x(&s, i), yi = src_y(&s, i);
        if (!usable(xi) || !usable(yi)) continue;
        n_usable++;
        if (xi < xprev) monotone = 0;
        xprev = xi;
        xmin = fmin(xmin, xi); xmax = fmax(xmax, xi);
        ymin = fmin(ymin, yi); ymax = fmax(ymax, yi);
    }
    if (n_usable > SVG_KEEP_MAX && p->kind == PANEL_TIME && monotone &&
        xmax > xmin) {
        columns_t c = {xmin, 8192.0 / (xmax - xmin), -1, 8192};
        decimate_columns(&b, &s, n, &c);
    } else if (n_usable > SVG_KEEP_MAX) {
        double tx = (xmax - xmin) / 16384.0, ty = (ymax - ymin) / 16384.0;
        decimate_distance(&b, &s, n, tx, ty);
    } else {
        for (size_t i = 0; i < n; i++) {
            double xi = src_x(&s, i), yi = src_y(&s, i);
            if (usable(xi) && usable(yi)) pt_push(&b, xi, yi);
            else if (!s.join_gaps) pt_break(&b);
        }
    }
    int fail = b.fail;
    char *nm = dup_or_null(name, &fail);
    if (fail) {
        pt_free(&b);
        free(nm);
        errno = ENOMEM;
        return -1;
    }
    int colour = style & SVG_COLOUR_MASK;
    if (colour < 1 || colour > SVG_N_COLOURS) {
        colour = 0;
        for (int c = 1; c <= SVG_N_COLOURS && !colour; c++)
            if (!(p->colours_used & (1u << c))) colour = c;
        if (!colour) colour = 1 + (int)(p->n_series % SVG_N_COLOURS);
    }
    p->colours_used |= 1u << colour;
    series_t *se = &p->series[p->n_series++];
    se->name = nm;
    se->colour = colour;
    se->dashed = (style & SVG_DASHED) != 0;
    se->markers = (style & SVG_MARKERS) != 0;
    se->x = b.x;
    se->y = b.y;
    se->n = b.n;
    return 0;
}

void svg_figure_free(svg_figure_t *fig)
{
    if (!fig) return;
    for (int i = 0; i < fig->cols * fig->rows; i++) panel_clear(&fig->panels[i]);
    free(fig->panels);
    free(fig->title);
    free(fig);
}

/* ---- layout ---------------------------------------------------------------- */

typedef struct {
    double lo, hi;
    double ticks[MAX_TICKS];
    char labels[MAX_TICKS][SVG_LABEL_MAX];
    int n;
    double step;
} axis_t;

typedef struct {
    int has_data;
    axis_t ax, ay;
    double bx, by, bw, bh;   /* plot box, pixels */
    ptbuf_t *lines;          /* per series, pixel polylines */
    double leg_x, leg_y, leg_w, leg_h;
    int leg_cols, leg_rows, leg_n;
    double leg_col_w, leg_cost;  /* line length under the legend, px */
    double headroom;             /* fraction of the box kept above the data */
    int leg_wide;                /* legend entries in a row, not a column */
} layout_t;

static void axis_ticks(axis_t *a, int min_n, int max_n, int may_widen)
{
    double step = 1.0;
    int n = nice_ticks_impl(&a->lo, &a->hi, min_n, max_n, may_widen, a->ticks,
                            MAX_TICKS, &step);
    if (n < 0) n = 0;
    if (n > MAX_TICKS) n = MAX_TICKS;
    a->n = n;
    a->step = step;
    svg_tick_labels(a->ticks, n, step, a->labels);
}

static double axis_label_width(const axis_t *a)
{
    double w = 0.0;
    for (int i = 0; i < a->n; i++) w = fmax(w, text_width(a->labels[i], FS_TICK));
    return w;
}

/* Data ranges of a panel; returns 0 when it has no usable point. */
static int data_ranges(const svg_panel_t *p, double *x0, double *x1,
                       double *y0, double *y1)
{
    *x0 = *y0 = INFINITY;
    *x1 = *y1 = -INFINITY;
    int any = 0;
    for (size_t s = 0; s < p->n_series; s++) {
        const series_t *se = &p->series[s];
        for (size_t i = 0; i < se->n; i++) {
            double x = se->x[i], y = se->y[i];
            if (isnan(y)) continue;
            *x0 = fmin(*x0, x); *x1 = fmax(*x1, x);
            if (p->xlim_set && (x < p->xlim[0] || x > p->xlim[1])) continue;
            *y0 = fmin(*y0, y); *y1 = fmax(*y1, y);
            any = 1;
        }
    }
    return any;
}

/* Ranges and ticks that do not depend on the box size. */
static void layout_axes(const svg_panel_t *p, layout_t *L)
{
    double x0, x1, y0, y1;
    L->has_data = data_ranges(p, &x0, &x1, &y0, &y1);
    if (!L->has_data) { x0 = 0; x1 = 1; y0 = 0; y1 = 1; }
    if (p->xlim_set) { L->ax.lo = p->xlim[0]; L->ax.hi = p->xlim[1]; }
    else svg_auto_range(x0, x1, p->kind == PANEL_XY ? 0.05 : 0.0, &L->ax.lo,
                        &L->ax.hi);
    if (p->ylim_set) { L->ay.lo = p->ylim[0]; L->ay.hi = p->ylim[1]; }
    else svg_auto_range(y0, y1, 0.05, &L->ay.lo, &L->ay.hi);
}

/* Equal scales: widen the axis with room to spare around its centre. */
static void equal_aspect(layout_t *L)
{
    double ux = (L->ax.hi - L->ax.lo) / L->bw, uy = (L->ay.hi - L->ay.lo) / L->bh;
    double u = fmax(ux, uy);
    double cx = 0.5 * (L->ax.lo + L->ax.hi), cy = 0.5 * (L->ay.lo + L->ay.hi);
    L->ax.lo = cx - 0.5 * u * L->bw; L->ax.hi = cx + 0.5 * u * L->bw;
    L->ay.lo = cy - 0.5 * u * L->bh; L->ay.hi = cy + 0.5 * u * L->bh;
}

static double map_x(const layout_t *L, double x)
{
    return L->bx + (x - L->ax.lo) * (L->bw / (L->ax.hi - L->ax.lo));
}

static double map_y(const layout_t *L, double y)
{
    return L->by + L->bh - (y - L->ay.lo) * (L->bh / (L->ay.hi - L->ay.lo));
}

/* Liang-Barsky: clips the segment to [x0,x1]x[y0,y1]; 0 if outside. */
static int clip_segment(double *ax, double *ay, double *bx, double *by,
                        double x0, double x1, double y0, double y1)
{
    double dx = *bx - *ax, dy = *by - *ay;
    double t0 = 0.0, t1 = 1.0;
    double pq[4][2] = {{-dx, *ax - x0}, {dx, x1 - *ax},
                       {-dy, *ay - y0}, {dy, y1 - *ay}};
    for (int i = 0; i < 4; i++) {
        double pp = pq[i][0], q = pq[i][1];
        if (pp == 0.0) {
            if (q < 0.0) return 0;
        } else {
            double r = q / pp;
            if (pp < 0.0) { if (r > t1) return 0; if (r > t0) t0 = r; }
            else          { if (r < t0) return 0; if (r < t1) t1 = r; }
        }
    }
    /* Ends inside stay bit-exact: callers compare them to see a crossing. */
    double x0_in = *ax, y0_in = *ay;
    if (t0 > 0.0) { *ax = x0_in + t0 * dx; *ay = y0_in + t0 * dy; }
    if (t1 < 1.0) { *bx = x0_in + t1 * dx; *by = y0_in + t1 * dy; }
    return 1;
}

/* One series in data space -> pixel polylines in out (NaN breaks). */
static void series_to_pixels(const svg_panel_t *p, const layout_t *L,
                             const series_t *se, ptbuf_t *out)
{
    ptbuf_t dec = {0};
    src_t s = {se->x, se->y, 1, 1, 0};
    if (p->kind == PANEL_TIME) {
        double sc = L->bw / (L->ax.hi - L->ax.lo);
        columns_t c = {L->ax.lo, sc, -2, (long)L->bw + 2};
        decimate_columns(&dec, &s, se->n, &c);
    } else {
        for (size_t i = 0; i < se->n; i++) pt_push(&dec, se->x[i], se->y[i]);
    }
    /* Clip rectangle: the box plus half a pixel, in data units. */
    double mx = 0.5 * (L->ax.hi - L->ax.lo) / L->bw;
    double my = 0.5 * (L->ay.hi - L->ay.lo) / L->bh;
    double cx0 = L->ax.lo - mx, cx1 = L->ax.hi + mx;
    double cy0 = L->ay.lo - my, cy1 = L->ay.hi + my;
    int open = 0;              /* an output polyline is open */
    double lpx = 0, lpy = 0;   /* last pixel point written */
    double dot_x = -1e9, dot_y = -1e9;   /* last lone dot: no stacks of them */
    for (size_t i = 0; i < dec.n; i++) {
        if (isnan(dec.y[i])) { pt_break(out); open = 0; continue; }
        int first_of_run = (i == 0 || isnan(dec.y[i - 1]));
        int last_of_run = (i + 1 == dec.n || isnan(dec.y[i + 1]));
        if (first_of_run && last_of_run) {         /* isolated point: a dot */
            double x = dec.x[i], y = dec.y[i];
            double px = map_x(L, x), py = map_y(L, y);
            if (x >= cx0 && x <= cx1 && y >= cy0 && y <= cy1 &&
                (fabs(px - dot_x) >= 1.0 || fabs(py - dot_y) >= 1.0)) {
                pt_break(out);
                pt_push(out, px, py);
                pt_break(out);
                dot_x = px;
                dot_y = py;
            }
            open = 0;
            continue;
        }
        if (first_of_run) continue;                /* handled as a start */
        double ax = dec.x[i - 1], ay = dec.y[i - 1], bx = dec.x[i], by = dec.y[i];
        if (!clip_segment(&ax, &ay, &bx, &by, cx0, cx1, cy0, cy1)) {
            if (open) pt_break(out);
            open = 0;
            continue;
        }
        double pax = map_x(L, ax), pay = map_y(L, ay);
        double pbx = map_x(L, bx), pby = map_y(L, by);
        int entered = (ax != dec.x[i - 1] || ay != dec.y[i - 1]);
        if (!open || entered) {
            if (open) pt_break(out);
            pt_push(out, pax, pay);
            open = 1;
            lpx = pax; lpy = pay;
        }
        /* XY paths: skip sub-pixel steps, but keep the end of every line. */
        int exited = (bx != dec.x[i] || by != dec.y[i]);
        int keep = p->kind == PANEL_TIME || exited || last_of_run ||
                   fabs(pbx - lpx) + fabs(pby - lpy) >= 0.5;
        if (keep) {
            pt_push(out, pbx, pby);
            lpx = pbx; lpy = pby;
        }
        if (exited) { pt_break(out); open = 0; }
    }
    pt_break(out);
    if (dec.fail) out->fail = 1;
    pt_free(&dec);
}

/* Length of the lines inside the rectangle, pixels. */
static double covered_length(const layout_t *L, size_t n_series, double x0,
                             double y0, double w, double h)
{
    double len = 0.0;
    for (size_t s = 0; s < n_series; s++) {
        const ptbuf_t *b = &L->lines[s];
        for (size_t i = 1; i < b->n; i++) {
            if (isnan(b->y[i]) || isnan(b->y[i - 1])) continue;
            double ax = b->x[i - 1], ay = b->y[i - 1], bx = b->x[i], by = b->y[i];
            if (clip_segment(&ax, &ay, &bx, &by, x0, x0 + w, y0, y0 + h))
                len += hypot(bx - ax, by - ay) + 1.0;
        }
    }
    return len;
}

#define LEG_ROW_H 15.0
#define LEG_PAD 6.0
#define LEG_SAMPLE_W 24.0
#define LEG_INSET 6.0

static double legend_entry_w(const char *name)
{
    return LEG_SAMPLE_W + 6.0 + text_width(name, FS_LEGEND) + 10.0;
}

static void layout_legend(const svg_panel_t *p, layout_t *L)
{
    double maxw = 0.0;
    int n = 0;
    for (size_t s = 0; s < p->n_series; s++)
        if (p->series[s].name) {
            n++;
            maxw = fmax(maxw, text_width(p->series[s].name, FS_LEGEND));
        }
    L->leg_n = n;
    if (n == 0) return;
    L->leg_col_w = LEG_SAMPLE_W + 6.0 + maxw + 10.0;   /* = legend_entry_w */
    if (L->leg_wide) {   /* entries side by side: a short, wide legend */
        int cols_fit = (int)((L->bw - 2 * LEG_INSET - 2 * LEG_PAD + 10.0) /
                             L->leg_col_w);
        if (cols_fit < 1) cols_fit = 1;
        if (cols_fit > n) cols_fit = n;
        L->leg_rows = (n + cols_fit - 1) / cols_fit;
    } else {
        int rows_fit = (int)((L->bh - 2 * LEG_INSET - 2 * LEG_PAD) / LEG_ROW_H);
        if (rows_fit < 1) rows_fit = 1;
        int cols = (n + rows_fit - 1) / rows_fit;   /* balanced columns */
        L->leg_rows = (n + cols - 1) / cols;
    }
    L->leg_cols = (n + L->leg_rows - 1) / L->leg_rows;
    L->leg_w = 2 * LEG_PAD + L->leg_cols * L->leg_col_w - 10.0;
    if (L->leg_wide && L->leg_rows == 1) {   /* one row: each entry its width */
        L->leg_w = 2 * LEG_PAD - 10.0;
        for (size_t s = 0; s < p->n_series; s++)
            if (p->series[s].name)
                L->leg_w += legend_entry_w(p->series[s].name);
    }
    L->leg_h = 2 * LEG_PAD + L->leg_rows * LEG_ROW_H - 3.0;
    /* Candidates: top right, top left, bottom right, bottom left, top and
     * bottom centre; the least covered line length wins, ties in order. */
    double xl = L->bx + LEG_INSET, xr = L->bx + L->bw - LEG_INSET - L->leg_w;
    double xc = L->bx + 0.5 * (L->bw - L->leg_w);
    double yt = L->by + LEG_INSET, yb = L->by + L->bh - LEG_INSET - L->leg_h;
    double cand[6][2] = {{xr, yt}, {xl, yt}, {xr, yb}, {xl, yb}, {xc, yt}, {xc, yb}};
    double best = INFINITY;
    for (int c = 0; c < 6; c++) {
        double cost = covered_length(L, p->n_series, cand[c][0] - 2,
                                     cand[c][1] - 2, L->leg_w + 4, L->leg_h + 4);
        if (cost < best - 1e-9) {
            best = cost;
            L->leg_x = cand[c][0];
            L->leg_y = cand[c][1];
        }
    }
    L->leg_cost = best;
}

/* ---- writing --------------------------------------------------------------- */

/* Pixel coordinate with at most two decimals, trailing zeros dropped. */
static void put_px(FILE *f, double v)
{
    if (!isfinite(v)) v = 0.0;            /* cannot happen after clipping */
    if (v > 1e7) v = 1e7;
    if (v < -1e7) v = -1e7;
    long long c = llround(v * 100.0);
    if (c < 0) { fputc('-', f); c = -c; }
    long long ip = c / 100, fr = c % 100;
    if (fr == 0) fprintf(f, "%lld", ip);
    else if (fr % 10 == 0) fprintf(f, "%lld.%lld", ip, fr / 10);
    else fprintf(f, "%lld.%02lld", ip, fr);
}

/* XML text: escapes markup characters, drops control characters that XML 1.0
 * forbids and replaces bytes that are not UTF-8 with '?'. */
static void put_text(FILE *f, const char *s)
{
    const unsigned char *p = (const unsigned char *)s;
    while (p && *p) {
        unsigned c = *p;
        if (c == '&') { fputs("&amp;", f); p++; continue; }
        if (c == '<') { fputs("&lt;", f); p++; continue; }
        if (c == '>') { fputs("&gt;", f); p++; continue; }
        if (c == '"') { fputs("&quot;", f); p++; continue; }
        if (c == '\'') { fputs("&apos;", f); p++; continue; }
        if (c < 0x20) { if (c == '\t') fputc(' ', f); p++; continue; }
        if (c < 0x80) { fputc((int)c, f); p++; continue; }
        int len = c >= 0xF0 && c <= 0xF4 ? 4 : c >= 0xE0 ? 3 : c >= 0xC2 && c < 0xE0 ? 2 : 0;
        if (c >= 0xF5) len = 0;
        int ok = len > 0;
        for (int i = 1; ok && i < len; i++)
            if ((p[i] & 0xC0) != 0x80) ok = 0;
        if (ok && len == 3) {   /* no overlongs or surrogates */
            if ((c == 0xE0 && p[1] < 0xA0) || (c == 0xED && p[1] >= 0xA0)) ok = 0;
        }
        if (ok && len == 4) {
            if ((c == 0xF0 && p[1] < 0x90) || (c == 0xF4 && p[1] >= 0x90)) ok = 0;
        }
        if (!ok) { fputc('?', f); p++; continue; }
        fwrite(p, 1, (size_t)len, f);
        p += len;
    }
}

static void put_text_el(FILE *f, const char *cls, double x, double y,
                        const char *anchor, int size, const char *extra,
                        const char *text)
{
    fprintf(f, "<text class=\"%s\" x=\"", cls);
    put_px(f, x);
    fputs("\" y=\"", f);
    put_px(f, y);
    fprintf(f, "\" text-anchor=\"%s\" font-size=\"%d\"%s>", anchor, size,
            extra ? extra : "");
    put_text(f, text);
    fputs("</text>\n", f);
}

static void put_line(FILE *f, const char *cls, double x1, double y1, double x2,
                     double y2, const char *stroke)
{
    fprintf(f, "<line class=\"%s\" x1=\"", cls);
    put_px(f, x1); fputs("\" y1=\"", f); put_px(f, y1);
    fputs("\" x2=\"", f); put_px(f, x2); fputs("\" y2=\"", f); put_px(f, y2);
    fprintf(f, "\" stroke=\"%s\"/>\n", stroke);
}

static void put_polylines(FILE *f, const ptbuf_t *b, const series_t *se)
{
    const char *dash = se->dashed ? " stroke-dasharray=\"7 4\"" : "";
    double width = se->dashed ? 1.4 : 1.6;
    size_t i = 0;
    while (i < b->n) {
        if (isnan(b->y[i])) { i++; continue; }
        size_t j = i;
        while (j < b->n && !isnan(b->y[j])) j++;
        if (j - i == 1) {   /* a lone point between gaps: a dot */
            fputs("<circle class=\"series-dot\" cx=\"", f); put_px(f, b->x[i]);
            fputs("\" cy=\"", f); put_px(f, b->y[i]);
            fprintf(f, "\" r=\"2\" fill=\"%s\"/>\n", palette[se->colour]);
            i = j;
            continue;
        }
        fprintf(f, "<polyline class=\"series\" fill=\"none\" stroke=\"%s\" "
                   "stroke-width=\"%.1f\"%s stroke-linejoin=\"round\" "
                   "stroke-linecap=\"round\" points=\"",
                palette[se->colour], width, dash);
        for (size_t k = i; k < j; k++) {
            if (k > i) fputc((k - i) % 12 == 0 ? '\n' : ' ', f);
            put_px(f, b->x[k]); fputc(',', f); put_px(f, b->y[k]);
        }
        fputs("\"/>\n", f);
        i = j;
    }
}

/* Start dot and end square of a series, where they are inside the box. */
static void put_markers(FILE *f, const layout_t *L, const series_t *se)
{
    size_t first = se->n, last = se->n;
    for (size_t i = 0; i < se->n; i++)
        if (!isnan(se->y[i])) { if (first == se->n) first = i; last = i; }
    if (first == se->n) return;
    for (int k = 0; k < 2; k++) {
        size_t i = k ? last : first;
        double x = se->x[i], y = se->y[i];
        if (x < L->ax.lo || x > L->ax.hi || y < L->ay.lo || y > L->ay.hi) continue;
        double px = map_x(L, x), py = map_y(L, y);
        if (k == 0) {
            fputs("<circle class=\"marker-start\" cx=\"", f); put_px(f, px);
            fputs("\" cy=\"", f); put_px(f, py);
            fputs("\" r=\"3.5\"", f);
        } else {
            fputs("<rect class=\"marker-end\" x=\"", f); put_px(f, px - 3.5);
            fputs("\" y=\"", f); put_px(f, py - 3.5);
            fputs("\" width=\"7\" height=\"7\"", f);
        }
        fprintf(f, " fill=\"%s\" stroke=\"#ffffff\" stroke-width=\"1\"/>\n",
                palette[se->colour]);
    }
}

static void write_panel(FILE *f, const svg_panel_t *p, const layout_t *L,
                        double cell_x, double cell_y, double cell_w)
{
    double bx = L->bx, by = L->by, bw = L->bw, bh = L->bh;
    fputs("<g class=\"panel\">\n", f);
    fputs("<rect class=\"plot-box\" x=\"", f);
    put_px(f, bx); fputs("\" y=\"", f); put_px(f, by);
    fputs("\" width=\"", f); put_px(f, bw); fputs("\" height=\"", f);
    put_px(f, bh); fputs("\" fill=\"#ffffff\"/>\n", f);

    /* Grid; the zero line a little darker. */
    fputs("<g stroke-width=\"1\" shape-rendering=\"crispEdges\">\n", f);
    for (int i = 0; i < L->ax.n; i++) {
        double x = map_x(L, L->ax.ticks[i]);
        put_line(f, "grid-x", x, by, x, by + bh,
                 L->ax.ticks[i] == 0.0 ? "#b0b0b0" : "#e4e4e4");
    }
    for (int i = 0; i < L->ay.n; i++) {
        double y = map_y(L, L->ay.ticks[i]);
        put_line(f, "grid-y", bx, y, bx + bw, y,
                 L->ay.ticks[i] == 0.0 ? "#b0b0b0" : "#e4e4e4");
    }
    fputs("</g>\n", f);

    /* Dashed lines (setpoints, references) first, so the measured lines
     * they coincide with stay visible on top. */
    for (int pass = 0; pass < 2; pass++)
        for (size_t s = 0; s < p->n_series; s++) {
            if (p->series[s].dashed != (pass == 0)) continue;
            put_polylines(f, &L->lines[s], &p->series[s]);
            if (p->series[s].markers) put_markers(f, L, &p->series[s]);
        }

    if (!L->has_data)
        put_text_el(f, "no-data", bx + bw / 2, by + bh / 2 + 4, "middle",
                    FS_LABEL, " fill=\"#888888\"", "no data");

    /* Frame and tick marks. */
    fputs("<rect class=\"frame\" x=\"", f);
    put_px(f, bx); fputs("\" y=\"", f); put_px(f, by);
    fputs("\" width=\"", f); put_px(f, bw); fputs("\" height=\"", f);
    put_px(f, bh);
    fputs("\" fill=\"none\" stroke=\"#404040\" stroke-width=\"1\" "
          "shape-rendering=\"crispEdges\"/>\n", f);
    fputs("<path class=\"tick-marks\" stroke=\"#404040\" stroke-width=\"1\" "
          "shape-rendering=\"crispEdges\" d=\"", f);
    for (int i = 0; i < L->ax.n; i++) {
        fputc('M', f); put_px(f, map_x(L, L->ax.ticks[i])); fputc(' ', f);
        put_px(f, by + bh); fprintf(f, "v%d", TICK_LEN);
    }
    for (int i = 0; i < L->ay.n; i++) {
        fputc('M', f); put_px(f, bx); fputc(' ', f);
        put_px(f, map_y(L, L->ay.ticks[i])); fprintf(f, "h-%d", TICK_LEN);
    }
    fputs("\"/>\n", f);

    /* Tick labels: x centred below, y right-aligned left of the box. */
    fputs("<g fill=\"#202020\">\n", f);
    for (int i = 0; i < L->ax.n; i++)
        put_text_el(f, "tick-x", map_x(L, L->ax.ticks[i]),
                    by + bh + TICK_LEN + FS_TICK + 1, "middle", FS_TICK, NULL,
                    L->ax.labels[i]);
    for (int i = 0; i < L->ay.n; i++)
        put_text_el(f, "tick-y", bx - TICK_LEN - 3,
                    map_y(L, L->ay.ticks[i]) + 0.36 * FS_TICK, "end", FS_TICK,
                    NULL, L->ay.labels[i]);

    /* Title over the box, labels with their units. */
    if (p->title)
        put_text_el(f, "title", bx + bw / 2, cell_y + MARGIN_TOP - 10, "middle",
                    FS_TITLE, " font-weight=\"bold\"", p->title);
    if (p->xlabel)
        put_text_el(f, "xlabel", bx + bw / 2, by + bh + MARGIN_BOTTOM - 12,
                    "middle", FS_LABEL, NULL, p->xlabel);
    if (p->ylabel) {
        double lx = cell_x + YLABEL_W - 4, ly = by + bh / 2;
        char rot[96];
        snprintf(rot, sizeof rot, " transform=\"rotate(-90 %.2f %.2f)\"", lx, ly);
        put_text_el(f, "ylabel", lx, ly, "middle", FS_LABEL, rot, p->ylabel);
    }
    fputs("</g>\n", f);
    (void)cell_w;

    /* Legend. */
    if (L->leg_n > 0) {
        fputs("<g class=\"legend\">\n<rect x=\"", f);
        put_px(f, L->leg_x); fputs("\" y=\"", f); put_px(f, L->leg_y);
        fputs("\" width=\"", f); put_px(f, L->leg_w);
        fputs("\" height=\"", f); put_px(f, L->leg_h);
        fputs("\" rx=\"3\" fill=\"#ffffff\" fill-opacity=\"0.88\" "
              "stroke=\"#c0c0c0\" stroke-width=\"1\"/>\n", f);
        int k = 0;
        double x_run = L->leg_x + LEG_PAD;   /* one-row legends: packed */
        for (size_t s = 0; s < p->n_series; s++) {
            const series_t *se = &p->series[s];
            if (!se->name) continue;
            int col = k / L->leg_rows, row = k % L->leg_rows;
            k++;
            double x = L->leg_x + LEG_PAD + col * L->leg_col_w;
            if (L->leg_wide && L->leg_rows == 1) {
                x = x_run;
                x_run += legend_entry_w(se->name);
            }
            double y = L->leg_y + LEG_PAD + row * LEG_ROW_H + 0.5 * LEG_ROW_H - 1.5;
            fputs("<line x1=\"", f); put_px(f, x); fputs("\" y1=\"", f);
            put_px(f, y); fputs("\" x2=\"", f); put_px(f, x + LEG_SAMPLE_W);
            fputs("\" y2=\"", f); put_px(f, y);
            fprintf(f, "\" stroke=\"%s\" stroke-width=\"%.1f\"%s/>\n",
                    palette[se->colour], se->dashed ? 1.4 : 1.6,
                    se->dashed ? " stroke-dasharray=\"7 4\"" : "");
            put_text_el(f, "legend-text", x + LEG_SAMPLE_W + 6,
                        y + 0.36 * FS_LEGEND, "start", FS_LEGEND, NULL, se->name);
        }
        fputs("</g>\n", f);
    }
    fputs("</g>\n", f);
}


static void free_lines(layout_t *L, size_t n_series)
{
    if (!L->lines) return;
    for (size_t s = 0; s < n_series; s++) pt_free(&L->lines[s]);
    free(L->lines);
    L->lines = NULL;
}

/* Computes every panel's layout; -1 on no memory. Up to three passes: a
 * legend that would cover lines asks for headroom above the data, and new y
 * tick labels may need a wider left margin for their column. */
static int layout_figure(const svg_figure_t *fig, layout_t *Ls, double top)
{
    int np = fig->cols * fig->rows;
    double cw = fig->cell_w, ch = fig->cell_h;
    double box_h = ch - MARGIN_TOP - MARGIN_BOTTOM;
    int ymin_n = box_h < 150 ? 3 : 4, ymax_n = box_h < 150 ? 6 : 8;
    double col_label_w[16] = {0};

    for (int pass = 0; pass < 3; pass++) {
        int again = 0;
        /* y ticks first: their widest label sets the column's left margin. */
        for (int i = 0; i < np; i++) {
            const svg_panel_t *p = &fig->panels[i];
            layout_t *L = &Ls[i];
            if (p->kind == PANEL_UNUSED) continue;
            free_lines(L, p->n_series);
            layout_axes(p, L);
            if (L->headroom > 0.0)
                L->ay.hi = L->ay.lo + (L->ay.hi - L->ay.lo) / (1.0 - L->headroom);
            if (p->equal_aspect) {   /* a rough box before the margins */
                L->bw = cw - YLABEL_W - 40 - MARGIN_RIGHT;
                L->bh = box_h;
                equal_aspect(L);
            }
            axis_ticks(&L->ay, ymin_n, ymax_n, !p->equal_aspect);
            double w = axis_label_width(&L->ay);
            int c = i % fig->cols;
            if (w > col_label_w[c] + 0.5) {
                col_label_w[c] = w;
                if (pass > 0) again = 1;
            }
        }
        for (int i = 0; i < np; i++) {
            const svg_panel_t *p = &fig->panels[i];
            layout_t *L = &Ls[i];
            if (p->kind == PANEL_UNUSED) continue;
            int c = i % fig->cols, r = i / fig->cols;
            double left = YLABEL_W + col_label_w[c] + TICK_LEN + 8;
            L->bx = floor(c * cw + left);
            L->by = floor(top + r * ch + MARGIN_TOP);
            L->bw = floor(cw - left - MARGIN_RIGHT);
            L->bh = floor(box_h);
            if (p->equal_aspect) {
                layout_axes(p, L);
                equal_aspect(L);
                axis_ticks(&L->ay, 3, 9, 0);
            }
            /* x ticks: fewer when the labels would run into each other. */
            static const int xr[3][2] = {{4, 8}, {3, 6}, {2, 4}};
            static const int xr_eq[3][2] = {{3, 9}, {2, 6}, {2, 4}};
            axis_t saved = L->ax;
            for (int k = 0; k < 3; k++) {
                L->ax = saved;
                if (p->equal_aspect) axis_ticks(&L->ax, xr_eq[k][0], xr_eq[k][1], 0);
                else axis_ticks(&L->ax, xr[k][0], xr[k][1], 1);
                double spacing = L->ax.step * L->bw / (L->ax.hi - L->ax.lo);
                if (axis_label_width(&L->ax) + 10 <= spacing) break;
            }
            L->lines = calloc(p->n_series ? p->n_series : 1, sizeof *L->lines);
            if (!L->lines) return -1;
            for (size_t s = 0; s < p->n_series; s++) {
                series_to_pixels(p, L, &p->series[s], &L->lines[s]);
                if (L->lines[s].fail) return -1;
            }
            layout_legend(p, L);
            /* Headroom: the legend would hide lines, so lift the data below
             * it (automatic y range only, once per panel). */
            if (L->leg_n > 0 && L->leg_cost > 12.0 && L->headroom == 0.0 &&
                !p->ylim_set && !p->equal_aspect) {
                L->leg_wide = 1;
                layout_legend(p, L);
                double frac = (L->leg_h + 2 * LEG_INSET + 2) / L->bh;
                if (frac < 0.4) {
                    L->headroom = frac;
                    again = 1;
                } else {
                    L->leg_wide = 0;
                    layout_legend(p, L);
                }
            }
        }
        if (!again) break;
    }
    return 0;
}

static void free_layouts(layout_t *Ls, const svg_figure_t *fig)
{
    if (!Ls) return;
    for (int i = 0; i < fig->cols * fig->rows; i++)
        free_lines(&Ls[i], fig->panels[i].n_series);
    free(Ls);
}

int svg_figure_write(const svg_figure_t *fig, const char *path)
{
    if (!fig || !path) { errno = EINVAL; return -1; }
    int np = fig->cols * fig->rows;
    layout_t *Ls = calloc((size_t)np, sizeof *Ls);
    if (!Ls) { errno = ENOMEM; return -1; }
    double top = fig->title ? FIG_TITLE_H : 4;
    if (layout_figure(fig, Ls, top) != 0) {
        free_layouts(Ls, fig);
        errno = ENOMEM;
        return -1;
    }
    FILE *f = fopen(path, "w");
    if (!f) {
        int e = errno;
        free_layouts(Ls, fig);
        errno = e;
        return -1;
    }
    double W = fig->cols * (double)fig->cell_w;
    double H = top + fig->rows * (double)fig->cell_h;
    fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
               "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" "
               "height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\" font-family=\"%s\">\n",
            W, H, W, H, FONT_FAMILY);
    if (fig->title) {
        fputs("<title>", f);
        put_text(f, fig->title);
        fputs("</title>\n", f);
    }
    fprintf(f, "<rect class=\"background\" x=\"0\" y=\"0\" width=\"%.0f\" "
               "height=\"%.0f\" fill=\"#ffffff\"/>\n", W, H);
    if (fig->title)
        put_text_el(f, "figure-title", W / 2, 23, "middle", FS_FIG_TITLE,
                    " font-weight=\"bold\"", fig->title);
    for (int i = 0; i < np; i++) {
        const svg_panel_t *p = &fig->panels[i];
        if (p->kind == PANEL_UNUSED) continue;
        write_panel(f, p, &Ls[i], (i % fig->cols) * (double)fig->cell_w,
                    top + (i / fig->cols) * (double)fig->cell_h, fig->cell_w);
    }
    fputs("</svg>\n", f);
    free_layouts(Ls, fig);
    int bad = ferror(f);
    int e = errno;
    if (fclose(f) != 0 && !bad) { bad = 1; e = errno; }
    if (bad) {
        errno = e ? e : EIO;
        return -1;
    }
    return 0;
}
