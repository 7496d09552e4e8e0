/* model/airframe.c - the one parser of the airframe file (DESIGN.md section 4).
 *
 * Line-oriented: `key value...`, `#` starts a comment, SI units. A table maps
 * each key to its field and its number of values. Every fault is refused with
 * its line and what was expected; the result is built in a local copy and only
 * copied out when the whole file is valid, so a refused file changes nothing.
 * Numbers are read by our own strict decimal reader (no locale, no strtod),
 * which gives the same double on the host and on the target. */
#include <stdint.h>
#include <string.h>
#include "model/airframe.h"

#define AF_LINE_MAX 256
#define AF_TOKENS_MAX 12

typedef enum { V_NUM, V_INT, V_WORD } val_kind_t;

typedef struct {
    const char *key;
    val_kind_t kind;
    int count;          /* values after the key (rotor: 7 or 10, handled apart) */
    int required;
    size_t offset;      /* of the first double/int in airframe_t */
    double lo, hi;      /* allowed range (inclusive unless noted in check_ranges) */
} key_spec_t;

#define OFF(f) offsetof(airframe_t, f)
static const key_spec_t KEYS[] = {
    {"name", V_WORD, 1, 1, OFF(name), 0, 0},
    {"mass", V_NUM, 1, 1, OFF(mass_kg), 1e-6, 1e6},
    {"inertia", V_NUM, 6, 1, OFF(inertia_kg_m2), -1e6, 1e6},
    {"c_lift", V_NUM, 1, 1, OFF(c_lift), 1e-15, 1e3},
    {"kappa", V_NUM, 1, 1, OFF(kappa_m), 0, 10},
    {"k_t", V_NUM, 1, 1, OFF(k_t), 1e-9, 100},
    {"r_motor", V_NUM, 1, 1, OFF(r_motor_ohm), 1e-9, 1e4},
    {"j_rotor", V_NUM, 1, 1, OFF(j_rotor_kg_m2), 1e-15, 1e3},
    {"vcc", V_NUM, 1, 1, OFF(vcc_v), 1e-3, 1e4},
    {"rotor", V_NUM, 7, 1, 0, -1e3, 1e3},
    {"duty_min", V_NUM, 1, 0, OFF(duty_min), 0, 0.99},
    {"duty_max", V_NUM, 1, 0, OFF(duty_max), 0.01, 1},
    {"esc_protocol", V_WORD, 1, 0, OFF(esc_protocol), 0, 0},
    {"pwm_min_us", V_NUM, 1, 0, OFF(pwm_min_us), 1, 1e5},
    {"pwm_max_us", V_NUM, 1, 0, OFF(pwm_max_us), 1, 1e5},
    {"esc_frame_hz", V_NUM, 1, 0, OFF(esc_frame_hz), 0, 1e5},
    {"esc_telemetry", V_WORD, 1, 0, OFF(esc_telemetry), 0, 0},
    {"motor_poles", V_INT, 1, 0, OFF(motor_poles), 2, 100},
    {"alloc_weights", V_NUM, 6, 0, OFF(alloc_weight), 1e-9, 1e12},
    {"battery_r", V_NUM, 1, 0, OFF(battery_r_ohm), 0, 100},
    {"esc_rate_hz", V_NUM, 1, 0, OFF(esc_rate_hz), 0, 1e6},
    {"esc_resolution", V_INT, 1, 0, OFF(esc_resolution), 0, 1000000},
    {"drag_body", V_NUM, 1, 0, OFF(drag_body_n_s_m), 0, 1e4},
    {"drag_rotor", V_NUM, 1, 0, OFF(drag_rotor_coef), 0, 1e3},
};
#define N_KEYS (sizeof KEYS / sizeof KEYS[0])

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

/* Strict decimal: [+-] digits [. digits] [(e|E) [+-] digits], at least one
 * mantissa digit, nothing after. Up to 19 significant digits are kept; the
 * value is exact-then-rounded when the mantissa and power of ten are exactly
 * representable (the common case), otherwise within a few ulp. */
