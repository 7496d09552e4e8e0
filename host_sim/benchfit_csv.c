/* host_sim/benchfit_csv.c - the text (CSV) bench-log reader of benchfit_read.h:
 * header recognition (names and units), the known layouts, and the rows. */
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/benchfit_read.h"

#define G0 9.80665
#define PI 3.14159265358979323846
#define MAX_COLS 256
#define CELL_MAX 128

typedef enum {
    Q_NONE = 0, Q_TIME, Q_DUTY, Q_PULSE, Q_PWM, Q_RPM, Q_ERPM, Q_THRUST, Q_TORQUE, Q_VOLT,
    Q_CURRENT, Q_COUNT
} qty_t;

static const char *const QTY_NAME[Q_COUNT] = {"-",      "time",   "duty",    "pulse",
                                              "pwm",    "rpm",    "erpm",    "thrust",
                                              "torque", "voltage", "current"};

typedef struct {
    qty_t q;
    int motor;          /* 0-based motor of a speed column */
    int prio;           /* preference among several voltage columns */
    double scale;       /* SI value = raw * scale (pulse: microseconds; erpm: before / pole pairs) */
    char header[CELL_MAX];
} col_t;

typedef struct {
    const char *name;
    bf_err_t *err;
} ctx_t;

static int fail(ctx_t *c, long line, const char *fmt, ...)
{
    char m[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m, sizeof m, fmt, ap);
    va_end(ap);
    if (line > 0) snprintf(c->err->msg, sizeof c->err->msg, "%s:%ld: %s", c->name, line, m);
    else snprintf(c->err->msg, sizeof c->err->msg, "%s: %s", c->name, m);
    return -1;
}

static void note(bf_data_t *d, const char *fmt, ...)
{
    size_t used = strlen(d->notes);
    if (used + 4 >= sizeof d->notes) return;
    if (used) { strcat(d->notes, "; "); used += 2; }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(d->notes + used, sizeof d->notes - used, fmt, ap);
    va_end(ap);
}

/* ---- cells ---- */

/* Split one line (no newline) into cells, unquoting "..." ("" is a quote). The
 * cells point into store (cap bytes). Returns the number of cells or -1. */
static int split(const char *line, size_t len, char sep, char **cells, int max_cells, char *store,
                 size_t cap)
{
    int n = 0;
    size_t i = 0, o = 0;
    for (;;) {
        if (n >= max_cells || o >= cap) return -1;
        cells[n++] = store + o;
        while (i < len && line[i] == ' ') i++;
        if (i < len && line[i] == '"') {
            i++;
            for (;;) {
                if (i >= len) return -1; /* unterminated quote */
                if (line[i] == '"') {
                    if (i + 1 < len && line[i + 1] == '"') { i += 2; if (o + 1 >= cap) return -1; store[o++] = '"'; continue; }
                    i++;
                    break;
                }
                if (o + 1 >= cap) return -1;
                store[o++] = line[i++];
            }
            while (i < len && line[i] != sep) i++; /* text after the closing quote is dropped */
        } else {
            while (i < len && line[i] != sep) {
                if (o + 1 >= cap) return -1;
                store[o++] = line[i++];
            }
        }
        while (o > 0 && store[o - 1] == ' ' && cells[n - 1] != store + o) o--; /* trim right */
        store[o++] = '\0';
        if (i >= len) break;
        i++; /* the separator */
    }
    return n;
}

/* separator of the header: the most frequent of , ; tab outside quotes */
static char sniff_sep(const char *line, size_t len)
{
    int n_comma = 0, n_semi = 0, n_tab = 0, quoted = 0;
    for (size_t i = 0; i < len; i++) {
        if (line[i] == '"') quoted = !quoted;
        else if (!quoted && line[i] == ',') n_comma++;
        else if (!quoted && line[i] == ';') n_semi++;
        else if (!quoted && line[i] == '\t') n_tab++;
    }
    if (n_semi > n_comma && n_semi >= n_tab) return ';';
    if (n_tab > n_comma && n_tab > n_semi) return '\t';
    return ',';
}

/* ---- header names and units ---- */

/* lower-case ASCII, micro sign / Greek mu -> u, middle dots -> '.', trimmed */
static void normalise(const char *in, char *out, size_t cap)
{
    size_t o = 0;
    const unsigned char *s = (const unsigned char *)in;
    while (*s == ' ' || *s == '\t') s++;
    for (; *s && o + 1 < cap; s++) {
        if (s[0] == 0xC2 && s[1] == 0xB5) { out[o++] = 'u'; s++; }          /* µ U+00B5 */
        else if (s[0] == 0xCE && s[1] == 0xBC) { out[o++] = 'u'; s++; }     /* μ U+03BC */
        else if (s[0] == 0xC2 && s[1] == 0xB7) { out[o++] = '.'; s++; }     /* · U+00B7 */
        else if (s[0] == 0xE2 && s[1] == 0x8B && s[2] == 0x85) { out[o++] = '.'; s += 2; } /* ⋅ */
        else if (s[0] == 0xE2 && s[1] == 0x80 && s[2] == 0xA2) { out[o++] = '.'; s += 2; } /* • */
        else out[o++] = (char)tolower(*s);
    }
    while (o > 0 && (out[o - 1] == ' ' || out[o - 1] == '\t')) o--;
    out[o] = '\0';
}

