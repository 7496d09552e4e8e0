/* tests/test_svg_plot.c - the SVG figure writer (host_sim/svg_plot.c).
 *
 * Truth used: the definition of nice ticks (multiples of 1, 2 or 5 x 10^k,
 * checked by dividing back, not by re-running the algorithm); a small XML
 * checker written here (tags nest and close, attribute quotes balance,
 * entities are known, numeric attributes are finite); the geometry read back
 * from the file (a known series must land on a straight-line map of its data
 * inside the plot box, and the tick labels must sit on that same map); hand
 * cases for labels and escaping; the OS for failed writes. */
#include "host_sim/svg_plot.h"
#include "tests/harness.h"

#include <ctype.h>
#include <errno.h>
#include <stdint.h>
#include <stdlib.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#define PI 3.14159265358979323846

/* ---- helpers ---------------------------------------------------------------- */

static char tmp_path_buf[512];

static const char *tmp_path(const char *tag)
{
    const char *dir = getenv("TMPDIR");
    if (!dir || !*dir) dir = "/tmp";
    snprintf(tmp_path_buf, sizeof tmp_path_buf, "%s/test_svg_plot_%ld_%s.svg",
             dir, (long)getpid(), tag);
    return tmp_path_buf;
}

static char *read_all(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap + 1);
    size_t got;
    while (buf && (got = fread(buf + n, 1, cap - n, f)) > 0) {
        n += got;
        if (n == cap) {
            cap *= 2;
            char *nb = realloc(buf, cap + 1);
            if (!nb) { free(buf); buf = NULL; }
            else buf = nb;
        }
    }
    fclose(f);
    if (buf) buf[n] = '\0';
    if (len) *len = n;
    return buf;
}

