/* model/airframe.c - the one parser of the airframe file (DESIGN.md section 4).
 *
 * Line-oriented: `key value...`, `#` starts a comment, SI units. A table maps
 * each key to its field and its number of values. Every fault is refused with
 * its line and what was expected; the result is built in a local copy and only
 * copied out when the whole file is valid, so a refused file changes nothing.
 * Numbers are read by our own strict decimal reader (no locale, no strtod),
 * which gives the same double on the host and on the target. The arithmetic
 * on them (decimal scaling, axis normalisation, the inertia test) is IEEE
 * binary64 done on integers (model/binary64.h): the same bits as C doubles,
 * without linking soft-float double routines into the flight image. */
#include <stdint.h>
#include <string.h>
#include "model/airframe.h"
#include "model/binary64.h"

#define AF_STR(x) #x
#define AF_XSTR(x) AF_STR(x)    /* a macro's value as a string */
#define AF_LINE_MAX 256
#define AF_TOKENS_MAX 12

typedef enum { V_NUM, V_INT, V_WORD } val_kind_t;

/* A bound is m * 10^e (b64_decimal): two bytes instead of a double. */
typedef struct {
    int8_t m, e;
} bound_t;

/* The keys: name, value kind, values after the key (rotor: 7 or 10, handled
 * apart), required, the field (first double/int) in airframe_t, allowed range
 * (inclusive). One list makes the table, the key names and an index K_<key>. */
#define OFF(f) offsetof(airframe_t, f)
#define B(m, e) {m, e}
#define AF_KEYS(X)                                                          \
    X(name, V_WORD, 1, 1, OFF(name), B(0, 0), B(0, 0))                      \
    X(mass, V_NUM, 1, 1, OFF(mass_kg), B(1, -6), B(1, 6))                   \
    X(inertia, V_NUM, 6, 1, OFF(inertia_kg_m2), B(-1, 6), B(1, 6))          \
    X(c_lift, V_NUM, 1, 1, OFF(c_lift), B(1, -15), B(1, 3))                 \
    X(kappa, V_NUM, 1, 1, OFF(kappa_m), B(0, 0), B(10, 0))                  \
    X(k_t, V_NUM, 1, 1, OFF(k_t), B(1, -9), B(100, 0))                      \
    X(r_motor, V_NUM, 1, 1, OFF(r_motor_ohm), B(1, -9), B(1, 4))            \
    X(j_rotor, V_NUM, 1, 1, OFF(j_rotor_kg_m2), B(1, -15), B(1, 3))         \
    X(vcc, V_NUM, 1, 1, OFF(vcc_v), B(1, -3), B(1, 4))                      \
    X(rotor, V_NUM, 7, 1, 0, B(-1, 3), B(1, 3))                             \
    X(duty_min, V_NUM, 1, 0, OFF(duty_min), B(0, 0), B(99, -2))             \
    X(duty_max, V_NUM, 1, 0, OFF(duty_max), B(1, -2), B(1, 0))              \
    X(esc_protocol, V_WORD, 1, 0, OFF(esc_protocol), B(0, 0), B(0, 0))      \
    X(pwm_min_us, V_NUM, 1, 0, OFF(pwm_min_us), B(1, 0), B(1, 5))           \
    X(pwm_max_us, V_NUM, 1, 0, OFF(pwm_max_us), B(1, 0), B(1, 5))           \
    X(esc_frame_hz, V_NUM, 1, 0, OFF(esc_frame_hz), B(0, 0), B(1, 5))       \
    X(esc_telemetry, V_WORD, 1, 0, OFF(esc_telemetry), B(0, 0), B(0, 0))    \
    X(motor_poles, V_INT, 1, 0, OFF(motor_poles), B(2, 0), B(100, 0))       \
    X(alloc_weights, V_NUM, 6, 0, OFF(alloc_weight), B(1, -9), B(1, 12))    \
    X(battery_r, V_NUM, 1, 0, OFF(battery_r_ohm), B(0, 0), B(100, 0))       \
    X(esc_rate_hz, V_NUM, 1, 0, OFF(esc_rate_hz), B(0, 0), B(1, 6))         \
    X(esc_resolution, V_INT, 1, 0, OFF(esc_resolution), B(0, 0), B(1, 6))   \
    X(drag_body, V_NUM, 1, 0, OFF(drag_body_n_s_m), B(0, 0), B(1, 4))       \
    X(drag_rotor, V_NUM, 1, 0, OFF(drag_rotor_coef), B(0, 0), B(1, 3))