static int in_list(const char *s, const char *const *list)
{
    for (int i = 0; list[i]; i++)
        if (strcmp(s, list[i]) == 0) return 1;
    return 0;
}

static const char *const N_TIME[] = {"time", "t", "elapsed", "elapsed time", "timestamp", NULL};
static const char *const N_DUTY[] = {"duty", "throttle", "alpha", "duty cycle", NULL};
static const char *const N_PULSE[] = {"esc signal", "pulse", "esc", "esc pulse", "pulse width", NULL};
static const char *const N_RPM[] = {"rpm",   "motor optical speed", "optical speed", "motor speed",
                                    "speed", "rotor speed",         "phi",           "omega",
                                    "mechanical speed", NULL};
static const char *const N_ERPM[] = {"erpm", "motor electrical speed", "electrical speed", NULL};
static const char *const N_THRUST[] = {"thrust", "weight", "force", "lift", "load", NULL};
static const char *const N_TORQUE[] = {"torque", NULL};
static const char *const N_VOLT[] = {"voltage", "vbat", "vcc", "v", "battery voltage",
                                     "supply voltage", "ubat", NULL};
static const char *const N_CURRENT[] = {"current", "i", "ibat", "battery current",
                                        "supply current", NULL};

/* split "name (unit)", "name[unit]" or a snake suffix into name and unit */
static void split_unit(const char *h, char *name, char *unit, size_t cap)
{
    size_t len = strlen(h);
    unit[0] = '\0';
    snprintf(name, cap, "%s", h);
    if (len >= 2 && (h[len - 1] == ')' || h[len - 1] == ']')) {
        char open = h[len - 1] == ')' ? '(' : '[';
        const char *o = strrchr(h, open);
        if (o) {
            size_t nlen = (size_t)(o - h);
            snprintf(unit, cap, "%.*s", (int)(len - nlen - 2), o + 1);
            snprintf(name, cap, "%.*s", (int)nlen, h);
        }
    } else {
        static const char *const suffix[][2] = {
            {"_rad_s", "rad/s"}, {"_rpm", "rpm"}, {"_hz", "hz"}, {"_us", "us"}, {"_ms", "ms"},
            {"_s", "s"},         {"_mv", "mv"},   {"_v", "v"},   {"_ma", "ma"}, {"_a", "a"},
            {"_nm", "nm"},       {"_n", "n"},     {"_gf", "gf"}, {"_kgf", "kgf"}, {"_pct", "%"}};
        for (size_t k = 0; k < sizeof suffix / sizeof suffix[0]; k++) {
            size_t sl = strlen(suffix[k][0]);
            if (len > sl && strcmp(h + len - sl, suffix[k][0]) == 0) {
                snprintf(name, cap, "%.*s", (int)(len - sl), h);
                snprintf(unit, cap, "%s", suffix[k][1]);
                break;
            }
        }
    }
    /* trim the name and the unit */
    for (char *s = name; s; s = (s == name ? unit : NULL)) {
        size_t n = strlen(s);
        while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '_')) s[--n] = '\0';
        size_t lead = strspn(s, " ");
        if (lead) memmove(s, s + lead, strlen(s + lead) + 1);
    }
}

/* unit with separators removed: "n.m" "n*m" "n-m" "n m" -> "nm" */
static void squeeze(const char *u, char *out, size_t cap)
{
    size_t o = 0;
    for (; *u && o + 1 < cap; u++)
        if (*u != '.' && *u != '*' && *u != '-' && *u != ' ' && *u != '_') out[o++] = *u;
    out[o] = '\0';
}

typedef struct {
    const char *unit;
    double scale;
} unit_t;

static int find_unit(const unit_t *tab, const char *u, double *scale)
{
    for (int i = 0; tab[i].unit; i++)
        if (strcmp(tab[i].unit, u) == 0) { *scale = tab[i].scale; return 0; }
    return -1;
}