static int parse_number(const char *s, double *out)
{
    static const double POW10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                     1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                     1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    int neg = 0, digits = 0, kept = 0, exp10 = 0;
    uint64_t mant = 0;
    if (*s == '+' || *s == '-') neg = (*s++ == '-');
    for (; is_digit(*s); s++, digits++) {
        if (kept < 19) {
            if (mant || *s != '0') { mant = mant * 10 + (uint64_t)(*s - '0'); kept++; }
        } else {
            exp10++;
        }
    }
    if (*s == '.') {
        s++;
        for (; is_digit(*s); s++, digits++) {
            if (kept < 19) {
                if (mant || *s != '0') { mant = mant * 10 + (uint64_t)(*s - '0'); kept++; }
                exp10--;
            }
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
    double v = (double)mant;
    if (mant != 0) {
        if (exp10 > 330 || exp10 < -345) return -2;
        if (mant < (1ull << 53) && exp10 >= -22 && exp10 <= 22) {
            v = exp10 >= 0 ? v * POW10[exp10] : v / POW10[-exp10];
        } else {
            for (; exp10 > 22; exp10 -= 22) v *= 1e22;
            for (; exp10 < -22; exp10 += 22) v /= 1e22;
            v = exp10 >= 0 ? v * POW10[exp10] : v / POW10[-exp10];
        }
        if (!(v - v == 0) || v == 0) return -2; /* overflow to inf, or underflow */
    }
    *out = neg ? -v : v;
    return 0;
}

static int parse_value(const char *tok, double lo, double hi, int integer, double *out,
                       int line, const char *key, af_error_t *err)
{
    char q[32];
    double v;
    int rc = parse_number(tok, &v);
    if (rc == -1) {
        set_err(err, line, key, ": expected a number, got ", quoted(q, tok));
        return -1;
    }
    if (rc == -2) {
        set_err(err, line, key, ": number out of range: ", quoted(q, tok));
        return -1;
    }
    if (integer && v != (double)(int64_t)v) {
        set_err(err, line, key, ": expected a whole number, got ", quoted(q, tok));
        return -1;
    }
    if (!(v >= lo && v <= hi)) {
        set_err(err, line, key, ": value outside its allowed range: ", quoted(q, tok));
        return -1;
    }
    *out = v;
    return 0;
}

static int normalise(double v[3])
{
    double n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if (!(n2 > 1e-18)) return -1;
    /* sqrt by Newton from a float-free start: the parser must not need libm */
    double r = n2 > 1 ? n2 : 1;
    for (int i = 0; i < 200; i++) {
        double nr = 0.5 * (r + n2 / r);
        if (nr == r) break;
        r = nr;
    }
    for (int k = 0; k < 3; k++) v[k] /= r;
    return 0;
}

static int parse_rotor(airframe_t *af, char **tok, int ntok, int line, af_error_t *err)
{
    char q[32];
    if (af->n_rotors >= AR_MAX_ROTORS) {
        set_err(err, line, "rotor: too many rotors (at most ", "12", ")");
        return -1;
    }
    if (ntok != 8 && ntok != 11) {
        set_err(err, line, "rotor: expected 'rotor px py pz kx ky kz cw|ccw [nx ny nz]'", "", "");
        return -1;
    }
    af_rotor_t r;
    memset(&r, 0, sizeof r);
    for (int k = 0; k < 3; k++) {
        if (parse_value(tok[1 + k], -1e3, 1e3, 0, &r.pos_m[k], line, "rotor position", err) ||
            parse_value(tok[4 + k], -1e3, 1e3, 0, &r.axis[k], line, "rotor axis", err))
            return -1;
    }
    if (same(tok[7], "cw")) r.spin = 1;
    else if (same(tok[7], "ccw")) r.spin = -1;
    else {
        set_err(err, line, "rotor: expected spin 'cw' or 'ccw', got ", quoted(q, tok[7]), "");
        return -1;
    }
    if (normalise(r.axis)) {
        set_err(err, line, "rotor: the thrust axis (kx ky kz) has zero length", "", "");
        return -1;
    }
    if (ntok == 11) {
        for (int k = 0; k < 3; k++)
            if (parse_value(tok[8 + k], -1e3, 1e3, 0, &r.tilt_axis[k], line, "rotor tilt axis", err))
                return -1;
        if (normalise(r.tilt_axis)) {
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
        set_err(err, line, ks->key, ": expected this many values: ", n);
        return -1;
    }
    if (ks->kind == V_WORD) {
        const char *w = tok[1];
        if (same(ks->key, "name")) {
            size_t len = strlen(w);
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
        if (same(ks->key, "esc_telemetry")) {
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
    for (int k = 0; k < ks->count; k++) {
        double v;
        if (parse_value(tok[1 + k], ks->lo, ks->hi, ks->kind == V_INT, &v, line, ks->key, err))
            return -1;
        if (ks->kind == V_INT) ((int *)(void *)((char *)af + ks->offset))[k] = (int)v;
        else ((double *)(void *)((char *)af + ks->offset))[k] = v;
    }
    if (same(ks->key, "alloc_weights")) af->has_alloc_weight = 1;
    return 0;
}

/* Positive definite by Sylvester's criterion on Eq. 5's matrix. */
static int inertia_ok(const double in[6])
{
    double a = in[0], b = in[1], c = in[2], xy = -in[3], xz = -in[4], yz = -in[5];
    double m2 = a * b - xy * xy;
    double det = a * (b * c - yz * yz) - xy * (xy * c - yz * xz) + xz * (xy * yz - b * xz);
    double scale = a > b ? a : b;
    scale = scale > c ? scale : c;
    return a > 0 && m2 > 0 && det > 1e-12 * scale * scale * scale;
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
        while (k < N_KEYS && !same(tok[0], KEYS[k].key)) k++;
        if (k == N_KEYS) {
            set_err(err, line, "unknown key ", quoted(q, tok[0]),
                    " (see README: airframe file format)");
            return -1;
        }
        if (same(tok[0], "rotor")) {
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
            const char *what = same(KEYS[k].key, "rotor") ? "no rotor line" : "missing required key ";
            set_err(err, 0, what, same(KEYS[k].key, "rotor") ? "" : quoted(q, KEYS[k].key), "");
            return -1;
        }
    }
    size_t k_inertia = 2;
    if (!inertia_ok(af.inertia_kg_m2)) {
        set_err(err, first_line[k_inertia], "inertia: the tensor (Eq. 5) is not positive definite", "", "");
        return -1;
    }
    if (!(af.duty_max > af.duty_min)) {
        set_err(err, 0, "duty_max must be greater than duty_min", "", "");
        return -1;
    }
    if (!(af.pwm_max_us > af.pwm_min_us)) {
        set_err(err, 0, "pwm_max_us must be greater than pwm_min_us", "", "");
        return -1;
    }
    if (af.motor_poles % 2) {
        set_err(err, 0, "motor_poles must be even (pole pairs x 2)", "", "");
        return -1;
    }
    *out = af;
    return 0;
#undef af
}