/* Deterministic PRNG for the property loops. */
static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double rng_unit(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

/* ---- a tiny XML reader (the checker) ------------------------------------------ */

#define MAX_ATTR 24
typedef struct {
    char name[32];
    int n_attr;
    char *attr_name[MAX_ATTR];
    char *attr_val[MAX_ATTR];   /* unescaped */
    char *text;                 /* unescaped direct text, or NULL */
    int depth;
} element_t;

typedef struct {
    element_t *el;
    size_t n, cap;
    char err[400];
    int ok;
} doc_t;

static int unescape_into(const char *s, size_t len, char *out, char *err)
{
    size_t o = 0;
    for (size_t i = 0; i < len; i++) {
        if (s[i] == '<') { snprintf(err, 120, "raw '<' in text"); return -1; }
        if (s[i] != '&') { out[o++] = s[i]; continue; }
        static const char *ent[5] = {"&amp;", "&lt;", "&gt;", "&quot;", "&apos;"};
        static const char rep[5] = {'&', '<', '>', '"', '\''};
        int found = 0;
        for (int k = 0; k < 5 && !found; k++) {
            size_t el = strlen(ent[k]);
            if (i + el <= len && strncmp(s + i, ent[k], el) == 0) {
                out[o++] = rep[k];
                i += el - 1;
                found = 1;
            }
        }
        if (!found) { snprintf(err, 120, "bad entity near '%.12s'", s + i); return -1; }
    }
    out[o] = '\0';
    return 0;
}

static char *unescape_dup(const char *s, size_t len, char *err)
{
    char *out = malloc(len + 1);
    if (!out) return NULL;
    if (unescape_into(s, len, out, err) != 0) { free(out); return NULL; }
    return out;
}

static void doc_free(doc_t *d)
{
    for (size_t i = 0; i < d->n; i++) {
        for (int a = 0; a < d->el[i].n_attr; a++) {
            free(d->el[i].attr_name[a]);
            free(d->el[i].attr_val[a]);
        }
        free(d->el[i].text);
    }
    free(d->el);
    memset(d, 0, sizeof *d);
}

/* Numeric attributes must hold finite numbers: no nan/inf anywhere in them. */
static int numeric_attr(const char *name)
{
    static const char *names[] = {"x", "y", "x1", "y1", "x2", "y2", "width",
                                  "height", "points", "d", "transform",
                                  "viewBox", "rx", "stroke-width", "font-size",
                                  "cx", "cy", "r"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (strcmp(name, names[i]) == 0) return 1;
    return 0;
}

static int has_nonfinite_word(const char *v)
{
    for (const char *p = v; *p; p++) {
        if (strncasecmp(p, "nan", 3) == 0 || strncasecmp(p, "inf", 3) == 0)
            return 1;
    }
    return 0;
}

/* Parses the whole document; d->ok = 1 when well formed. */
static void parse_xml(const char *s, doc_t *d)
{
    memset(d, 0, sizeof *d);
    char stack[64][32];
    int depth = 0, roots = 0;
    size_t i = 0, n = strlen(s);
    size_t text_start = 0;
    element_t *open_el[64];
    char why[120] = "";
#define FAIL(...) do { snprintf(d->err, sizeof d->err, __VA_ARGS__); return; } while (0)
    while (i < n) {
        if (s[i] != '<') { i++; continue; }
        /* Text since the last tag belongs to the element on top. */
        if (depth > 0 && i > text_start) {
            char *t = unescape_dup(s + text_start, i - text_start, why);
            if (!t) FAIL("text: %s", why);
            element_t *top = open_el[depth - 1];
            int blank = 1;
            for (char *q = t; *q; q++) if (!isspace((unsigned char)*q)) blank = 0;
            if (!blank && !top->text) top->text = t; else free(t);
        } else if (depth == 0 && i > text_start) {
            for (size_t k = text_start; k < i; k++)
                if (!isspace((unsigned char)s[k])) FAIL("text outside the root");
        }
        if (strncmp(s + i, "<?", 2) == 0) {
            const char *e = strstr(s + i, "?>");
            if (!e) FAIL("unclosed <?");
            i = (size_t)(e - s) + 2;
            text_start = i;
            continue;
        }
        if (strncmp(s + i, "<!--", 4) == 0) {
            const char *e = strstr(s + i, "-->");
            if (!e) FAIL("unclosed comment");
            i = (size_t)(e - s) + 3;
            text_start = i;
            continue;
        }
        if (s[i + 1] == '/') {                       /* closing tag */
            size_t j = i + 2, k = 0;
            char nm[32];
            while (j < n && (isalnum((unsigned char)s[j]) || s[j] == '-' || s[j] == ':') && k < 31)
                nm[k++] = s[j++];
            nm[k] = '\0';
            while (j < n && isspace((unsigned char)s[j])) j++;
            if (j >= n || s[j] != '>') FAIL("bad closing tag </%s", nm);
            if (depth == 0 || strcmp(stack[depth - 1], nm) != 0)
                FAIL("</%s> closes <%s>", nm, depth ? stack[depth - 1] : "(none)");
            depth--;
            i = j + 1;
            text_start = i;
            continue;
        }
        /* Opening or empty tag. */
        size_t j = i + 1, k = 0;
        if (d->n == d->cap) {
            d->cap = d->cap ? d->cap * 2 : 256;
            d->el = realloc(d->el, d->cap * sizeof *d->el);
            if (!d->el) FAIL("no memory");
        }
        element_t *el = &d->el[d->n++];
        memset(el, 0, sizeof *el);
        while (j < n && (isalnum((unsigned char)s[j]) || s[j] == '-' || s[j] == ':') && k < 31)
            el->name[k++] = s[j++];
        el->name[k] = '\0';
        if (k == 0) FAIL("empty tag name at %zu", i);
        el->depth = depth;
        int self_closing = 0;
        for (;;) {
            while (j < n && isspace((unsigned char)s[j])) j++;
            if (j >= n) FAIL("unterminated tag <%s", el->name);
            if (s[j] == '>') { j++; break; }
            if (s[j] == '/' && s[j + 1] == '>') { self_closing = 1; j += 2; break; }
            size_t a0 = j;
            while (j < n && (isalnum((unsigned char)s[j]) || s[j] == '-' || s[j] == ':'))
                j++;
            if (j == a0) FAIL("bad attribute in <%s> near '%.10s'", el->name, s + j);
            size_t a1 = j;
            if (s[j] != '=') FAIL("attribute without '=' in <%s>", el->name);
            j++;
            char q = s[j];
            if (q != '"' && q != '\'') FAIL("unquoted attribute in <%s>", el->name);
            const char *close = strchr(s + j + 1, q);
            if (!close) FAIL("unbalanced quote in <%s>", el->name);
            size_t v0 = j + 1, v1 = (size_t)(close - s);
            if (el->n_attr >= MAX_ATTR) FAIL("too many attributes");
            char *an = malloc(a1 - a0 + 1);
            memcpy(an, s + a0, a1 - a0);
            an[a1 - a0] = '\0';
            char *av = unescape_dup(s + v0, v1 - v0, why);
            if (!av) {
                snprintf(d->err, sizeof d->err, "attribute %s: %s", an, why);
                free(an);
                return;
            }
            for (int a = 0; a < el->n_attr; a++)
                if (strcmp(el->attr_name[a], an) == 0) {
                    free(an); free(av); FAIL("duplicate attribute");
                }
            el->attr_name[el->n_attr] = an;
            el->attr_val[el->n_attr] = av;
            el->n_attr++;
            if (numeric_attr(an) && has_nonfinite_word(av))
                FAIL("non-finite number in %s=\"%.40s\"", an, av);
            j = v1 + 1;
            if (!(isspace((unsigned char)s[j]) || s[j] == '>' || s[j] == '/'))
                FAIL("no space after attribute in <%s>", el->name);
        }
        if (depth == 0) roots++;
        if (roots > 1) FAIL("more than one root element");
        if (!self_closing) {
            if (depth >= 64) FAIL("nesting too deep");
            snprintf(stack[depth], 32, "%s", el->name);
            open_el[depth] = el;
            depth++;
        }
        i = j;
        text_start = i;
    }
    if (depth != 0) FAIL("<%s> never closed", stack[depth - 1]);
    if (roots != 1) FAIL("no root element");
    d->ok = 1;
#undef FAIL
}

static const char *attr(const element_t *e, const char *name)
{
    for (int a = 0; a < e->n_attr; a++)
        if (strcmp(e->attr_name[a], name) == 0) return e->attr_val[a];
    return NULL;
}

static double attr_num(const element_t *e, const char *name)
{
    const char *v = attr(e, name);
    return v ? strtod(v, NULL) : NAN;
}

static int is_class(const element_t *e, const char *cls)
{
    const char *c = attr(e, "class");
    return c && strcmp(c, cls) == 0;
}

/* Parses a points attribute into xs/ys; returns the count. */
static size_t parse_points(const char *v, double *xs, double *ys, size_t cap)
{
    size_t n = 0;
    const char *p = v;
    for (;;) {
        char *end;
        double x = strtod(p, &end);
        if (end == p) break;
        p = end;
        if (*p != ',') break;
        p++;
        double y = strtod(p, &end);
        if (end == p) break;
        p = end;
        if (n < cap) { xs[n] = x; ys[n] = y; }
        n++;
    }
    return n;
}

typedef struct { double x, y, w, h; } box_t;

static box_t box_of(const element_t *e)
{
    box_t b = {attr_num(e, "x"), attr_num(e, "y"), attr_num(e, "width"),
               attr_num(e, "height")};
    return b;
}

/* Loads, checks well-formedness, and returns the parsed document. */
static int load_doc(const char *path, doc_t *d, size_t *size)
{
    char *s = read_all(path, size);
    if (!s) { memset(d, 0, sizeof *d); return -1; }
    parse_xml(s, d);
    free(s);
    return d->ok ? 0 : -1;
}

/* ---- ticks ----------------------------------------------------------------- */

/* Step is m * 10^k with m in {1, 2, 5}: checked by division, not by log. */
static int is_nice_step(double s)
{
    if (!(s > 0) || !isfinite(s)) return 0;
    int k = (int)floor(log10(s));
    for (int dk = -1; dk <= 1; dk++) {
        double p = pow(10.0, k + dk);
        double q = s / p;
        if (fabs(q - 1) < 1e-9 || fabs(q - 2) < 2e-9 || fabs(q - 5) < 5e-9) return 1;
    }
    return 0;
}

/* Checks every property of one tick call; returns the failures. */
static int check_ticks(double lo0, double hi0, int min_n, int max_n)
{
    double lo = lo0, hi = hi0, t[64], step = 0;
    int n = svg_nice_ticks(&lo, &hi, min_n, max_n, t, 64, &step);
    int bad = 0;
#define TCHECK(c, ...) do { if (!(c)) { bad++; CHECK(c, "[%.17g, %.17g] n=%d step=%g: ", lo0, hi0, n, step); printf("      " __VA_ARGS__); printf("\n"); } } while (0)
    TCHECK(n >= min_n && n <= max_n, "count %d outside [%d, %d]", n, min_n, max_n);
    if (n < 1) return bad + 1;
    TCHECK(is_nice_step(step), "step %.17g not 1/2/5 x 10^k", step);
    TCHECK(lo <= lo0 && hi >= hi0, "range shrank to [%.17g, %.17g]", lo, hi);
    /* Widening, when it happens, is less than one step each side. */
    TCHECK(lo0 - lo < step && hi - hi0 < step, "widened too far");
    for (int i = 0; i < n; i++) {
        double q = t[i] / step;
        /* t/s carries the round-off of both, relative 1e-15 of |q|. */
        TCHECK(fabs(q - nearbyint(q)) < 1e-6 + 1e-15 * fabs(q),
               "tick %.17g not a multiple", t[i]);
        TCHECK(t[i] >= lo && t[i] <= hi, "tick %.17g outside range", t[i]);
        if (i > 0)
            TCHECK(fabs((t[i] - t[i - 1]) - step) <= 1e-9 * step + 4e-16 * fabs(t[i]),
                   "spacing %.17g != step", t[i] - t[i - 1]);
    }
    /* Cover the range: no gap of a full step at either end. */
    TCHECK(t[0] - lo < step * (1 + 1e-9), "first tick %.17g leaves a gap", t[0]);
    TCHECK(hi - t[n - 1] < step * (1 + 1e-9), "last tick %.17g leaves a gap", t[n - 1]);
#undef TCHECK
    return bad;
}

TEST(ticks_hand_cases)
{
    double lo, hi, t[16], s;
    int n;
    lo = 0; hi = 1;
    n = svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s);
    CHECK(n == 6, "n=%d", n);
    CHECK_NEAR(s, 0.2, 1e-15);
    CHECK(t[0] == 0.0 && t[5] == 1.0, "%g %g", t[0], t[5]);
    CHECK(t[3] == 0.6, "0.6 exactly, got %.17g", t[3]);

    lo = -1; hi = 1;
    n = svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s);
    CHECK(n == 5 && s == 0.5, "n=%d s=%g", n, s);

    lo = 0; hi = 10;
    n = svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s);
    CHECK(n == 6 && s == 2.0, "n=%d s=%g", n, s);

    lo = 0; hi = 50;
    n = svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s);
    CHECK(n == 6 && s == 10.0, "n=%d s=%g", n, s);

    /* The 2 -> 5 gap: in [0.5, 18.5] step 2 gives 9 ticks (2..18) and step 5
     * gives 3 (5, 10, 15); one more multiple of 5 is needed, and 0 is closer
     * (0.5 away) than 20 (1.5 away). */
    lo = 0.5; hi = 18.5;
    n = svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s);
    CHECK(n == 4 && s == 5.0, "n=%d s=%g", n, s);
    CHECK(lo == 0.0 || hi == 20.0, "widened to a multiple: [%g, %g]", lo, hi);
    CHECK(lo == 0.0 && hi == 18.5, "cheaper side is the low one: [%g, %g]", lo, hi);

    /* Bad input is refused. */
    lo = 1; hi = 1;
    CHECK(svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s) == -1, "zero width");
    lo = 2; hi = 1;
    CHECK(svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s) == -1, "reversed");
    lo = NAN; hi = 1;
    CHECK(svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s) == -1, "NaN");
    lo = 0; hi = INFINITY;
    CHECK(svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s) == -1, "inf");
    lo = 1e15; hi = 1e15 + 0.125;
    CHECK(svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s) == -1, "unrepresentable");
    lo = 0; hi = 1e-300;
    CHECK(svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s) == -1, "subnormal steps");
    lo = 0; hi = 1;
    CHECK(svg_nice_ticks(&lo, &hi, 1, 8, t, 16, &s) == -1, "min_n < 2");
    CHECK(svg_nice_ticks(&lo, &hi, 5, 4, t, 16, &s) == -1, "max < min");
}