static const unit_t U_TIME[] = {{"s", 1}, {"sec", 1}, {"ms", 1e-3}, {"us", 1e-6}, {NULL, 0}};
static const unit_t U_DUTY[] = {{"", 1}, {"1", 1}, {"-", 1}, {"%", 0.01}, {NULL, 0}};
static const unit_t U_PULSE[] = {{"us", 1}, {"ms", 1000}, {NULL, 0}};
static const unit_t U_PWM[] = {{"", 1}, {"counts", 1}, {"raw", 1}, {NULL, 0}};
static const unit_t U_SPEED[] = {{"rpm", 2 * PI / 60},  {"rev/min", 2 * PI / 60}, {"1/min", 2 * PI / 60},
                                 {"krpm", 2000 * PI / 60}, {"rad/s", 1},          {"hz", 2 * PI},
                                 {"rev/s", 2 * PI},     {"rps", 2 * PI},          {NULL, 0}};
static const unit_t U_THRUST[] = {{"n", 1},     {"mn", 1e-3},          {"gf", G0 * 1e-3},
                                  {"g", G0 * 1e-3}, {"kgf", G0},       {"kg", G0},
                                  {"lbf", 4.4482216152605}, {"lb", 4.4482216152605},
                                  {"ozf", 0.27801385095378125}, {"oz", 0.27801385095378125}, {NULL, 0}};
static const unit_t U_TORQUE[] = {{"nm", 1},           {"mnm", 1e-3},         {"ncm", 0.01},
                                  {"kgfm", G0},        {"kgfcm", G0 * 0.01},  {"gfcm", G0 * 1e-5},
                                  {"lbfin", 0.1129848290276167}, {"lbfft", 1.3558179483314004},
                                  {"ozfin", 0.007061551814}, {NULL, 0}};
static const unit_t U_VOLT[] = {{"v", 1}, {"mv", 1e-3}, {NULL, 0}};
static const unit_t U_CURRENT[] = {{"a", 1}, {"ma", 1e-3}, {NULL, 0}};

/* quantity of a normalised name (with its unit, since "pwm (us)" is a pulse) */
static qty_t name_qty(const char *name, const char *unit)
{
    if (in_list(name, N_TIME)) return Q_TIME;
    if (in_list(name, N_DUTY)) return Q_DUTY;
    if (in_list(name, N_PULSE)) return Q_PULSE;
    if (strcmp(name, "pwm") == 0) return (strcmp(unit, "us") == 0 || strcmp(unit, "ms") == 0) ? Q_PULSE : Q_PWM;
    if (in_list(name, N_ERPM)) return Q_ERPM;
    if (in_list(name, N_RPM)) return Q_RPM;
    if (in_list(name, N_THRUST)) return Q_THRUST;
    if (in_list(name, N_TORQUE)) return Q_TORQUE;
    if (in_list(name, N_VOLT)) return Q_VOLT;
    if (in_list(name, N_CURRENT)) return Q_CURRENT;
    return Q_NONE;
}

static qty_t qty_by_word(const char *w)
{
    for (int q = 1; q < Q_COUNT; q++)
        if (strcmp(w, QTY_NAME[q]) == 0) return (qty_t)q;
    if (strcmp(w, "rads") == 0 || strcmp(w, "speed") == 0) return Q_RPM;
    return Q_NONE;
}

/* Give column c quantity q with the unit of its header; -1 with a message. */
static int assign(ctx_t *cx, col_t *c, qty_t q, const char *name, const char *unit_raw)
{
    char unit[CELL_MAX];
    squeeze(unit_raw, unit, sizeof unit);
    int ok = 0;
    const char *expect = "";
    c->q = q;
    c->scale = 1;
    switch (q) {
    case Q_TIME:
        ok = find_unit(U_TIME, unit[0] ? unit : "s", &c->scale) == 0;
        expect = "s, ms, us";
        break;
    case Q_DUTY:
        ok = find_unit(U_DUTY, unit, &c->scale) == 0;
        expect = "none (0..1) or %";
        break;
    case Q_PULSE:
        ok = find_unit(U_PULSE, unit[0] ? unit : "us", &c->scale) == 0;
        expect = "us (µs), ms";
        break;
    case Q_PWM:
        ok = find_unit(U_PWM, unit, &c->scale) == 0;
        expect = "none (raw counts, with --pwm-full) or us";
        break;
    case Q_RPM: {
        const char *u = unit;
        if (!u[0]) {
            if (strcmp(name, "rpm") == 0) u = "rpm";
            else if (strcmp(name, "phi") == 0 || strcmp(name, "omega") == 0) u = "rad/s";
        }
        ok = find_unit(U_SPEED, u, &c->scale) == 0;
        expect = "rpm, rad/s, Hz";
        break;
    }
    case Q_ERPM:
        ok = find_unit(U_SPEED, unit[0] && strcmp(unit, "erpm") != 0 ? unit : "rpm", &c->scale) == 0;
        expect = "rpm, Hz";
        break;
    case Q_THRUST:
        if (!unit[0] && (strcmp(name, "weight") == 0 || strcmp(name, "load") == 0)) {
            ok = 0;
        } else {
            ok = find_unit(U_THRUST, unit[0] ? unit : "n", &c->scale) == 0;
        }
        expect = "N, mN, gf, kgf, lbf, ozf";
        break;
    case Q_TORQUE:
        ok = find_unit(U_TORQUE, unit[0] ? unit : "nm", &c->scale) == 0;
        expect = "N·m, mN·m, N·cm, kgf·m, kgf·cm, gf·cm, lbf·in, lbf·ft, ozf·in";
        break;
    case Q_VOLT:
        ok = find_unit(U_VOLT, unit[0] ? unit : "v", &c->scale) == 0;
        c->prio = (strcmp(name, "vbat") == 0 || strcmp(name, "battery voltage") == 0) ? 3
                  : strcmp(name, "vcc") == 0 ? 2 : strcmp(name, "v") == 0 ? 0 : 1;
        expect = "V, mV";
        break;
    case Q_CURRENT:
        ok = find_unit(U_CURRENT, unit[0] ? unit : "a", &c->scale) == 0;
        expect = "A, mA";
        break;
    default:
        return 0;
    }
    if (!ok) {
        c->q = Q_NONE;
        if (!unit_raw[0])
            return fail(cx, 0, "column '%s': %s needs a unit in its header (expected %s)",
                        c->header, QTY_NAME[q], expect);
        return fail(cx, 0, "column '%s': unknown unit '%s' for %s (expected %s)", c->header,
                    unit_raw, QTY_NAME[q], expect);
    }
    return 0;
}