#define KEY_INDEX(key, ...) K_##key,
enum { AF_KEYS(KEY_INDEX) N_KEYS };

/* the names packed one after the other ("name\0mass\0..."), found by offset */
#define KEY_NAME_FIELD(key, ...) char key[sizeof #key];
#define KEY_NAME_INIT(key, ...) #key,
typedef struct { AF_KEYS(KEY_NAME_FIELD) } key_names_t;
static const key_names_t KEY_NAMES = {AF_KEYS(KEY_NAME_INIT)};

typedef struct {
    uint8_t name;       /* offset in KEY_NAMES */
    uint8_t kind;       /* val_kind_t */
    uint8_t count;
    uint8_t required;
    uint16_t offset;
    bound_t lo, hi;
} key_spec_t;

#define KEY_SPEC(key, kind, count, required, offset, lo, hi) \
    {(uint8_t)offsetof(key_names_t, key), kind, count, required, (uint16_t)(offset), lo, hi},
static const key_spec_t KEYS[N_KEYS] = {AF_KEYS(KEY_SPEC)};
_Static_assert(sizeof(key_names_t) <= 0xFF, "key_spec_t.name is 8 bits");
_Static_assert(sizeof(airframe_t) <= 0xFFFF, "key_spec_t.offset is 16 bits");

static const char *key_name(const key_spec_t *ks) { return (const char *)&KEY_NAMES + ks->name; }

static const char *const ESC_NAMES[AF_ESC_PROTOCOL_COUNT] = {
    "pwm", "oneshot125", "oneshot42", "multishot", "dshot150", "dshot300", "dshot600",
};

static const char *const TELEM_NAMES[AF_ESC_TELEM_COUNT] = {"none", "bidir", "edt"};

const char *airframe_esc_protocol_name(af_esc_protocol_t p)
{
    return (unsigned)p < (unsigned)AF_ESC_PROTOCOL_COUNT ? ESC_NAMES[p] : "?";
}

const char *airframe_esc_telemetry_name(af_esc_telemetry_t t)
{
    return (unsigned)t < (unsigned)AF_ESC_TELEM_COUNT ? TELEM_NAMES[t] : "?";
}

void airframe_defaults(airframe_t *af)
{
    memset(af, 0, sizeof *af);
    af->duty_min = 0.05;            /* idle spin while armed */
    af->duty_max = 1.0;
    af->esc_protocol = AF_ESC_PWM;
    af->pwm_min_us = 1000.0;
    af->pwm_max_us = 2000.0;
    af->motor_poles = 14;           /* a common 12N14P outrunner */
}

/* ---- small text helpers (no <ctype.h>: its result depends on the locale) ---- */

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }
static int is_digit(char c) { return c >= '0' && c <= '9'; }
static int is_word_char(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || is_digit(c) || c == '_' ||
           c == '-' || c == '.';
}

/* strcmp(a, b) == 0, without linking newlib's 700-byte strcmp into the flight image */
static int same(const char *a, const char *b)
{
    while (*a && *a == *b) a++, b++;
    return *a == *b;
}

static void set_err(af_error_t *err, int line, const char *a, const char *b, const char *c)
{
    err->line = line;
    size_t n = 0, cap = sizeof err->msg - 1;
    const char *parts[3] = {a, b, c};
    for (int p = 0; p < 3; p++)
        for (const char *s = parts[p]; s && *s && n < cap; s++) err->msg[n++] = *s;
    err->msg[n] = '\0';
}