TEST(ticks_properties_many_ranges)
{
    static const double fixed[][2] = {
        {0, 1}, {-1, 1}, {0, 0.3}, {0.1, 0.7}, {-3e-12, 7e-12}, {1e-280, 3e-280},
        {-1e300, 1e300}, {1e20, 3.3e25}, {-5, -4.9999}, {1000, 1000.001},
        {-0.02, 1.02}, {0, 18}, {0, 17}, {0.5, 18.5}, {-18.5, -0.5}, {9.99, 10.01},
        {1e-9, 1.1e-9}, {-1e-200, 1e-200}, {123456, 123457}, {0, 1e300},
    };
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++) {
        check_ticks(fixed[i][0], fixed[i][1], 4, 8);
        check_ticks(fixed[i][0], fixed[i][1], 3, 6);
    }
    /* Random ranges: centres and widths over 600 decades, signs mixed. */
    int failures = 0;
    for (int k = 0; k < 20000 && failures < 5; k++) {
        double wexp = -280 + 570 * rng_unit();
        double w = pow(10.0, wexp) * (1 + 9 * rng_unit());
        double c_rel = (rng_unit() < 0.3) ? 0.0 : (rng_unit() - 0.5) * pow(10.0, 11 * rng_unit());
        double c = c_rel * w;
        double lo = c - 0.5 * w, hi = c + 0.5 * w;
        if (!(fabs(lo) <= 1e300 && fabs(hi) <= 1e300 && lo < hi)) continue;
        if (hi - lo < 1e-11 * fmax(fabs(lo), fabs(hi))) continue;  /* refused by design */
        failures += check_ticks(lo, hi, 4, 8) ? 1 : 0;
        failures += check_ticks(lo, hi, 2, 4) ? 1 : 0;
    }
    CHECK(failures == 0, "%d random ranges failed", failures);
}

TEST(auto_range_degenerate_and_margin)
{
    double lo, hi;
    svg_auto_range(0, 0, 0.05, &lo, &hi);
    CHECK(lo == -1.0 && hi == 1.0, "[%g, %g]", lo, hi);
    svg_auto_range(5, 5, 0.05, &lo, &hi);
    CHECK_NEAR(lo, 4.5, 1e-12);
    CHECK_NEAR(hi, 5.5, 1e-12);
    svg_auto_range(-3e-7, -3e-7, 0.05, &lo, &hi);
    CHECK(lo < -3e-7 && hi > -3e-7 && hi - lo > 1e-8, "[%g, %g]", lo, hi);
    /* Round-off jitter (a quaternion's w of 1 +- 1 ulp) reads as constant. */
    svg_auto_range(1.0 - 2.2e-16, 1.0 + 2.2e-16, 0.05, &lo, &hi);
    CHECK(hi - lo > 0.1, "[%.17g, %.17g]", lo, hi);
    /* A real span gets its margin each side. */
    svg_auto_range(2, 12, 0.05, &lo, &hi);
    CHECK_NEAR(lo, 1.5, 1e-12);
    CHECK_NEAR(hi, 12.5, 1e-12);
    /* Every range the panel can meet gives valid ticks afterwards. */
    static const double cases[][2] = {{0, 0}, {1e-300, 1e-300}, {7e299, 7e299},
                                      {-1e300, 1e300}, {3, 3 + 1e-13}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        svg_auto_range(cases[i][0], cases[i][1], 0.05, &lo, &hi);
        CHECK(lo < hi && lo <= cases[i][0] && hi >= cases[i][1], "case %zu", i);
        double t[16], s;
        int n = svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s);
        CHECK(n >= 4 && n <= 8, "case %zu: n = %d", i, n);
    }
}

/* Digits after the point in a fixed label, or -1 when none. */
static int decimals_of(const char *s)
{
    const char *dot = strchr(s, '.');
    if (!dot || strchr(s, 'e')) return -1;
    return (int)strlen(dot + 1);
}

/* No more digits than the step needs: a fixed label has at most
 * -floor(log10(step)) decimals; a scientific one at most (its exponent -
 * the step's) mantissa decimals. Float noise would exceed both. */
static int digits_ok(const char *s, double step)
{
    int es = (int)floor(log10(step) + 1e-9);
    const char *e = strchr(s, 'e');
    const char *dot = strchr(s, '.');
    if (!e) return (dot ? (int)strlen(dot + 1) : 0) <= (es < 0 ? -es : 0);
    int ev = atoi(e + 1);
    int mant_dec = (dot && dot < e) ? (int)(e - dot - 1) : 0;
    return mant_dec <= ev - es;
}