/* classify one header cell */
static int classify(ctx_t *cx, col_t *c, const char *cell)
{
    char norm[CELL_MAX], name[CELL_MAX], unit[CELL_MAX];
    memset(c, 0, sizeof *c);
    snprintf(c->header, sizeof c->header, "%s", cell);
    normalise(cell, norm, sizeof norm);
    split_unit(norm, name, unit, sizeof name);
    /* per-motor index: trailing digits of the name ("rpm3", "erpm 2") */
    size_t n = strlen(name), k = n;
    while (k > 0 && isdigit((unsigned char)name[k - 1])) k--;
    int motor = 0;
    if (k < n && k > 0 && n - k <= 2) {
        motor = atoi(name + k) - 1;
        name[k] = '\0';
        while (k > 0 && (name[k - 1] == ' ' || name[k - 1] == '_')) name[--k] = '\0';
    }
    qty_t q = name_qty(name, unit);
    if (q == Q_NONE) return 0;
    if (motor != 0 && q != Q_RPM && q != Q_ERPM) return 0; /* "servo 1", "thrust2": not ours */
    if (motor < 0 || motor >= BF_MAX_MOTORS)
        return fail(cx, 0, "column '%s': motor number out of 1..%d", cell, BF_MAX_MOTORS);
    c->motor = motor;
    return assign(cx, c, q, name, unit);
}

/* ---- numbers ---- */

/* 1 and *v for a number, 0 for an empty/missing cell, -1 for anything else */
static int cell_number(const char *s, int decimal_comma, double *v)
{
    while (*s == ' ' || *s == '\t') s++;
    if (!*s) return 0;
    char lower[16];
    normalise(s, lower, sizeof lower);
    if (strcmp(lower, "nan") == 0 || strcmp(lower, "-") == 0 || strcmp(lower, "n/a") == 0 ||
        strcmp(lower, "na") == 0 || strcmp(lower, "null") == 0)
        return 0;
    char buf[CELL_MAX];
    size_t n = strlen(s);
    if (n >= sizeof buf) return -1;
    memcpy(buf, s, n + 1);
    if (decimal_comma && !strchr(buf, '.'))
        for (char *p = buf; *p; p++)
            if (*p == ',') *p = '.';
    /* strtod accepts hex floats, "inf" and "nan(...)": allow only a plain decimal */
    for (const char *p = buf; *p; p++)
        if (!(isdigit((unsigned char)*p) || *p == '.' || *p == '-' || *p == '+' || *p == 'e' ||
              *p == 'E' || *p == ' '))
            return -1;
    char *end;
    double x = strtod(buf, &end);
    while (*end == ' ') end++;
    if (end == buf || *end || !isfinite(x)) return -1;
    *v = x;
    return 1;
}

/* ---- the reader ---- */

static int push(bf_data_t *d, const bf_sample_t *s)
{
    if (d->n == d->cap) {
        size_t cap = d->cap ? 2 * d->cap : 1024;
        bf_sample_t *p = realloc(d->s, cap * sizeof *p);
        if (!p) return -1;
        d->s = p;
        d->cap = cap;
    }
    d->s[d->n++] = *s;
    return 0;
}