/* quote a token into buf for messages, cut at 24 chars */
static const char *quoted(char *buf, const char *tok)
{
    size_t n = 0;
    buf[n++] = '\'';
    for (; *tok && n < 25; tok++) buf[n++] = *tok;
    buf[n++] = '\'';
    buf[n] = '\0';
    return buf;
}

/* m * 10^e, the C literal's value (10^|e| is exact, so one rounding) */
static b64_t b64_decimal(bound_t b)
{
    int k = b.e < 0 ? -b.e : b.e;
    b64_t v = b64_from_u64((uint64_t)(b.m < 0 ? -b.m : b.m));
    v = b.e < 0 ? b64_div(v, b64_pow10(k)) : b64_mul(v, b64_pow10(k));
    return b.m < 0 ? b64_neg(v) : v;
}

/* Strict decimal: [+-] digits [. digits] [(e|E) [+-] digits], at least one
 * mantissa digit, nothing after. Up to 19 significant digits are kept; the
 * value is exact-then-rounded when the mantissa and power of ten are exactly
 * representable (the common case), otherwise within a few ulp: the mantissa
 * is rounded to a double, then scaled by 10^22 steps and a last 10^k, each a
 * rounded binary64 multiply or divide. */
static int parse_number(const char *s, b64_t *out)
{
    int neg = 0, digits = 0, kept = 0, exp10 = 0, frac = 0;
    uint64_t mant = 0;
    if (*s == '+' || *s == '-') neg = (*s++ == '-');
    for (;; s++) {  /* digits, at most one '.' among them */
        if (*s == '.' && !frac) { frac = 1; continue; }
        if (!is_digit(*s)) break;
        digits++;
        if (kept < 19) {
            if (mant || *s != '0') { mant = mant * 10 + (uint64_t)(*s - '0'); kept++; }
            exp10 -= frac;   /* a kept fraction digit scales the mantissa down */
        } else {
            exp10 += !frac;  /* a dropped integer digit scales it up */
        }
    }
    if (digits == 0) return -1;
    if (*s == 'e' || *s == 'E') {
        s++;
        int eneg = 0, e = 0, edigits = 0;
        if (*s == '+' || *s == '-') eneg = (*s++ == '-');
        for (; is_digit(*s); s++, edigits++)
            if (e < 100000) e = e * 10 + (*s - '0');
        if (edigits == 0) return -1;
        exp10 += eneg ? -e : e;
    }
    if (*s != '\0') return -1;
    b64_t v = b64_from_u64(mant);
    if (mant != 0) {
        if (exp10 > 330 || exp10 < -345) return -2;
        const b64_t e22 = b64_pow10(22);
        for (; exp10 > 22; exp10 -= 22) v = b64_mul(v, e22);
        for (; exp10 < -22; exp10 += 22) v = b64_div(v, e22);
        v = exp10 >= 0 ? b64_mul(v, b64_pow10(exp10)) : b64_div(v, b64_pow10(-exp10));
        if (!b64_is_finite(v) || b64_is_zero(v)) return -2; /* overflow to inf, or underflow */
    }
    *out = neg ? b64_neg(v) : v;
    return 0;
}

static int parse_value(const char *tok, b64_t lo, b64_t hi, int integer, b64_t *out,
                       int line, const char *key, af_error_t *err)
{
    char q[32];
    b64_t v;
    int rc = parse_number(tok, &v);
    if (rc == -1) {
        set_err(err, line, key, ": expected a number, got ", quoted(q, tok));
        return -1;
    }
    if (rc == -2) {
        set_err(err, line, key, ": number out of range: ", quoted(q, tok));
        return -1;
    }
    if (integer && !b64_is_int64(v)) {
        set_err(err, line, key, ": expected a whole number, got ", quoted(q, tok));
        return -1;
    }
    if (b64_lt(v, lo) || b64_lt(hi, v)) {
        set_err(err, line, key, ": value outside its allowed range: ", quoted(q, tok));
        return -1;
    }
    *out = v;
    return 0;
}