TEST(tick_labels_without_float_noise)
{
    char lab[16][SVG_LABEL_MAX];
    double t[16], lo, hi, s;
    int n;

    lo = 0; hi = 1;
    n = svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s);
    svg_tick_labels(t, n, s, lab);
    static const char *want01[] = {"0.0", "0.2", "0.4", "0.6", "0.8", "1.0"};
    for (int i = 0; i < n && i < 6; i++)
        CHECK(strcmp(lab[i], want01[i]) == 0, "%d: '%s'", i, lab[i]);

    /* 0.1 .. 0.7 in steps of 0.1: 0.3 as typed, not 0.30000000000000004. */
    double t3[7];
    for (int i = 0; i < 7; i++) t3[i] = 0.1 * (i + 1);  /* noisy on purpose */
    svg_tick_labels(t3, 7, 0.1, lab);
    CHECK(strcmp(lab[2], "0.3") == 0, "'%s'", lab[2]);
    CHECK(strcmp(lab[6], "0.7") == 0, "'%s'", lab[6]);

    double tn[3] = {-0.5, 1e-17, 0.5};   /* zero with round-off: no "-0.0" */
    svg_tick_labels(tn, 3, 0.5, lab);
    CHECK(strcmp(lab[0], "-0.5") == 0 && strcmp(lab[1], "0.0") == 0, "'%s' '%s'",
          lab[0], lab[1]);

    double tb[3] = {1e6, 1.5e6, 2e6};
    svg_tick_labels(tb, 3, 5e5, lab);
    CHECK(strcmp(lab[0], "1e6") == 0 && strcmp(lab[1], "1.5e6") == 0 &&
              strcmp(lab[2], "2e6") == 0, "'%s' '%s' '%s'", lab[0], lab[1], lab[2]);

    double ts[2] = {-2e-7, 2.5e-7};
    svg_tick_labels(ts, 2, 5e-8, lab);
    CHECK(strcmp(lab[0], "-2e-7") == 0 && strcmp(lab[1], "2.5e-7") == 0, "'%s' '%s'",
          lab[0], lab[1]);

    double ti[3] = {0, 20, 40};
    svg_tick_labels(ti, 3, 20, lab);
    CHECK(strcmp(lab[1], "20") == 0, "'%s'", lab[1]);

    /* Property over many ranges: each label reads back as its tick to far
     * better than a step, carries no more digits than the step needs (no
     * round-off tails), and fixed labels of an axis share their decimals. */
    int bad = 0;
    for (int k = 0; k < 5000 && bad < 5; k++) {
        double w = pow(10.0, -12 + 24 * rng_unit());
        double c = (rng_unit() - 0.5) * w * pow(10.0, 4 * rng_unit());
        lo = c - w / 2; hi = c + w / 2;
        n = svg_nice_ticks(&lo, &hi, 4, 8, t, 16, &s);
        if (n < 4) { bad++; continue; }
        svg_tick_labels(t, n, s, lab);
        int dec0 = decimals_of(lab[0]);
        for (int i = 0; i < n; i++) {
            double v = strtod(lab[i], NULL);
            if (!(fabs(v - t[i]) <= 1e-6 * s) || !digits_ok(lab[i], s) ||
                strlen(lab[i]) > 16 ||
                decimals_of(lab[i]) != dec0) {
                bad++;
                CHECK(0, "range [%.17g, %.17g] step %g tick %.17g label '%s'", lo, hi,
                      s, t[i], lab[i]);
                break;
            }
        }
    }
    CHECK(bad == 0, "%d label sets failed", bad);
}

/* ---- file-level tests -------------------------------------------------------- */

/* The panel's elements: box, polylines, grid and tick labels, in order. */
typedef struct {
    box_t box;
    size_t first, last;    /* element index range of the panel's <g> */
} panel_ref_t;

static int find_panels(const doc_t *d, panel_ref_t *out, int cap)
{
    int n = 0;
    for (size_t i = 0; i < d->n; i++) {
        if (!is_class(&d->el[i], "panel")) continue;
        size_t j = i + 1;
        while (j < d->n && d->el[j].depth > d->el[i].depth) j++;
        if (n < cap) {
            out[n].first = i;
            out[n].last = j;
            out[n].box.w = -1;
            for (size_t k = i; k < j; k++)
                if (is_class(&d->el[k], "plot-box")) { out[n].box = box_of(&d->el[k]); break; }
        }
        n++;
    }
    return n;
}

/* Least-squares line pix = a + b * v; returns the largest residual. */
static double fit_line(const double *v, const double *pix, size_t n, double *a, double *b)
{
    double sv = 0, sp = 0, svv = 0, svp = 0;
    for (size_t i = 0; i < n; i++) {
        sv += v[i]; sp += pix[i]; svv += v[i] * v[i]; svp += v[i] * pix[i];
    }
    double den = n * svv - sv * sv;
    *b = (n * svp - sv * sp) / den;
    *a = (sp - *b * sv) / n;
    double worst = 0;
    for (size_t i = 0; i < n; i++) worst = fmax(worst, fabs(*a + *b * v[i] - pix[i]));
    return worst;
}

TEST(sample_figure_is_well_formed)
{
    size_t n = 20001;
    int nc = 8;
    double *log = malloc(n * nc * sizeof *log);
    for (size_t i = 0; i < n; i++) {
        double t = 10.0 * i / (n - 1), *r = &log[i * nc];
        r[0] = t;
        r[1] = t < 1 ? 0 : 1 - exp(-3 * (t - 1)) * cos(6 * (t - 1));
        r[2] = t < 1 ? 0 : 1;
        r[3] = 0.3 * sin(t);
        r[4] = (t > 4 && t < 5) ? NAN : 0.5 + 0.1 * sin(3 * t);
        r[5] = 12.4;
        r[6] = NAN;
        r[7] = (i == n / 3) ? INFINITY : 2 * cos(0.5 * t);
    }
    svg_figure_t *f = svg_figure_new("sample flight: quad_x, hover step", 2, 3);
    CHECK(f != NULL, "figure");
    svg_panel_t *p = svg_panel(f, 0, "Altitude", "time, s", "z, m");
    CHECK(svg_series(p, "pz", &log[0], &log[1], n, nc, nc, SVG_BLUE) == 0, "series");
    CHECK(svg_series(p, "pz setpoint", &log[0], &log[2], n, nc, nc,
                     SVG_BLUE | SVG_DASHED) == 0, "series");
    p = svg_panel(f, 1, "Roll", "time, s", "angle, rad");
    svg_series(p, "roll", &log[0], &log[3], n, nc, nc, SVG_RED);
    p = svg_panel(f, 2, "Duty with a gap", "time, s", "duty, 1");
    svg_series(p, "u1", &log[0], &log[4], n, nc, nc, SVG_AUTO);
    p = svg_panel(f, 3, "Battery (constant)", "time, s", "vcc, V");
    svg_series(p, "vcc", &log[0], &log[5], n, nc, nc, SVG_AUTO);
    svg_series(p, "all NaN", &log[0], &log[6], n, nc, nc, SVG_AUTO);
    p = svg_panel_xy(f, 4, "Path", "x, m", "y, m", 1);
    svg_series(p, "path", &log[3], &log[7], n, nc, nc, SVG_BLUE | SVG_MARKERS);
    svg_series(p, "setpoint", &log[3], &log[4], n, nc, nc, SVG_BLUE | SVG_DASHED);
    svg_panel(f, 5, "No data", "time, s", "nothing, 1");
    const char *keep = getenv("SVG_PLOT_KEEP");   /* a path: keep the sample */
    const char *path = keep && *keep ? keep : tmp_path("sample");
    CHECK(svg_figure_write(f, path) == 0, "write %s: %s", path, strerror(errno));
    svg_figure_free(f);
    free(log);

    doc_t d;
    size_t size = 0;
    int rc = load_doc(path, &d, &size);
    CHECK(rc == 0, "not well formed: %s", d.err);
    CHECK(d.n > 0 && strcmp(d.el[0].name, "svg") == 0, "root is <svg>");
    panel_ref_t pr[8];
    CHECK(find_panels(&d, pr, 8) == 6, "six panels");
    int n_poly = 0, n_title = 0, n_nodata = 0;
    for (size_t i = 0; i < d.n; i++) {
        if (strcmp(d.el[i].name, "polyline") == 0) n_poly++;
        if (is_class(&d.el[i], "title")) n_title++;
        if (is_class(&d.el[i], "no-data")) n_nodata++;
    }
    CHECK(n_title == 6 && n_nodata == 1, "titles %d, no-data %d", n_title, n_nodata);
    CHECK(n_poly >= 8, "polylines %d", n_poly);
    CHECK(size < 1000000, "size %zu", size);
    doc_free(&d);
    if (!keep || !*keep) remove(path);
}