/* next line [*pos, end) without its newline (and \r); 0 at the end */
static int next_line(const char *buf, size_t len, size_t *pos, const char **line, size_t *llen)
{
    if (*pos >= len) return 0;
    const char *s = buf + *pos;
    const char *nl = memchr(s, '\n', len - *pos);
    size_t n = nl ? (size_t)(nl - s) : len - *pos;
    *pos += n + (nl ? 1 : 0);
    if (n > 0 && s[n - 1] == '\r') n--;
    *line = s;
    *llen = n;
    return 1;
}

static int blank(const char *s, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (s[i] != ' ' && s[i] != '\t') return 0;
    return 1;
}

/* "# key value" metadata of the anyrotor bench log */
static void meta_line(const char *s, size_t n, int *poles, double *vcc, int *is_bench_log)
{
    char b[160];
    snprintf(b, sizeof b, "%.*s", (int)(n < 159 ? n : 159), s);
    char *p = b + 1;
    while (*p == ' ') p++;
    if (strncmp(p, "anyrotor bench log", 18) == 0) *is_bench_log = 1;
    int iv;
    double dv;
    if (sscanf(p, "poles %d", &iv) == 1) *poles = iv;
    if (sscanf(p, "vcc %lf", &dv) == 1 && isfinite(dv)) *vcc = dv;
}