/* v /= |v|; -1 for a zero-length v */
static int normalise(b64_t v[3])
{
    b64_t n2 = b64_add(b64_add(b64_mul(v[0], v[0]), b64_mul(v[1], v[1])), b64_mul(v[2], v[2]));
    if (!b64_lt(b64_bits(1e-18), n2)) return -1;
    /* sqrt by Newton, r <- (r + n2 / r) / 2, from max(n2, 1): the parser must not need libm */
    const b64_t one = b64_bits(1.0), half = b64_bits(0.5);
    b64_t r = b64_lt(one, n2) ? n2 : one;
    for (int i = 0; i < 200; i++) {
        b64_t nr = b64_mul(half, b64_add(r, b64_div(n2, r)));
        if (nr == r) break;
        r = nr;
    }
    for (int k = 0; k < 3; k++) v[k] = b64_div(v[k], r);
    return 0;
}

/* x /= |x| (through its bits); -1 for a zero-length x */
static int normalise_vec3(double x[3])
{
    b64_t v[3] = {b64_bits(x[0]), b64_bits(x[1]), b64_bits(x[2])};
    if (normalise(v)) return -1;
    for (int k = 0; k < 3; k++) x[k] = b64_double(v[k]);
    return 0;
}

/* a rotor number: in [-1e3, 1e3] */
static int rotor_value(const char *tok, double *x, int line, const char *what, af_error_t *err)
{
    const b64_t lim = b64_bits(1e3);
    b64_t v;
    if (parse_value(tok, b64_neg(lim), lim, 0, &v, line, what, err)) return -1;
    *x = b64_double(v);
    return 0;
}

static int parse_rotor(airframe_t *af, char **tok, int ntok, int line, af_error_t *err)
{
    char q[32];
    if (af->n_rotors >= AR_MAX_ROTORS) {
        set_err(err, line, "rotor: too many rotors (at most ", AF_XSTR(AR_MAX_ROTORS), " in this build)");
        return -1;
    }
    if (ntok != 8 && ntok != 11) {
        set_err(err, line, "rotor: expected 'rotor px py pz kx ky kz cw|ccw [nx ny nz]'", "", "");
        return -1;
    }
    af_rotor_t r;
    memset(&r, 0, sizeof r);
    for (int k = 0; k < 3; k++) {
        if (rotor_value(tok[1 + k], &r.pos_m[k], line, "rotor position", err) ||
            rotor_value(tok[4 + k], &r.axis[k], line, "rotor axis", err))
            return -1;
    }
    if (same(tok[7], "cw")) r.spin = 1;
    else if (same(tok[7], "ccw")) r.spin = -1;
    else {
        set_err(err, line, "rotor: expected spin 'cw' or 'ccw', got ", quoted(q, tok[7]), "");
        return -1;
    }
    if (normalise_vec3(r.axis)) {
        set_err(err, line, "rotor: the thrust axis (kx ky kz) has zero length", "", "");
        return -1;
    }
    if (ntok == 11) {
        for (int k = 0; k < 3; k++)
            if (rotor_value(tok[8 + k], &r.tilt_axis[k], line, "rotor tilt axis", err)) return -1;
        if (normalise_vec3(r.tilt_axis)) {
            set_err(err, line, "rotor: the tilt axis (nx ny nz) has zero length", "", "");
            return -1;
        }
    }
    af->rotor[af->n_rotors++] = r;
    return 0;
}