/* Builds a one-panel time figure with the given series and loads it. */
static int one_panel(const char *tag, const double *x, const double *y, size_t n,
                     doc_t *d, panel_ref_t *pr, size_t *size)
{
    memset(d, 0, sizeof *d);
    svg_figure_t *f = svg_figure_new(NULL, 1, 1);
    svg_panel_t *p = svg_panel(f, 0, "known series", "time, s", "value, 1");
    svg_series(p, "y", x, y, n, 1, 1, SVG_AUTO);
    const char *path = tmp_path(tag);
    int rc = svg_figure_write(f, path);
    svg_figure_free(f);
    if (rc != 0) return -1;
    rc = load_doc(path, d, size);
    remove(path);
    if (rc != 0) return -1;
    return find_panels(d, pr, 1) == 1 ? 0 : -1;
}

TEST(polyline_maps_data_linearly_into_the_box)
{
    enum { N = 50 };
    double x[N], y[N];
    for (int i = 0; i < N; i++) {
        x[i] = 2.0 + 0.25 * i;                    /* 2 .. 14.25 s */
        y[i] = -2.0 + 5.0 * (0.5 + 0.5 * sin(0.37 * i)) * (i % 7 ? 1 : 0.9);
    }
    double ymin = y[0], ymax = y[0];
    for (int i = 0; i < N; i++) { ymin = fmin(ymin, y[i]); ymax = fmax(ymax, y[i]); }
    doc_t d;
    panel_ref_t pr;
    if (one_panel("map", x, y, N, &d, &pr, NULL) != 0) {
        CHECK(0, "figure: %s", d.err);
        doc_free(&d);
        return;
    }
    box_t b = pr.box;
    CHECK(b.w > 100 && b.h > 100, "box %g x %g", b.w, b.h);
    double px[N + 8], py[N + 8];
    size_t np = 0;
    int n_lines = 0;
    for (size_t i = pr.first; i < pr.last; i++)
        if (is_class(&d.el[i], "series")) {
            np = parse_points(attr(&d.el[i], "points"), px, py, N + 8);
            n_lines++;
        }
    CHECK(n_lines == 1 && np == N, "one polyline of %d points: %d lines, %zu points",
          N, n_lines, np);
    if (np == N) {
        double ax, bxs, ay, bys;
        double rx = fit_line(x, px, N, &ax, &bxs);
        double ry = fit_line(y, py, N, &ay, &bys);
        CHECK(rx < 0.006 && ry < 0.006, "not linear: residuals %g, %g px", rx, ry);
        CHECK(bxs > 0 && bys < 0, "x grows right, y grows up (SVG y down)");
        /* Time axis is tight: first and last sample on the box edges. */
        CHECK_NEAR(px[0], b.x, 0.006);
        CHECK_NEAR(px[N - 1], b.x + b.w, 0.006);
        /* y extremes inside the box with a visible margin, not beyond 15 %. */
        double top = ay + bys * ymax, bot = ay + bys * ymin;
        CHECK(top > b.y + 1 && top < b.y + 0.15 * b.h, "top %g box %g..%g", top, b.y, b.y + b.h);
        CHECK(bot < b.y + b.h - 1 && bot > b.y + 0.85 * b.h, "bottom %g", bot);
        for (size_t i = 0; i < np; i++)
            CHECK(px[i] >= b.x - 0.01 && px[i] <= b.x + b.w + 0.01 && py[i] >= b.y &&
                      py[i] <= b.y + b.h, "point %zu outside", i);
        /* The tick labels tell the truth: each y label's value sits, through
         * the same map, on its grid line; same for x. */
        double gy[16], gx[16], vy[16], vx[16];
        int ngy = 0, ngx = 0, nly = 0, nlx = 0;
        for (size_t i = pr.first; i < pr.last; i++) {
            const element_t *e = &d.el[i];
            if (is_class(e, "grid-y") && ngy < 16) gy[ngy++] = attr_num(e, "y1");
            if (is_class(e, "grid-x") && ngx < 16) gx[ngx++] = attr_num(e, "x1");
            if (is_class(e, "tick-y") && nly < 16) vy[nly++] = strtod(e->text, NULL);
            if (is_class(e, "tick-x") && nlx < 16) vx[nlx++] = strtod(e->text, NULL);
        }
        CHECK(ngy == nly && ngy >= 4 && ngy <= 8, "y grid %d labels %d", ngy, nly);
        CHECK(ngx == nlx && ngx >= 4 && ngx <= 8, "x grid %d labels %d", ngx, nlx);
        for (int i = 0; i < ngy && i < nly; i++)
            CHECK_NEAR(ay + bys * vy[i], gy[i], 0.02);
        for (int i = 0; i < ngx && i < nlx; i++)
            CHECK_NEAR(ax + bxs * vx[i], gx[i], 0.02);
    }
    doc_free(&d);
}

TEST(nan_and_inf_split_the_line)
{
    enum { N = 50 };
    double x[N], y[N];
    for (int i = 0; i < N; i++) { x[i] = i; y[i] = (i % 5) * 0.5; }
    y[20] = NAN;
    y[35] = INFINITY;
    y[36] = -INFINITY;
    doc_t d;
    panel_ref_t pr;
    if (one_panel("nan", x, y, N, &d, &pr, NULL) != 0) {
        CHECK(0, "figure: %s", d.err);
        doc_free(&d);
        return;
    }
    size_t counts[8];
    double first_x[8], last_x[8];
    int lines = 0;
    for (size_t i = pr.first; i < pr.last; i++)
        if (is_class(&d.el[i], "series") && lines < 8) {
            double px[64], py[64];
            size_t np = parse_points(attr(&d.el[i], "points"), px, py, 64);
            counts[lines] = np;
            first_x[lines] = px[0];
            last_x[lines] = px[np ? np - 1 : 0];
            lines++;
        }
    CHECK(lines == 3, "three pieces, got %d", lines);
    if (lines == 3) {
        CHECK(counts[0] == 20 && counts[1] == 14 && counts[2] == 13, "%zu %zu %zu",
              counts[0], counts[1], counts[2]);
        /* x = i maps linearly: pixel per sample from the first piece. */
        double dx = (last_x[0] - first_x[0]) / 19.0;
        CHECK_NEAR(first_x[1], first_x[0] + 21 * dx, 0.02);
        CHECK_NEAR(last_x[1], first_x[0] + 34 * dx, 0.02);
        CHECK_NEAR(first_x[2], first_x[0] + 37 * dx, 0.02);
    }
    doc_free(&d);
}