int bf_read_csv(const char *buf, size_t len, const char *name, const bf_read_opts_t *o, bf_data_t *d,
                bf_err_t *err)
{
    ctx_t cx = {name, err};
    size_t pos = 0;
    if (len >= 3 && (unsigned char)buf[0] == 0xEF && (unsigned char)buf[1] == 0xBB &&
        (unsigned char)buf[2] == 0xBF)
        pos = 3;
    if (len >= 2 && (((unsigned char)buf[0] == 0xFF && (unsigned char)buf[1] == 0xFE) ||
                     ((unsigned char)buf[0] == 0xFE && (unsigned char)buf[1] == 0xFF)))
        return fail(&cx, 0, "UTF-16 text: save the log as UTF-8");
    /* text check: control bytes other than tab, CR, LF mean this is not a CSV */
    long ln = 1;
    for (size_t i = pos; i < len; i++) {
        unsigned char ch = (unsigned char)buf[i];
        if (ch == '\n') ln++;
        else if ((ch < 0x20 && ch != '\t' && ch != '\r') || ch == 0x7F)
            return fail(&cx, ln, "not a text log (byte 0x%02x); expected a CSV bench log", ch);
    }

    const char *line;
    size_t llen;
    long lineno = 0;
    int poles_meta = 0, bench_log = 0;
    double vcc_meta = 0;
    /* comments and blank lines before the header */
    for (;;) {
        if (!next_line(buf, len, &pos, &line, &llen))
            return fail(&cx, 0, lineno ? "no header line (only comments)" : "empty file");
        lineno++;
        if (blank(line, llen)) continue;
        if (line[0] == '#') {
            meta_line(line, llen, &poles_meta, &vcc_meta, &bench_log);
            continue;
        }
        break;
    }
    long header_line = lineno;
    char sep = sniff_sep(line, llen);
    int decimal_comma = sep != ',';
    char *cells[MAX_COLS];
    size_t store_cap = llen + MAX_COLS + 2;
    char *store = malloc(store_cap > 4096 ? store_cap : 4096);
    col_t *cols = calloc(MAX_COLS, sizeof *cols);
    if (!store || !cols) {
        free(store);
        free(cols);
        return fail(&cx, 0, "out of memory");
    }
    int rc = -1;
    int n_cols = split(line, llen, sep, cells, MAX_COLS, store, store_cap > 4096 ? store_cap : 4096);
    if (n_cols < 0) {
        fail(&cx, header_line, "cannot split the header (unterminated quote or more than %d columns)",
             MAX_COLS);
        goto out;
    }
    for (int i = 0; i < n_cols; i++) {
        if (strlen(cells[i]) >= CELL_MAX) {
            fail(&cx, header_line, "header cell %d longer than %d characters", i + 1, CELL_MAX - 1);
            goto out;
        }
        if (classify(&cx, &cols[i], cells[i])) {
            /* a unit problem: say which line */
            char m[sizeof err->msg];
            snprintf(m, sizeof m, "%s", err->msg + strlen(name) + 2);
            fail(&cx, header_line, "%s", m);
            goto out;
        }
    }

    /* the Crazyflie stand layout: weight[g] of all motors, pwm 0..65535 */
    int is_cf = 0;
    {
        int has_w = 0, has_pwm = 0, has_vbat = 0, n_rpm = 0;
        for (int i = 0; i < n_cols; i++) {
            char nm[CELL_MAX];
            normalise(cells[i], nm, sizeof nm);
            has_w |= strcmp(nm, "weight[g]") == 0;
            has_pwm |= strcmp(nm, "pwm") == 0;
            has_vbat |= strcmp(nm, "vbat[v]") == 0;
            n_rpm += cols[i].q == Q_RPM;
        }
        is_cf = has_w && has_pwm && has_vbat && n_rpm == 4;
    }
    double pwm_full = o->pwm_full > 0 ? o->pwm_full : (is_cf ? 65535.0 : 0.0);

    /* --columns overrides: quantity=Header (the header as written, any case) */
    if (o->columns && *o->columns) {
        const char *s = o->columns;
        while (*s) {
            size_t n = strcspn(s, ",");
            char item[CELL_MAX + 32];
            snprintf(item, sizeof item, "%.*s", (int)(n < sizeof item - 1 ? n : sizeof item - 1), s);
            char *eq = strchr(item, '=');
            if (!eq) {
                fail(&cx, 0, "--columns: '%s' is not quantity=Header", item);
                goto out;
            }
            *eq = '\0';
            char qw[32];
            normalise(item, qw, sizeof qw);
            qty_t q = qty_by_word(qw);
            if (q == Q_NONE) {
                fail(&cx, 0, "--columns: unknown quantity '%s' (time duty pulse pwm rpm erpm "
                             "thrust torque voltage current)", item);
                goto out;
            }
            char want[CELL_MAX], nm[CELL_MAX];
            normalise(eq + 1, want, sizeof want);
            int found = -1;
            for (int i = 0; i < n_cols; i++) {
                normalise(cells[i], nm, sizeof nm);
                if (strcmp(nm, want) == 0) found = i;
            }
            if (found < 0) {
                fail(&cx, header_line, "--columns: no column '%s' in the header", eq + 1);
                goto out;
            }
            for (int i = 0; i < n_cols; i++)
                if (cols[i].q == q && (q != Q_RPM && q != Q_ERPM)) cols[i].q = Q_NONE;
            char cn[CELL_MAX], cname[CELL_MAX], cunit[CELL_MAX];
            normalise(cells[found], cn, sizeof cn);
            split_unit(cn, cname, cunit, sizeof cname);
            int motor = cols[found].motor;
            if (assign(&cx, &cols[found], q, cname, cunit)) {
                char m[sizeof err->msg];
                snprintf(m, sizeof m, "%s", err->msg + strlen(name) + 2);
                fail(&cx, header_line, "%s", m);
                goto out;
            }
            cols[found].motor = (q == Q_RPM || q == Q_ERPM) ? motor : 0;
            s += n;
            if (*s == ',') s++;
        }
    }

    /* one column per quantity (per motor for speeds); voltage by preference */
    int pick[Q_COUNT][BF_MAX_MOTORS];
    for (int q = 0; q < Q_COUNT; q++)
        for (int m = 0; m < BF_MAX_MOTORS; m++) pick[q][m] = -1;
    for (int i = 0; i < n_cols; i++) {
        qty_t q = cols[i].q;
        if (q == Q_NONE) continue;
        int m = cols[i].motor;
        int *slot = &pick[q][m];
        if (*slot >= 0) {
            if (q == Q_VOLT && cols[i].prio != cols[*slot].prio) {
                if (cols[i].prio > cols[*slot].prio) {
                    note(d, "voltage from '%s', not '%s'", cols[i].header, cols[*slot].header);
                    *slot = i;
                } else {
                    note(d, "voltage from '%s', not '%s'", cols[*slot].header, cols[i].header);
                }
                continue;
            }
            fail(&cx, header_line, "two columns for %s%s: '%s' and '%s' (choose one with "
                                   "--columns %s=HEADER)", QTY_NAME[q],
                 (q == Q_RPM || q == Q_ERPM) ? " of one motor" : "", cols[*slot].header,
                 cols[i].header, QTY_NAME[q]);
            goto out;
        }
        *slot = i;
    }
    /* speeds: motors 1..N without gaps, each by rpm or (with poles) erpm */
    int poles = o->poles > 0 ? o->poles : poles_meta;
    if (o->poles > 0 && poles_meta > 0 && o->poles != poles_meta)
        note(d, "--poles %d overrides the log's poles %d", o->poles, poles_meta);
    int n_motors = 0, erpm_ignored[BF_MAX_MOTORS];
    size_t speed_count[BF_MAX_MOTORS] = {0};
    for (int m = 0; m < BF_MAX_MOTORS; m++) erpm_ignored[m] = -1;
    for (int m = 0; m < BF_MAX_MOTORS; m++)
        if (pick[Q_RPM][m] >= 0 || pick[Q_ERPM][m] >= 0) n_motors = m + 1;
    if (n_motors == 0) {
        fail(&cx, header_line, "no column for rotor speed (looked for rpm, Motor Optical Speed "
                               "(RPM), erpm, Motor Electrical Speed (RPM), phi, omega, speed)");
        goto out;
    }
    for (int m = 0; m < n_motors; m++) {
        if (pick[Q_RPM][m] < 0 && pick[Q_ERPM][m] < 0) {
            fail(&cx, header_line, "speed columns must be numbered 1..N without gaps (motor %d missing)",
                 m + 1);
            goto out;
        }
        if (pick[Q_ERPM][m] >= 0) {
            if (poles <= 0 && pick[Q_RPM][m] < 0) {
                fail(&cx, header_line, "column '%s' is an electrical speed: give --poles N (magnet "
                                       "poles of the motor)", cols[pick[Q_ERPM][m]].header);
                goto out;
            }
            if (poles <= 0) {
                note(d, "'%s' ignored (electrical speed, no --poles)", cols[pick[Q_ERPM][m]].header);
                erpm_ignored[m] = pick[Q_ERPM][m];
                pick[Q_ERPM][m] = -1;
            } else if (poles % 2 != 0 || poles > 200) {
                fail(&cx, 0, "poles must be an even number of magnet poles in 2..200, not %d", poles);
                goto out;
            }
        }
    }
    int duty_col = pick[Q_DUTY][0] >= 0 ? pick[Q_DUTY][0] : pick[Q_PULSE][0] >= 0 ? pick[Q_PULSE][0] : pick[Q_PWM][0];
    qty_t duty_q = duty_col < 0 ? Q_NONE : cols[duty_col].q;
    if (duty_q == Q_PWM && !(pwm_full > 0)) {
        fail(&cx, header_line, "column '%s' has no unit: give --pwm-full N (duty = pwm / N) or "
                               "name it with its unit, e.g. 'pwm (us)'", cols[duty_col].header);
        goto out;
    }
    if (duty_col >= 0)
        for (qty_t q = Q_DUTY; q <= Q_PWM; q++)
            if (pick[q][0] >= 0 && pick[q][0] != duty_col)
                note(d, "'%s' ignored (duty from '%s')", cols[pick[q][0]].header, cols[duty_col].header);
    if (!(o->pwm_max_us > o->pwm_min_us)) {
        fail(&cx, 0, "pulse range %g..%g us is empty", o->pwm_min_us, o->pwm_max_us);
        goto out;
    }

    /* describe the mapping */
    snprintf(d->source, sizeof d->source, "%s", name);
    snprintf(d->layout, sizeof d->layout, "%s",
             bench_log ? "anyrotor bench log" : is_cf ? "crazyflie thrust stand"
             : (pick[Q_PULSE][0] >= 0 || pick[Q_ERPM][0] >= 0) ? "rcbenchmark/tyto export" : "named columns");
    d->n_motors = n_motors;
    d->poles = poles;
    {
        size_t used = 0;
        for (int q = 1; q < Q_COUNT; q++)
            for (int m = 0; m < BF_MAX_MOTORS; m++) {
                int i = pick[q][m];
                if (i < 0 || (q >= Q_DUTY && q <= Q_PWM && i != duty_col)) continue;
                int w = snprintf(d->columns + used, sizeof d->columns - used, "%s%s<-'%s'",
                                 used ? ", " : "", QTY_NAME[q], cols[i].header);
                if (w < 0 || (size_t)w >= sizeof d->columns - used) break;
                used += (size_t)w;
            }
    }
    int t_col = pick[Q_TIME][0], v_col = pick[Q_VOLT][0], i_col = pick[Q_CURRENT][0];
    int f_col = pick[Q_THRUST][0], q_col = pick[Q_TORQUE][0];
    d->has_time = t_col >= 0;
    d->has_duty = duty_col >= 0;
    d->has_vcc = v_col >= 0 || o->vcc_v > 0 || vcc_meta > 0;
    d->has_current = i_col >= 0;
    d->has_thrust = f_col >= 0;
    d->has_torque = q_col >= 0;
    double vcc_fixed = o->vcc_v > 0 ? o->vcc_v : vcc_meta;
    if (v_col < 0 && vcc_fixed > 0) note(d, "supply voltage fixed at %g V", vcc_fixed);

    /* rows */
    double t_prev = -INFINITY;
    long t_prev_line = 0;
    int neg_speed = 0;
    size_t row_cap = 0;
    char *row_store = NULL;
    while (next_line(buf, len, &pos, &line, &llen)) {
        lineno++;
        if (blank(line, llen) || line[0] == '#') continue;
        if (llen + MAX_COLS + 2 > row_cap) {
            free(row_store);
            row_cap = llen + MAX_COLS + 2;
            row_store = malloc(row_cap);
            if (!row_store) { fail(&cx, lineno, "out of memory"); goto out; }
        }
        int nc = split(line, llen, sep, cells, MAX_COLS, row_store, row_cap);
        if (nc < 0) {
            free(row_store);
            fail(&cx, lineno, "cannot split the row (unterminated quote or more than %d cells)", MAX_COLS);
            goto out;
        }
        bf_sample_t smp;
        smp.line = lineno;
        double *dst[5] = {&smp.t_s, &smp.vcc_v, &smp.current_a, &smp.thrust_n, &smp.torque_nm};
        int src[5] = {t_col, v_col, i_col, f_col, q_col};
        int any = 0;
        for (int k = 0; k < 5; k++) {
            *dst[k] = NAN;
            if (src[k] < 0 || src[k] >= nc) continue;
            double v;
            int r = cell_number(cells[src[k]], decimal_comma, &v);
            if (r < 0) {
                fail(&cx, lineno, "column '%s': '%.40s' is not a number", cols[src[k]].header, cells[src[k]]);
                free(row_store);
                goto out;
            }
            if (r > 0) { *dst[k] = v * cols[src[k]].scale; any = 1; }
        }
        if (isnan(smp.vcc_v) && vcc_fixed > 0) smp.vcc_v = vcc_fixed;
        smp.duty = NAN;
        if (duty_col >= 0 && duty_col < nc) {
            double v;
            int r = cell_number(cells[duty_col], decimal_comma, &v);
            if (r < 0) {
                fail(&cx, lineno, "column '%s': '%.40s' is not a number", cols[duty_col].header, cells[duty_col]);
                free(row_store);
                goto out;
            }
            if (r > 0) {
                double duty;
                if (duty_q == Q_PULSE)
                    duty = (v * cols[duty_col].scale - o->pwm_min_us) / (o->pwm_max_us - o->pwm_min_us);
                else if (duty_q == Q_PWM)
                    duty = v / pwm_full;
                else
                    duty = v * cols[duty_col].scale;
                if (duty_q != Q_PULSE && (duty < -1e-9 || duty > 1.0 + 1e-9)) {
                    fail(&cx, lineno, "column '%s': duty %g is outside 0..1%s", cols[duty_col].header, duty,
                         duty_q == Q_DUTY ? " (a percentage needs the unit: 'throttle (%)')" : " (check --pwm-full)");
                    free(row_store);
                    goto out;
                }
                smp.duty = duty < 0 ? 0 : duty > 1 ? 1 : duty; /* pulses outside the range saturate */
                any = 1;
            }
        }
        for (int m = 0; m < BF_MAX_MOTORS; m++) smp.phi_rad_s[m] = NAN;
        for (int m = 0; m < n_motors; m++) {
            for (int which = 0; which < 2; which++) {
                int c = pick[which ? Q_ERPM : Q_RPM][m];
                if (c < 0 || c >= nc || !isnan(smp.phi_rad_s[m])) continue;
                double v;
                int r = cell_number(cells[c], decimal_comma, &v);
                if (r < 0) {
                    fail(&cx, lineno, "column '%s': '%.40s' is not a number", cols[c].header, cells[c]);
                    free(row_store);
                    goto out;
                }
                if (r == 0) continue;
                double phi = v * cols[c].scale;
                if (which) phi /= poles / 2;
                if (phi < 0) { phi = -phi; neg_speed = 1; }
                smp.phi_rad_s[m] = phi;
                speed_count[m]++;
                any = 1;
            }
        }
        if (!any) continue;
        if (!isnan(smp.t_s)) {
            if (smp.t_s < t_prev) {
                fail(&cx, lineno, "time %.9g s is before the %.9g s of line %ld (rows must be in time order)",
                     smp.t_s, t_prev, t_prev_line);
                free(row_store);
                goto out;
            }
            t_prev = smp.t_s;
            t_prev_line = lineno;
        }
        if (push(d, &smp)) {
            fail(&cx, lineno, "out of memory");
            free(row_store);
            goto out;
        }
    }
    free(row_store);
    if (d->n == 0) {
        fail(&cx, 0, "no data rows after the header (line %ld)", header_line);
        goto out;
    }
    for (int m = 0; m < n_motors; m++) {
        if (speed_count[m]) continue;
        int c = pick[Q_RPM][m] >= 0 ? pick[Q_RPM][m] : pick[Q_ERPM][m];
        if (erpm_ignored[m] >= 0)
            fail(&cx, header_line, "column '%s' is empty and '%s' is an electrical speed: give --poles N "
                                   "(magnet poles of the motor)", cols[c].header, cols[erpm_ignored[m]].header);
        else
            fail(&cx, header_line, "column '%s' (speed of motor %d) has no values", cols[c].header, m + 1);
        goto out;
    }
    if (neg_speed) note(d, "negative speeds read as magnitudes");
    rc = 0;
out:
    free(store);
    free(cols);
    return rc;
}