static int parse_key(airframe_t *af, const key_spec_t *ks, char **tok, int ntok, int line,
                     af_error_t *err)
{
    char q[32];
    if (ntok - 1 != ks->count) {
        char n[2] = {(char)('0' + ks->count), 0};
        set_err(err, line, key_name(ks), ": expected this many values: ", n);
        return -1;
    }
    if (ks->kind == V_WORD) {
        const char *w = tok[1];
        if (ks == &KEYS[K_name]) {
            size_t len = 0;
            while (w[len] && len < AF_NAME_LEN) len++;
            int ok = len > 0 && len < AF_NAME_LEN;
            for (size_t i = 0; ok && i < len; i++) ok = is_word_char(w[i]);
            if (!ok) {
                set_err(err, line, "name: expected a word of letters, digits, _ - . (up to 31), got ",
                        quoted(q, w), "");
                return -1;
            }
            memcpy(af->name, w, len + 1);
            return 0;
        }
        if (ks == &KEYS[K_esc_telemetry]) {
            for (int t = 0; t < AF_ESC_TELEM_COUNT; t++)
                if (same(w, TELEM_NAMES[t])) { af->esc_telemetry = (af_esc_telemetry_t)t; return 0; }
            set_err(err, line, "esc_telemetry: expected none, bidir or edt, got ", quoted(q, w), "");
            return -1;
        }
        for (int p = 0; p < AF_ESC_PROTOCOL_COUNT; p++)
            if (same(w, ESC_NAMES[p])) { af->esc_protocol = (af_esc_protocol_t)p; return 0; }
        set_err(err, line, "esc_protocol: expected pwm, oneshot125, oneshot42, multishot, "
                "dshot150, dshot300 or dshot600, got ", quoted(q, w), "");
        return -1;
    }
    const b64_t lo = b64_decimal(ks->lo), hi = b64_decimal(ks->hi);
    for (int k = 0; k < ks->count; k++) {
        b64_t v;
        if (parse_value(tok[1 + k], lo, hi, ks->kind == V_INT, &v, line, key_name(ks), err))
            return -1;
        if (ks->kind == V_INT) ((int *)(void *)((char *)af + ks->offset))[k] = b64_to_int(v);
        else ((double *)(void *)((char *)af + ks->offset))[k] = b64_double(v);
    }
    if (ks == &KEYS[K_alloc_weights]) af->has_alloc_weight = 1;
    return 0;
}

/* Positive definite by Sylvester's criterion on Eq. 5's matrix:
 *   a > 0, a b - xy^2 > 0, det > 1e-12 max(a, b, c)^3
 * (written in binary64 ops in C's order of evaluation). */
static int inertia_ok(const double in[6])
{
    const b64_t zero = 0;
    b64_t a = b64_bits(in[0]), b = b64_bits(in[1]), c = b64_bits(in[2]);
    b64_t xy = b64_neg(b64_bits(in[3])), xz = b64_neg(b64_bits(in[4])), yz = b64_neg(b64_bits(in[5]));
    b64_t m2 = b64_sub(b64_mul(a, b), b64_mul(xy, xy));
    b64_t t1 = b64_mul(a, b64_sub(b64_mul(b, c), b64_mul(yz, yz)));
    b64_t t2 = b64_mul(xy, b64_sub(b64_mul(xy, c), b64_mul(yz, xz)));
    b64_t t3 = b64_mul(xz, b64_sub(b64_mul(xy, yz), b64_mul(b, xz)));
    b64_t det = b64_add(b64_sub(t1, t2), t3);
    b64_t scale = b64_lt(b, a) ? a : b;
    scale = b64_lt(c, scale) ? scale : c;
    b64_t bound = b64_mul(b64_mul(b64_mul(b64_bits(1e-12), scale), scale), scale);
    return b64_lt(zero, a) && b64_lt(zero, m2) && b64_lt(bound, det);
}

/* the checks on the whole airframe (after every key has its value) */
static int whole_checks(const airframe_t *a, af_error_t *err, int inertia_line)
{
    if (!inertia_ok(a->inertia_kg_m2)) {
        set_err(err, inertia_line, "inertia: the tensor (Eq. 5) is not positive definite", "", "");
        return -1;
    }
    if (!b64_lt(b64_bits(a->duty_min), b64_bits(a->duty_max))) {
        set_err(err, 0, "duty_max must be greater than duty_min", "", "");
        return -1;
    }
    if (!b64_lt(b64_bits(a->pwm_min_us), b64_bits(a->pwm_max_us))) {
        set_err(err, 0, "pwm_max_us must be greater than pwm_min_us", "", "");
        return -1;
    }
    if (a->motor_poles % 2) {
        set_err(err, 0, "motor_poles must be even (pole pairs x 2)", "", "");
        return -1;
    }
    return 0;
}