/* Counts the polylines and lone dots of a one-series panel. */
static int count_pieces(const double *x, const double *y, size_t n, int style,
                        int *lines, int *dots, size_t *points)
{
    svg_figure_t *f = svg_figure_new(NULL, 1, 1);
    svg_series(svg_panel(f, 0, "pieces", "time, s", "y, 1"), "y", x, y, n, 1, 1,
               style);
    const char *path = tmp_path("pieces");
    int rc = svg_figure_write(f, path);
    svg_figure_free(f);
    doc_t d;
    if (rc != 0 || load_doc(path, &d, NULL) != 0) {
        remove(path);
        doc_free(&d);
        return -1;
    }
    remove(path);
    *lines = *dots = 0;
    *points = 0;
    for (size_t i = 0; i < d.n; i++) {
        if (is_class(&d.el[i], "series")) {
            double px[1], py[1];
            (*lines)++;
            *points += parse_points(attr(&d.el[i], "points"), px, py, 0);
        }
        if (is_class(&d.el[i], "series-dot")) (*dots)++;
    }
    doc_free(&d);
    return 0;
}

TEST(lone_points_and_joined_gaps)
{
    enum { N = 50 };
    double x[N], y[N];
    for (int i = 0; i < N; i++) { x[i] = i; y[i] = (i % 2) ? NAN : sin(0.3 * i); }
    int lines, dots;
    size_t pts;
    /* Every other sample NaN: 25 lone points, drawn as dots (more than a
     * pixel apart at ~10 px per sample). */
    CHECK(count_pieces(x, y, N, SVG_AUTO, &lines, &dots, &pts) == 0, "figure");
    CHECK(lines == 0 && dots == 25, "lines %d dots %d", lines, dots);
    /* The same column joined across its gaps: one line through 25 points. */
    CHECK(count_pieces(x, y, N, SVG_JOIN_GAPS, &lines, &dots, &pts) == 0, "figure");
    CHECK(lines == 1 && dots == 0 && pts == 25, "lines %d dots %d points %zu",
          lines, dots, pts);
}

TEST(long_series_is_decimated_without_losing_peaks)
{
    size_t n = 500000;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    for (size_t i = 0; i < n; i++) {
        x[i] = 1e-3 * (double)i;
        y[i] = sin(1e-3 * (double)i) + 0.01 * sin(0.7 * (double)i);
    }
    y[123457] = 10.0;   /* one-sample spikes */
    y[400001] = -7.0;
    doc_t d;
    panel_ref_t pr;
    size_t size = 0;
    int built = one_panel("long", x, y, n, &d, &pr, &size);
    free(x);   /* the figure kept its own copy */
    free(y);
    if (built != 0) {
        CHECK(0, "figure: %s", d.err);
        doc_free(&d);
        return;
    }
    CHECK(size < 300000, "file %zu bytes", size);
    size_t cap = 20000, total = 0;
    double *px = malloc(cap * sizeof *px), *py = malloc(cap * sizeof *py);
    double ymin_px = INFINITY, ymax_px = -INFINITY, at_top_x = 0, at_bot_x = 0;
    for (size_t i = pr.first; i < pr.last; i++)
        if (is_class(&d.el[i], "series")) {
            size_t np = parse_points(attr(&d.el[i], "points"), px, py, cap);
            for (size_t k = 0; k < np && k < cap; k++) {
                if (py[k] < ymin_px) { ymin_px = py[k]; at_top_x = px[k]; }
                if (py[k] > ymax_px) { ymax_px = py[k]; at_bot_x = px[k]; }
            }
            total += np;
        }
    /* At most four points per pixel column. */
    CHECK(total <= 4 * (size_t)(pr.box.w + 6), "%zu points for %g px", total, pr.box.w);
    /* The spikes are the extremes: read the map off the grid labels. */
    double gy[16], vy[16];
    int ng = 0, nl = 0;
    for (size_t i = pr.first; i < pr.last; i++) {
        if (is_class(&d.el[i], "grid-y") && ng < 16) gy[ng++] = attr_num(&d.el[i], "y1");
        if (is_class(&d.el[i], "tick-y") && nl < 16) vy[nl++] = strtod(d.el[i].text, NULL);
    }
    CHECK(ng == nl && ng >= 2, "grid");
    if (ng == nl && ng >= 2) {
        double a, b;
        fit_line(vy, gy, (size_t)ng, &a, &b);
        CHECK_NEAR(ymin_px, a + b * 10.0, 0.02);
        CHECK_NEAR(ymax_px, a + b * -7.0, 0.02);
        /* ... and at the right time: x is tight over 0 .. 499.999 s. */
        double sx = pr.box.w / (1e-3 * (n - 1));
        CHECK_NEAR(at_top_x, pr.box.x + 123.457 * sx, 1.0);
        CHECK_NEAR(at_bot_x, pr.box.x + 400.001 * sx, 1.0);
    }
    free(px);
    free(py);
    doc_free(&d);
}

TEST(fixed_limits_clip_lines_at_the_box)
{
    enum { N = 400 };
    double x[N], y[N];
    for (int i = 0; i < N; i++) { x[i] = 0.05 * i; y[i] = 3.0 * sin(0.05 * i); }
    svg_figure_t *f = svg_figure_new(NULL, 1, 1);
    svg_panel_t *p = svg_panel(f, 0, "clipped", "time, s", "y, 1");
    CHECK(svg_panel_set_ylim(p, -1, 1) == 0, "ylim");
    CHECK(svg_panel_set_xlim(p, 2, 15) == 0, "xlim");
    CHECK(svg_panel_set_ylim(p, 1, 1) == -1 && errno == EINVAL, "bad ylim refused");
    svg_series(p, "y", x, y, N, 1, 1, SVG_AUTO);
    const char *path = tmp_path("clip");
    CHECK(svg_figure_write(f, path) == 0, "write");
    svg_figure_free(f);
    doc_t d;
    int loaded = load_doc(path, &d, NULL);
    CHECK(loaded == 0, "well formed: %s", d.err);
    remove(path);
    panel_ref_t pr;
    if (loaded != 0 || find_panels(&d, &pr, 1) != 1) {
        CHECK(0, "one panel");
        doc_free(&d);
        return;
    }
    box_t b = pr.box;
    int lines = 0;
    for (size_t i = pr.first; i < pr.last; i++)
        if (is_class(&d.el[i], "series")) {
            double px[N + 8], py[N + 8];
            size_t np = parse_points(attr(&d.el[i], "points"), px, py, N + 8);
            lines++;
            for (size_t k = 0; k < np; k++)
                CHECK(px[k] >= b.x - 0.6 && px[k] <= b.x + b.w + 0.6 &&
                          py[k] >= b.y - 0.6 && py[k] <= b.y + b.h + 0.6,
                      "point (%g, %g) outside the box", px[k], py[k]);
        }
    /* sin crosses +-1/3 of its amplitude: each pass through the band between
     * 2 s and 15 s is its own piece (about 4 crossings of the band). */
    CHECK(lines >= 3 && lines <= 6, "%d pieces", lines);
    doc_free(&d);
}

TEST(equal_aspect_keeps_circles_round)
{
    enum { N = 271 };   /* three quarters: 0 .. 270 degrees, full extents */
    double x[N], y[N];
    for (int i = 0; i < N; i++) {
        x[i] = 3.0 + cos(i * PI / 180.0);
        y[i] = -1.0 + 0.999 * sin(i * PI / 180.0);
    }
    svg_figure_t *f = svg_figure_new("trajectory", 2, 1);
    svg_panel_t *p = svg_panel_xy(f, 1, "path", "x, m", "y, m", 1);
    svg_series(p, "path", x, y, N, 1, 1, SVG_BLUE | SVG_MARKERS);
    const char *path = tmp_path("aspect");
    CHECK(svg_figure_write(f, path) == 0, "write");
    svg_figure_free(f);
    doc_t d;
    int loaded = load_doc(path, &d, NULL);
    CHECK(loaded == 0, "well formed: %s", d.err);
    remove(path);
    panel_ref_t pr;
    if (loaded != 0 || find_panels(&d, &pr, 1) != 1) {
        CHECK(0, "one panel");
        doc_free(&d);
        return;
    }
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    double start[2] = {NAN, NAN}, end[2] = {NAN, NAN};
    size_t total = 0;
    int n_start = 0, n_end = 0;
    for (size_t i = pr.first; i < pr.last; i++) {
        const element_t *e = &d.el[i];
        if (is_class(e, "series")) {
            double px[N + 8], py[N + 8];
            size_t np = parse_points(attr(e, "points"), px, py, N + 8);
            for (size_t k = 0; k < np && k < N + 8; k++) {
                x0 = fmin(x0, px[k]); x1 = fmax(x1, px[k]);
                y0 = fmin(y0, py[k]); y1 = fmax(y1, py[k]);
            }
            if (np > 0 && np <= N + 8) {
                if (total == 0) { start[0] = px[0]; start[1] = py[0]; }
                end[0] = px[np - 1]; end[1] = py[np - 1];
            }
            total += np;
        }
        if (is_class(e, "marker-start")) {
            n_start++;
            CHECK_NEAR(attr_num(e, "cx"), start[0], 0.01);
            CHECK_NEAR(attr_num(e, "cy"), start[1], 0.01);
        }
        if (is_class(e, "marker-end")) {
            n_end++;
            CHECK_NEAR(attr_num(e, "x") + 0.5 * attr_num(e, "width"), end[0], 0.01);
            CHECK_NEAR(attr_num(e, "y") + 0.5 * attr_num(e, "height"), end[1], 0.01);
        }
    }
    CHECK(total > 20, "%zu points", total);
    CHECK(n_start == 1 && n_end == 1, "markers %d %d", n_start, n_end);
    CHECK_REL(x1 - x0, (y1 - y0) / 0.999, 0.01);
    /* Grid spacing in pixels per metre is the same on both axes. */
    double gx[16], gy[16], vx[16], vy[16];
    int ngx = 0, ngy = 0, nlx = 0, nly = 0;
    for (size_t i = pr.first; i < pr.last; i++) {
        const element_t *e = &d.el[i];
        if (is_class(e, "grid-x") && ngx < 16) gx[ngx++] = attr_num(e, "x1");
        if (is_class(e, "grid-y") && ngy < 16) gy[ngy++] = attr_num(e, "y1");
        if (is_class(e, "tick-x") && nlx < 16) vx[nlx++] = strtod(e->text, NULL);
        if (is_class(e, "tick-y") && nly < 16) vy[nly++] = strtod(e->text, NULL);
    }
    CHECK(ngx == nlx && ngy == nly && ngx >= 2 && ngy >= 2, "grids");
    if (ngx >= 2 && ngy >= 2 && ngx == nlx && ngy == nly) {
        double kx = (gx[ngx - 1] - gx[0]) / (vx[nlx - 1] - vx[0]);
        double ky = (gy[0] - gy[ngy - 1]) / (vy[nly - 1] - vy[0]);
        CHECK_REL(kx, ky, 1e-3);
    }
    doc_free(&d);
}

/* Segment (a, b) meets the rectangle? Sampled finely: independent of the
 * module's own clipping code. */
static int segment_hits_rect(double ax, double ay, double bx, double by, box_t r)
{
    for (int k = 0; k <= 200; k++) {
        double t = k / 200.0, x = ax + t * (bx - ax), y = ay + t * (by - ay);
        if (x >= r.x && x <= r.x + r.w && y >= r.y && y <= r.y + r.h) return 1;
    }
    return 0;
}

/* Lines along the top of the panel; the legend must not sit on them. With
 * a fixed y range the module cannot make headroom and has to pick a bottom
 * corner; with an automatic one either answer is right. Returns the number
 * of line segments the legend box touches, or -1. */
static int legend_hits(int fixed_ylim, double *legend_top, double *box_mid)
{
    enum { N = 200 };
    double x[N], y1[N], y2[N];
    for (int i = 0; i < N; i++) {
        x[i] = 0.05 * i;
        y1[i] = 1.0 + 0.02 * sin(0.3 * i);   /* along the top */
        y2[i] = 0.9 + 0.1 * cos(0.2 * i);
    }
    y1[0] = 0.0;                             /* sets the range: 0 .. 1 */
    svg_figure_t *f = svg_figure_new(NULL, 1, 1);
    svg_panel_t *p = svg_panel(f, 0, "legend", "time, s", "y, 1");
    if (fixed_ylim) svg_panel_set_ylim(p, -0.05, 1.05);
    svg_series(p, "a long series name", x, y1, N, 1, 1, SVG_AUTO);
    svg_series(p, "b", x, y2, N, 1, 1, SVG_AUTO | SVG_DASHED);
    const char *path = tmp_path("legend");
    int rc = svg_figure_write(f, path);
    svg_figure_free(f);
    doc_t d;
    if (rc != 0 || load_doc(path, &d, NULL) != 0) {
        remove(path);
        doc_free(&d);
        return -1;
    }
    remove(path);
    box_t leg = {0, 0, -1, -1};
    int n_entries = 0;
    panel_ref_t pr;
    if (find_panels(&d, &pr, 1) != 1) { doc_free(&d); return -1; }
    for (size_t i = 0; i < d.n; i++) {
        if (is_class(&d.el[i], "legend") && i + 1 < d.n &&
            strcmp(d.el[i + 1].name, "rect") == 0)
            leg = box_of(&d.el[i + 1]);
        if (is_class(&d.el[i], "legend-text")) n_entries++;
    }
    if (!(leg.w > 0) || n_entries != 2) { doc_free(&d); return -1; }
    int hits = 0;
    for (size_t i = 0; i < d.n; i++)
        if (is_class(&d.el[i], "series")) {
            double px[N + 8], py[N + 8];
            size_t np = parse_points(attr(&d.el[i], "points"), px, py, N + 8);
            for (size_t k = 1; k < np && k < N + 8; k++)
                hits += segment_hits_rect(px[k - 1], py[k - 1], px[k], py[k], leg);
        }
    *legend_top = leg.y;
    *box_mid = pr.box.y + 0.5 * pr.box.h;
    doc_free(&d);
    return hits;
}

TEST(legend_avoids_the_lines)
{
    double top, mid;
    int hits = legend_hits(0, &top, &mid);
    CHECK(hits >= 0 && hits <= 1, "automatic range: legend covers %d segments", hits);
    hits = legend_hits(1, &top, &mid);
    CHECK(hits >= 0 && hits <= 1, "fixed range: legend covers %d segments", hits);
    CHECK(top > mid, "fixed range: legend in the lower half (top %g, mid %g)", top, mid);
}