int airframe_check(const airframe_t *af, af_error_t *err)
{
    return whole_checks(af, err, 0);
}

int airframe_parse(const char *text, size_t len, airframe_t *out, af_error_t *err)
{
    airframe_t work;
    return airframe_parse_work(text, len, out, &work, err);
}

int airframe_parse_work(const char *text, size_t len, airframe_t *out, airframe_t *work,
                        af_error_t *err)
{
    airframe_t *const afp = work; /* built here, copied to *out only when valid */
#define af (*afp)
    airframe_defaults(&af);
    int first_line[N_KEYS];
    for (size_t k = 0; k < N_KEYS; k++) first_line[k] = 0;
    char q[32];

    size_t pos = 0;
    int line = 0;
    while (pos < len) {
        line++;
        char buf[AF_LINE_MAX + 1];
        size_t n = 0;
        int in_comment = 0;
        for (; pos < len && text[pos] != '\n'; pos++) {
            unsigned char c = (unsigned char)text[pos];
            if (c == '#') in_comment = 1;
            if (c != '\t' && c != '\r' && (c < 0x20 || c > 0x7e)) {
                static const char HEX[] = "0123456789abcdef";
                char hx[5] = {'0', 'x', HEX[c >> 4], HEX[c & 15], 0};
                set_err(err, line, "unexpected byte ", hx, " (not a text airframe file?)");
                return -1;
            }
            if (in_comment) continue;
            if (n >= AF_LINE_MAX) {
                set_err(err, line, "line longer than 256 characters", "", "");
                return -1;
            }
            buf[n++] = (char)c;
        }
        pos++; /* past '\n' */
        buf[n] = '\0';

        char *tok[AF_TOKENS_MAX];
        int ntok = 0;
        for (char *s = buf; *s;) {
            while (is_space(*s)) *s++ = '\0';
            if (!*s) break;
            if (ntok == AF_TOKENS_MAX) {
                set_err(err, line, "too many values on one line", "", "");
                return -1;
            }
            tok[ntok++] = s;
            while (*s && !is_space(*s)) s++;
        }
        if (ntok == 0) continue;

        size_t k = 0;
        while (k < N_KEYS && !same(tok[0], key_name(&KEYS[k]))) k++;
        if (k == N_KEYS) {
            set_err(err, line, "unknown key ", quoted(q, tok[0]),
                    " (see README: airframe file format)");
            return -1;
        }
        if (k == K_rotor) {
            if (parse_rotor(&af, tok, ntok, line, err)) return -1;
        } else {
            if (first_line[k]) {
                set_err(err, line, "duplicate key ", quoted(q, tok[0]), "");
                return -1;
            }
            if (parse_key(&af, &KEYS[k], tok, ntok, line, err)) return -1;
        }
        if (!first_line[k]) first_line[k] = line;
    }

    for (size_t k = 0; k < N_KEYS; k++) {
        if (KEYS[k].required && !first_line[k]) {
            if (k == K_rotor) set_err(err, 0, "no rotor line", "", "");
            else set_err(err, 0, "missing required key ", quoted(q, key_name(&KEYS[k])), "");
            return -1;
        }
    }
    if (whole_checks(&af, err, first_line[K_inertia])) return -1;
    *out = af;
    return 0;
#undef af
}

int airframe_check_value(const char *key, uint64_t v_bits)
{
    size_t k = 0;
    while (k < N_KEYS && !same(key, key_name(&KEYS[k]))) k++;
    if (k == N_KEYS || KEYS[k].kind == V_WORD) return -1;
    b64_t v = (b64_t)v_bits;
    if (!b64_is_finite(v)) return -1;
    if (b64_lt(v, b64_decimal(KEYS[k].lo)) || b64_lt(b64_decimal(KEYS[k].hi), v)) return -1;
    if (KEYS[k].kind == V_INT && !b64_is_int64(v)) return -1;
    return 0;
}