TEST(text_is_escaped_for_xml)
{
    const char *nasty = "a<b & c>\"d\" 'e' \xC2\xB0";   /* degree sign kept */
    svg_figure_t *f = svg_figure_new(nasty, 1, 1);
    svg_panel_t *p = svg_panel(f, 0, nasty, "time & date, s", "<y>, m");
    double x[3] = {0, 1, 2}, y[3] = {1, 2, 3};
    svg_series(p, nasty, x, y, 3, 1, 1, SVG_AUTO);
    svg_series(p, "ctrl\x01\x1f bad\xFF\xC0 end", x, y, 3, 1, 1, SVG_AUTO);
    const char *path = tmp_path("escape");
    CHECK(svg_figure_write(f, path) == 0, "write");
    svg_figure_free(f);
    char *raw = read_all(path, NULL);
    CHECK(raw && !strstr(raw, "a<b") && strstr(raw, "a&lt;b &amp; c&gt;&quot;d&quot;"),
          "escaped in the file");
    free(raw);
    doc_t d;
    CHECK(load_doc(path, &d, NULL) == 0, "well formed: %s", d.err);
    remove(path);
    int found_title = 0, found_legend = 0, found_xlabel = 0, found_ctrl = 0;
    for (size_t i = 0; i < d.n; i++) {
        const element_t *e = &d.el[i];
        if (!e->text) continue;
        if (is_class(e, "figure-title") && strcmp(e->text, nasty) == 0) found_title++;
        if (is_class(e, "legend-text") && strcmp(e->text, nasty) == 0) found_legend++;
        if (is_class(e, "xlabel") && strcmp(e->text, "time & date, s") == 0) found_xlabel++;
        if (is_class(e, "legend-text") && strcmp(e->text, "ctrl bad?? end") == 0) found_ctrl++;
    }
    CHECK(found_title == 1 && found_legend == 1 && found_xlabel == 1,
          "title %d legend %d xlabel %d", found_title, found_legend, found_xlabel);
    CHECK(found_ctrl == 1, "control bytes dropped, invalid UTF-8 replaced");
    doc_free(&d);
}

TEST(write_failures_return_minus_one)
{
    svg_figure_t *f = svg_figure_new("x", 1, 1);
    double y[2] = {0, 1};
    svg_series(svg_panel(f, 0, "p", "t, s", "y, 1"), "y", NULL, y, 2, 0, 1, SVG_AUTO);
    errno = 0;
    CHECK(svg_figure_write(f, "/nonexistent-dir-for-test/figure.svg") == -1, "bad dir");
    CHECK(errno == ENOENT, "errno %d (%s)", errno, strerror(errno));
    struct stat st;
    if (stat("/dev/full", &st) == 0) {   /* the write itself fails */
        errno = 0;
        CHECK(svg_figure_write(f, "/dev/full") == -1, "/dev/full");
        CHECK(errno == ENOSPC, "errno %d (%s)", errno, strerror(errno));
    }
    CHECK(svg_figure_write(NULL, "/tmp/x.svg") == -1 && errno == EINVAL, "NULL figure");
    CHECK(svg_figure_write(f, NULL) == -1 && errno == EINVAL, "NULL path");
    svg_figure_free(f);
}

TEST(bad_arguments_are_refused)
{
    CHECK(svg_figure_new("x", 0, 1) == NULL && errno == EINVAL, "zero columns");
    CHECK(svg_figure_new("x", 1, 17) == NULL && errno == EINVAL, "too many rows");
    svg_figure_t *f = svg_figure_new(NULL, 2, 2);
    CHECK(svg_panel(f, 4, "p", NULL, NULL) == NULL && errno == EINVAL, "index");
    CHECK(svg_panel(f, -1, "p", NULL, NULL) == NULL, "negative index");
    CHECK(svg_panel(NULL, 0, "p", NULL, NULL) == NULL, "NULL figure");
    double y[3] = {1, 2, 3};
    CHECK(svg_series(NULL, "a", NULL, y, 3, 1, 1, 0) == -1 && errno == EINVAL, "NULL panel");
    svg_panel_t *p = svg_panel(f, 0, "p", NULL, NULL);
    CHECK(svg_series(p, "a", NULL, NULL, 3, 1, 1, 0) == -1, "NULL y");
    CHECK(svg_series(p, "a", y, y, 3, 0, 1, 0) == -1, "zero x stride");
    CHECK(svg_series(p, "a", NULL, y, 3, 0, 0, 0) == -1, "zero y stride");
    CHECK(svg_series(p, "a", NULL, y, 0, 1, 1, 0) == 0, "empty series is fine");
    CHECK(svg_series(p, "b", NULL, y, 3, 1, 1, 0x7f) == 0, "odd colour: auto");
    CHECK(svg_figure_set_cell_size(f, 10, 300) == -1, "tiny cell");
    CHECK(svg_figure_set_cell_size(f, 400, 250) == 0, "cell size");
    /* Redefining a panel drops its series; untouched cells stay blank. */
    p = svg_panel(f, 0, "again", NULL, NULL);
    CHECK(p != NULL, "redefine");
    const char *path = tmp_path("args");
    CHECK(svg_figure_write(f, path) == 0, "write");
    doc_t d;
    CHECK(load_doc(path, &d, NULL) == 0, "well formed: %s", d.err);
    panel_ref_t pr[4];
    CHECK(find_panels(&d, pr, 4) == 1, "one panel drawn");
    int lines = 0;
    for (size_t i = 0; i < d.n; i++) lines += is_class(&d.el[i], "series");
    CHECK(lines == 0, "series dropped on redefine: %d", lines);
    doc_free(&d);
    remove(path);
    svg_figure_free(f);
    svg_figure_free(NULL);
}

TEST(strided_columns_of_a_row_major_log)
{
    /* Rows of (t, a, b): plotting column b against t must give the same
     * polyline as plain arrays of b and t. */
    enum { R = 30, C = 3 };
    double log[R * C], t[R], b[R];
    for (int i = 0; i < R; i++) {
        log[i * C + 0] = t[i] = 0.1 * i;
        log[i * C + 1] = 100.0 + i;
        log[i * C + 2] = b[i] = cos(0.3 * i);
    }
    char *files[2];
    for (int k = 0; k < 2; k++) {
        svg_figure_t *f = svg_figure_new(NULL, 1, 1);
        svg_panel_t *p = svg_panel(f, 0, "b", "time, s", "b, 1");
        if (k == 0) svg_series(p, "b", &log[0], &log[2], R, C, C, SVG_AUTO);
        else svg_series(p, "b", t, b, R, 1, 1, SVG_AUTO);
        const char *path = tmp_path(k ? "stride1" : "stride0");
        CHECK(svg_figure_write(f, path) == 0, "write");
        svg_figure_free(f);
        files[k] = read_all(path, NULL);
        remove(path);
    }
    CHECK(files[0] && files[1] && strcmp(files[0], files[1]) == 0, "same figure");
    free(files[0]);
    free(files[1]);
}

int main(void)
{
    RUN(ticks_hand_cases);
    RUN(ticks_properties_many_ranges);
    RUN(auto_range_degenerate_and_margin);
    RUN(tick_labels_without_float_noise);
    RUN(sample_figure_is_well_formed);
    RUN(polyline_maps_data_linearly_into_the_box);
    RUN(nan_and_inf_split_the_line);
    RUN(lone_points_and_joined_gaps);
    RUN(long_series_is_decimated_without_losing_peaks);
    RUN(fixed_limits_clip_lines_at_the_box);
    RUN(equal_aspect_keeps_circles_round);
    RUN(legend_avoids_the_lines);
    RUN(text_is_escaped_for_xml);
    RUN(write_failures_return_minus_one);
    RUN(bad_arguments_are_refused);
    RUN(strided_columns_of_a_row_major_log);
    TEST_MAIN_END();
}
