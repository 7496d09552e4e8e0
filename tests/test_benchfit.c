/* tests/test_benchfit.c - `anyrotor benchfit` against independent truth:
 *  - synthetic bench logs from firmware bench mode running against the plant
 *    (host_sim/benchfit_sitl.h) with known C_L, kappa, K_t, R, J and realistic
 *    noise, timing jitter and empty cells: the parameters must come back
 *    within 1 % and inside their own (doubled) 95 % intervals;
 *  - the same log as binary link records, as an RCbenchmark export (gf, µs,
 *    electrical rpm, BOM, CRLF, quoted cells, uneven times) and as a
 *    semicolon/decimal-comma CSV with named columns;
 *  - the real Crazyflie 2.1 sweep: C_L against a fit done here in rpm and
 *    grams (a different unit path and code) and against the median of the
 *    per-row ratios; a sensible effective K_t(alpha); the loaded steady state
 *    fitting better than the unloaded Eq. 20;
 *  - malformed files refused with the file name, the line and the reason. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/airframe_file.h"
#include "host_sim/benchfit_fit.h"
#include "host_sim/benchfit_lsq.h"
#include "host_sim/benchfit_read.h"
#include "host_sim/benchfit_sitl.h"
#include "tests/harness.h"

#define PI 3.14159265358979323846

static airframe_t quad(void)
{
    airframe_t af;
    char err[256];
    if (airframe_load("firmware/airframes/quad_x.af", &af, err, sizeof err)) {
        printf("    %s\n", err);
        memset(&af, 0, sizeof af);
    }
    return af;
}

typedef struct {
    char *csv, *bin;
    size_t csv_len, bin_len;
} logs_t;

static void logs_free(logs_t *l)
{
    free(l->csv);
    free(l->bin);
    memset(l, 0, sizeof *l);
}

/* run bench mode in SITL against quad_x, battery sag on */
static int sitl(const airframe_t *af, const char *profile, uint32_t mask, int noisy, unsigned long long seed,
                int load_cell, logs_t *out)
{
    memset(out, 0, sizeof *out);
    bench_cfg_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.n_rotors = af->n_rotors;
    cfg.motor_mask = mask;
    cfg.duty_max = 1.0f;
    cfg.ramp_down_per_s = 2.0f;
    cfg.link_timeout_s = 0.5f;
    char msg[256];
    if (bf_profile_parse(profile, &cfg.profile, msg, sizeof msg)) { printf("    %s\n", msg); return -1; }
    plant_extras_t ex;
    plant_extras_parse("battery", &ex);
    bf_sitl_opts_t so;
    bf_sitl_opts_default(&so);
    so.seed = seed;
    so.load_cell = load_cell;
    if (noisy) {
        so.noise_rpm_rel = 0.005;
        so.noise_thrust_rel = so.noise_torque_rel = 0.01;
        so.noise_v_abs = 0.01;
        so.noise_i_abs = 0.02;
        so.jitter_s = 1e-4;
        so.missing_frac = 0.02;
    }
    FILE *c = open_memstream(&out->csv, &out->csv_len), *b = open_memstream(&out->bin, &out->bin_len);
    bf_sitl_summary_t sum;
    int rc = bf_sitl_run(af, &ex, &cfg, &so, c, b, &sum, msg, sizeof msg);
    fclose(c);
    fclose(b);
    if (rc) printf("    sitl: %s\n", msg);
    if (sum.final_state != BENCH_DONE) { printf("    bench ended %s\n", bench_state_name(sum.final_state)); rc = -1; }
    return rc;
}

static int parse(const char *buf, size_t len, const char *name, const bf_read_opts_t *o, bf_data_t *d)
{
    bf_err_t e;
    if (bf_read_buffer(buf, len, name, o, d, &e)) {
        printf("    read: %s\n", e.msg);
        return -1;
    }
    return 0;
}

/* the truth: within rel of the value, and inside twice the reported 95 % interval */
#define CHECK_EST(e, truth, rel)                                                                   \
    do {                                                                                           \
        CHECK((e).ok, "%s identified (%s)", #e, (e).how);                                          \
        CHECK_REL((e).value, (truth), (rel));                                                      \
        CHECK(fabs((e).value - (truth)) <= 2 * (e).ci95, "%s: truth %.6g outside 2 x CI %.3g of %.6g", \
              #e, (double)(truth), (e).ci95, (e).value);                                           \
        CHECK((e).ci95 > 0 && (e).ci95 < (rel) * fabs(e.value), "%s: CI %.3g not in (0, %g of value)", \
              #e, (e).ci95, (double)(rel));                                                        \
    } while (0)

TEST(lsq_against_closed_form)
{
    /* simple regression y = a + b x: the slope's variance is sigma^2 / Sxx */
    double x[9], y[9], a[18];
    const double e[9] = {0.3, -0.1, 0.2, -0.4, 0.1, 0.0, -0.2, 0.25, -0.15};
    double sx = 0, sy = 0;
    for (int i = 0; i < 9; i++) {
        x[i] = i * 1.5;
        y[i] = 3 + 2 * x[i] + e[i];
        a[2 * i] = 1;
        a[2 * i + 1] = x[i];
        sx += x[i];
        sy += y[i];
    }
    double mx = sx / 9, my = sy / 9, sxx = 0, sxy = 0;
    for (int i = 0; i < 9; i++) { sxx += (x[i] - mx) * (x[i] - mx); sxy += (x[i] - mx) * (y[i] - my); }
    double b = sxy / sxx, a0 = my - b * mx, ssr = 0;
    for (int i = 0; i < 9; i++) ssr += pow(y[i] - a0 - b * x[i], 2);
    bf_lsq_t ls;
    CHECK(bf_lsq_solve(a, y, 9, 2, &ls) == 0, "solves");
    CHECK_REL(ls.x[1], b, 1e-12);
    CHECK_REL(ls.x[0], a0, 1e-12);
    CHECK_REL(ls.cov[1][1], ssr / 7 / sxx, 1e-10);
    CHECK_REL(ls.ci95[1], 2.365 * sqrt(ssr / 7 / sxx), 1e-10); /* t(0.975, 7) = 2.365 */
    CHECK_REL(ls.rms, sqrt(ssr / 9), 1e-12);
    /* dependent columns and too few rows are refused */
    double dep[6] = {1, 2, 2, 4, 3, 6}, yy[3] = {1, 2, 3};
    CHECK(bf_lsq_solve(dep, yy, 3, 2, &ls) == -2, "dependent columns");
    CHECK(bf_lsq_solve(dep, yy, 2, 2, &ls) == -1, "n <= p");
    /* noise growing with x: the slope's variance is at least White's HC1
     * sum x^2 e^2 / (sum x^2)^2 * n/(n-1), computed here by hand */
    double hx[10], hy[10], sxx1 = 0, sx2e2 = 0, se2 = 0;
    for (int i = 0; i < 10; i++) {
        hx[i] = i + 1;
        double err = ((i % 3) - 1) * 0.02 * hx[i] * hx[i] + (i == 9 ? 0.5 : 0);
        hy[i] = 4 * hx[i] + err;
    }
    double slope = 0;
    for (int i = 0; i < 10; i++) { sxx1 += hx[i] * hx[i]; slope += hx[i] * hy[i]; }
    slope /= sxx1;
    for (int i = 0; i < 10; i++) {
        double e1 = hy[i] - slope * hx[i];
        sx2e2 += hx[i] * hx[i] * e1 * e1;
        se2 += e1 * e1;
    }
    double v_classic = se2 / 9 / sxx1, v_hc = sx2e2 / (sxx1 * sxx1) * 10.0 / 9.0;
    CHECK(v_hc > v_classic, "the case is heteroscedastic (%g vs %g)", v_hc, v_classic);
    CHECK(bf_lsq_solve(hx, hy, 10, 1, &ls) == 0, "solves");
    CHECK_REL(ls.x[0], slope, 1e-12);
    CHECK_REL(ls.cov[0][0], v_hc, 1e-9);
    CHECK_NEAR(bf_t975(10), 2.228, 1e-9);
    CHECK_NEAR(bf_t975(31), 2.040, 2e-3);  /* tables: 2.0395 */
    CHECK_NEAR(bf_t975(120), 1.980, 1e-3);
    CHECK_NEAR(bf_t975(1e9), 1.95996, 1e-4);
}

TEST(synthetic_recovery_within_1pc)
{
    airframe_t af = quad();
    logs_t l;
    CHECK(sitl(&af, "identify", 0x1, 1, 7, 1, &l) == 0, "sitl");
    bf_read_opts_t ro;
    bf_read_opts_default(&ro);
    bf_data_t d;
    if (parse(l.csv, l.csv_len, "sitl.csv", &ro, &d)) { logs_free(&l); CHECK(0, "parse"); return; }
    CHECK(strcmp(d.layout, "anyrotor bench log") == 0 && d.poles == 14, "layout %s poles %d", d.layout, d.poles);
    bf_fit_opts_t fo;
    bf_fit_opts_default(&fo);
    fo.hover_thrust_n = af.mass_kg * AR_GRAVITY_M_S2 / af.n_rotors;
    bf_result_t r;
    CHECK(bf_fit(&d, &fo, &r) == 0, "fit");
    double c2 = af.r_motor_ohm / af.k_t * af.kappa_m * af.c_lift;
    CHECK_EST(r.c_lift, af.c_lift, 0.01);
    CHECK_EST(r.kappa, af.kappa_m, 0.01);
    CHECK_EST(r.k_t, af.k_t, 0.01);
    CHECK_EST(r.c2, c2, 0.02);
    CHECK_EST(r.r_motor, af.r_motor_ohm, 0.01);
    CHECK_EST(r.j_rotor, af.j_rotor_kg_m2, 0.01);
    /* the hover time constant against the truth's J / (K_t^2/R + 2 kappa C_L phi) by hand */
    double phi_h = sqrt(fo.hover_thrust_n / af.c_lift);
    double tau = af.j_rotor_kg_m2 / (af.k_t * af.k_t / af.r_motor_ohm + 2 * af.kappa_m * af.c_lift * phi_h);
    CHECK_EST(r.tau_hover, tau, 0.01);
    /* the measured 63 % times agree with the fitted model's at the same samples */
    int n_big = 0;
    for (int i = 0; i < r.n_steps; i++) {
        const bf_step_t *s = &r.step[i];
        if (!isfinite(s->t63_meas_s) || fabs(s->duty1 - s->duty0) < 0.15) continue;
        n_big++;
        CHECK_REL(s->t63_meas_s, s->t63_model_s, 0.06);
        CHECK(s->t63_meas_s > 0.5 * s->tau_lin_s && s->t63_meas_s < 2 * s->tau_lin_s, "t63 %.4g vs tau %.4g",
              s->t63_meas_s, s->tau_lin_s);
    }
    CHECK(n_big >= 6, "big steps with a measured 63 %% time: %d", n_big);
    /* the unloaded reading Vcc alpha / phi grows with duty, as the load bends it */
    CHECK(r.n_bins >= 5 && r.bin[r.n_bins - 1].kt_eff_mean > r.bin[0].kt_eff_mean * 1.05,
          "effective K_t grows: %g -> %g", r.bin[0].kt_eff_mean, r.bin[r.n_bins - 1].kt_eff_mean);
    for (int i = 0; i < r.n_bins; i++) CHECK_REL(r.bin[i].kt_loaded, r.bin[i].kt_eff_mean, 2e-3);
    printf("    recovery: C_L %+.3f%% kappa %+.3f%% K_t %+.3f%% R %+.3f%% J %+.3f%% tau_hover %+.3f%%\n",
           100 * (r.c_lift.value / af.c_lift - 1), 100 * (r.kappa.value / af.kappa_m - 1),
           100 * (r.k_t.value / af.k_t - 1), 100 * (r.r_motor.value / af.r_motor_ohm - 1),
           100 * (r.j_rotor.value / af.j_rotor_kg_m2 - 1), 100 * (r.tau_hover.value / tau - 1));
    bf_result_free(&r);

    /* the binary records of the same run (no load cell on the link) */
    bf_data_t db;
    CHECK(bf_read_buffer(l.bin, l.bin_len, "sitl.bin", &ro, &db, &(bf_err_t){{0}}) != 0, "records need --poles");
    ro.poles = 14;
    if (parse(l.bin, l.bin_len, "sitl.bin", &ro, &db) == 0) {
        CHECK(db.n == d.n, "one row per record: %zu vs %zu", db.n, d.n);
        CHECK(!db.has_thrust && !db.has_torque && db.has_current && db.has_vcc, "what the link carries");
        CHECK(bf_fit(&db, &fo, &r) == 0, "fit records");
        CHECK_EST(r.k_t, af.k_t, 0.01);
        CHECK_EST(r.r_motor, af.r_motor_ohm, 0.01);
        CHECK_EST(r.j_rotor, af.j_rotor_kg_m2, 0.01);
        CHECK(!r.c_lift.ok && !r.kappa_final.ok, "C_L and kappa not identifiable without a load cell");
        CHECK(strstr(r.kappa_final.how, "not identifiable") != NULL, "says why: %s", r.kappa_final.how);
        bf_result_free(&r);
        bf_data_free(&db);
    }
    /* junk between records and one corrupted record: resynchronised, one row lost */
    size_t n_junk = 7;
    char *mangled = malloc(l.bin_len + n_junk);
    if (mangled && l.bin_len > 200) {
        memcpy(mangled, l.bin, 100);
        memcpy(mangled + 100, "\xA5\x42junk", n_junk);
        memcpy(mangled + 100 + n_junk, l.bin + 100, l.bin_len - 100);
        mangled[100 + n_junk + 36 * 3 + 20] ^= 0x55; /* inside a record: its CRC fails */
        if (parse(mangled, l.bin_len + n_junk, "mangled.bin", &ro, &db) == 0) {
            CHECK(db.n == d.n - 2, "rows %zu, want %zu (the record cut by the junk and the corrupted one)",
                  db.n, d.n - 2);
            CHECK(strstr(db.notes, "skipped") != NULL && strstr(db.notes, "lost") != NULL, "notes: %s", db.notes);
            bf_data_free(&db);
        }
    }
    free(mangled);
    bf_data_free(&d);
    logs_free(&l);
}

TEST(multi_motor_sweep)
{
    airframe_t af = quad();
    logs_t l;
    CHECK(sitl(&af, "step:0.2:0.6,step:0.4:0.6,step:0.6:0.6,step:0.8:0.6", 0xF, 1, 3, 1, &l) == 0, "sitl");
    bf_read_opts_t ro;
    bf_read_opts_default(&ro);
    bf_data_t d;
    if (parse(l.csv, l.csv_len, "all.csv", &ro, &d) == 0) {
        CHECK(d.n_motors == 4, "four speed columns: %d", d.n_motors);
        bf_fit_opts_t fo;
        bf_fit_opts_default(&fo);
        fo.step_min = 2; /* no transient fit here: steady fits of a 4-motor log */
        bf_result_t r;
        CHECK(bf_fit(&d, &fo, &r) == 0, "fit");
        CHECK_REL(r.c_lift.value, af.c_lift, 0.01);   /* thrust of all four against sum phi^2 */
        CHECK_REL(r.kappa.value, af.kappa_m, 0.01);
        CHECK_REL(r.k_t.value, af.k_t, 0.01);
        CHECK_REL(r.r_motor.value, af.r_motor_ohm, 0.03); /* 4 holds only */
        CHECK(!r.theta.ok, "no steps of >= 2");
        bf_result_free(&r);
        bf_data_free(&d);
    }
    logs_free(&l);
}

/* ---- the same physics as an RCbenchmark export ---- */

/* rows of the SITL log: t_s,state,duty,vbat_v,current_a,erpm1,thrust_n,torque_nm */
typedef struct {
    double t, duty, v, i, erpm, f, q;
} row_t;

static size_t sitl_rows(const char *csv, row_t **out)
{
    size_t cap = 1 << 15, n = 0;
    row_t *r = malloc(cap * sizeof *r);
    const char *s = csv;
    while (r && (s = strchr(s, '\n'))) {
        s++;
        if (*s < '0' || *s > '9') continue;
        row_t x;
        int st;
        double *f[7] = {&x.t, &x.duty, &x.v, &x.i, &x.erpm, &x.f, &x.q};
        const char *p = s;
        for (int k = 0; k < 8; k++) {
            char *end;
            double v = (*p == ',' || *p == '\n' || *p == '\r') ? NAN : strtod(p, &end); /* empty cell: NaN */
            if (!isnan(v) && end == p) v = NAN;
            if (k == 1) st = (int)v;
            else *f[k < 1 ? 0 : k - 1] = v;
            p = strchr(p, k < 7 ? ',' : '\n');
            if (!p) break;
            p++;
        }
        (void)st;
        if (n == cap) {
            cap *= 2;
            row_t *nr = realloc(r, cap * sizeof *r);
            if (!nr) break;
            r = nr;
        }
        r[n++] = x;
    }
    *out = r;
    return n;
}

static void put_num(FILE *f, double v, int comma)
{
    char b[48];
    if (!isfinite(v)) return;
    snprintf(b, sizeof b, "%.8g", v);
    if (comma)
        for (char *p = b; *p; p++)
            if (*p == '.') *p = ',';
    fputs(b, f);
}

TEST(rcbenchmark_export)
{
    airframe_t af = quad();
    logs_t l;
    CHECK(sitl(&af, "steps", 0x1, 1, 11, 1, &l) == 0, "sitl");
    row_t *rows = NULL;
    size_t n = sitl_rows(l.csv, &rows);
    CHECK(n > 10000, "rows %zu", n);
    for (int variant = 0; variant < 2; variant++) {
        /* variant 0: RCbenchmark as exported (BOM, CRLF, comma, trailing empty header cell);
         * variant 1: a European export (semicolons, decimal commas, quoted cells) */
        char *buf = NULL;
        size_t len = 0;
        FILE *f = open_memstream(&buf, &len);
        const char sep = variant ? ';' : ',';
        const char *eol = variant ? "\n" : "\r\n";
        fputs("\xEF\xBB\xBF", f);
        const char *hdr[] = {"Time (s)", "ESC signal (\xC2\xB5s)", "Servo 1 (\xC2\xB5s)", "AccX (g)",
                             "Torque (N\xC2\xB7m)", "Thrust (gf)", "Voltage (V)", "Current (A)",
                             "Motor Electrical Speed (RPM)", "Motor Optical Speed (RPM)",
                             "Electrical Power (W)", "App message"};
        for (size_t h = 0; h < sizeof hdr / sizeof hdr[0]; h++)
            fprintf(f, variant ? "\"%s\"%c" : "%s%c", hdr[h], sep);
        fputs(eol, f);
        /* rows at uneven times, 7..13 loops apart, always including the loop where the
         * duty changes (a logger that samples on command changes) */
        unsigned long long g = 12345;
        size_t k = 0;
        while (k < n) {
            const row_t *x = &rows[k];
            put_num(f, x->t, variant);
            fputc(sep, f);
            put_num(f, 1000 + 1000 * x->duty, variant);            /* pulse for duty 0..1 */
            fprintf(f, "%c1500%c0.01%c", sep, sep, sep);
            put_num(f, -x->q, variant);                             /* this stand logs torque negative */
            fputc(sep, f);
            put_num(f, x->f / (AR_GRAVITY_M_S2 * 1e-3), variant);   /* gf */
            fputc(sep, f);
            put_num(f, x->v, variant);
            fputc(sep, f);
            put_num(f, x->i, variant);
            fputc(sep, f);
            put_num(f, x->erpm, variant);                           /* electrical: needs --poles */
            fprintf(f, "%c%c", sep, sep);                           /* optical: empty */
            put_num(f, x->v * x->i, variant);
            fprintf(f, variant ? "%c\"ok; fine\"%s" : "%c%s", sep, eol);
            g = g * 6364136223846793005ull + 1442695040888963407ull;
            size_t next = k + 7 + (size_t)((g >> 33) % 7);
            for (size_t j = k + 1; j < next && j < n; j++)
                if (fabs(rows[j].duty - rows[j - 1].duty) > 1e-9) { next = j; break; }
            k = next;
        }
        fclose(f);
        bf_read_opts_t ro;
        bf_read_opts_default(&ro);
        bf_data_t d;
        bf_err_t e;
        CHECK(bf_read_buffer(buf, len, "rcb.csv", &ro, &d, &e) != 0 && strstr(e.msg, "--poles") &&
                  strncmp(e.msg, "rcb.csv:1:", 10) == 0,
              "electrical rpm without --poles refused: %s", e.msg);
        ro.poles = 14;
        if (parse(buf, len, "rcb.csv", &ro, &d) == 0) {
            CHECK(strcmp(d.layout, "rcbenchmark/tyto export") == 0, "layout %s", d.layout);
            CHECK(d.n > 1000 && d.n < n / 5, "decimated rows %zu", d.n);
            bf_fit_opts_t fo;
            bf_fit_opts_default(&fo);
            bf_result_t r;
            CHECK(bf_fit(&d, &fo, &r) == 0, "fit");
            CHECK_REL(r.c_lift.value, af.c_lift, 0.01);
            CHECK_REL(r.kappa.value, af.kappa_m, 0.01);
            CHECK(strstr(r.kappa.how, "negative sign") != NULL, "torque sign noted: %s", r.kappa.how);
            CHECK_REL(r.k_t.value, af.k_t, 0.01);
            CHECK_REL(r.r_motor.value, af.r_motor_ohm, 0.02);
            /* ~100 Hz rows, 2.5 per time constant: J still from the ODE through the samples */
            CHECK(r.j_rotor.ok, "J: %s", r.j_rotor.how);
            CHECK_REL(r.j_rotor.value, af.j_rotor_kg_m2, 0.02);
            bf_result_free(&r);
            bf_data_free(&d);
        }
        free(buf);
    }
    free(rows);
    logs_free(&l);
}

TEST(input_delay_fit)
{
    /* log each command 6 ms before it reaches the motor: --fit-delay finds the
     * 6 ms and the right J; without it J comes out wrong */
    airframe_t af = quad();
    logs_t l;
    CHECK(sitl(&af, "steps", 0x1, 1, 5, 0, &l) == 0, "sitl");
    row_t *rows = NULL;
    size_t n = sitl_rows(l.csv, &rows);
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    fprintf(f, "time (s),duty,erpm,voltage (V),current (A)\n");
    const size_t lead = 6;
    for (size_t k = 0; k + lead < n; k++)
        fprintf(f, "%.6f,%.7g,%.9g,%.9g,%.9g\n", rows[k].t, rows[k + lead].duty, rows[k].erpm, rows[k].v, rows[k].i);
    fclose(f);
    bf_read_opts_t ro;
    bf_read_opts_default(&ro);
    ro.poles = 14;
    bf_data_t d;
    if (parse(buf, len, "lead.csv", &ro, &d) == 0) {
        bf_fit_opts_t fo;
        bf_fit_opts_default(&fo);
        bf_result_t r;
        bf_fit(&d, &fo, &r);
        CHECK(r.j_rotor.ok && fabs(r.j_rotor.value / af.j_rotor_kg_m2 - 1) > 0.05, "no delay: J %g off",
              r.j_rotor.value);
        bf_result_free(&r);
        fo.fit_delay = 1;
        bf_fit(&d, &fo, &r);
        CHECK(r.delay.ok, "delay fitted");
        CHECK_NEAR(r.delay.value, lead * 1e-3, 1e-4);
        CHECK(fabs(r.delay.value - lead * 1e-3) <= 2 * r.delay.ci95, "delay CI %g", r.delay.ci95);
        CHECK_REL(r.j_rotor.value, af.j_rotor_kg_m2, 0.01);
        bf_result_free(&r);
        bf_data_free(&d);
    }
    free(buf);
    free(rows);
    logs_free(&l);
}

/* ---- a plain CSV written from the closed forms ---- */

TEST(named_columns_exact)
{
    /* steady rows from the truth: thrust C_L phi^2, torque kappa thrust, duty from the
     * loaded steady state, current alpha (Vcc alpha - K_t phi) / R + i0 */
    const double cl = 1.2e-7, kap = 0.011, kt = 0.003, rr = 0.25, vcc = 7.4, i0 = 0.12;
    const double c2 = rr / kt * kap * cl;
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    fprintf(f, "# a hand-made sweep\n\"throttle (%%)\";\"rpm\";\"thrust (mN)\";\"torque (N.m)\";\"voltage\";"
               "\"current (mA)\";\"note\"\r\n");
    for (int i = 1; i <= 12; i++) {
        double phi = 150.0 * i;
        double duty = (kt * phi + c2 * phi * phi) / vcc;
        double cur = duty * (vcc * duty - kt * phi) / rr + i0;
        char line[256];
        snprintf(line, sizeof line, "%.12g;%.12g;%.12g;%.12g;%.12g;%.12g;\"row %d; ok\"\r\n", 100 * duty,
                 phi * 60 / (2 * PI), 1e3 * cl * phi * phi, kap * cl * phi * phi, vcc, 1e3 * cur, i);
        for (char *p = line; *p && *p != '"'; p++)
            if (*p == '.') *p = ',';
        fputs(line, f);
    }
    fclose(f);
    bf_read_opts_t ro;
    bf_read_opts_default(&ro);
    bf_data_t d;
    if (parse(buf, len, "plain.csv", &ro, &d) == 0) {
        CHECK(d.n == 12 && !d.has_time, "rows %zu", d.n);
        bf_fit_opts_t fo;
        bf_fit_opts_default(&fo);
        bf_result_t r;
        CHECK(bf_fit(&d, &fo, &r) == 0, "fit");
        CHECK_REL(r.c_lift.value, cl, 1e-9);
        CHECK_REL(r.kappa.value, kap, 1e-9);
        CHECK_REL(r.k_t.value, kt, 1e-7);
        CHECK_REL(r.c2.value, c2, 1e-6);
        CHECK_REL(r.r_current.value, rr, 1e-6);
        CHECK_REL(r.i0_a.value, i0, 1e-6);
        CHECK_REL(r.k_t_current.value, kt, 1e-6);
        /* the Eq. 20 table by hand: Vcc alpha / phi per row */
        for (int b = 0; b < r.n_bins; b++) {
            double phi = r.bin[b].phi_mean;
            CHECK_REL(r.bin[b].kt_eff_mean, kt + c2 * phi, 1e-6); /* one row per bin here */
        }
        bf_result_free(&r);
        bf_data_free(&d);
    }
    free(buf);
}

TEST(tare_modes)
{
    /* thrust read with a -0.02 N tare: through the origin is biased, zero/fit are not */
    const double cl = 2e-8;
    char text[4096];
    size_t o = (size_t)snprintf(text, sizeof text, "rpm,thrust (N)\n0,-0.02\n0,-0.02\n");
    for (int i = 1; i <= 20; i++) {
        double phi = 100.0 * i;
        o += (size_t)snprintf(text + o, sizeof text - o, "%.10g,%.10g\n", phi * 60 / (2 * PI), cl * phi * phi - 0.02);
    }
    bf_read_opts_t ro;
    bf_read_opts_default(&ro);
    bf_data_t d;
    if (parse(text, o, "tare.csv", &ro, &d) == 0) {
        bf_fit_opts_t fo;
        bf_fit_opts_default(&fo);
        bf_result_t r;
        for (int t = 0; t < 3; t++) {
            fo.tare = (bf_tare_t)t;
            bf_fit(&d, &fo, &r);
            if (t == 0) CHECK(fabs(r.c_lift.value / cl - 1) > 0.01, "no tare: biased (%g)", r.c_lift.value);
            else CHECK_REL(r.c_lift.value, cl, 1e-9);
            if (t == 2) CHECK_NEAR(r.thrust_offset.value, -0.02, 1e-12);
            CHECK(!r.k_t.ok && strstr(r.k_t.how, "duty"), "no duty: K_t %s", r.k_t.how);
            bf_result_free(&r);
        }
        bf_data_free(&d);
    }
}

/* ---- the real Crazyflie sweep ---- */

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) { free(b); b = NULL; }
    fclose(f);
    if (b) { b[n] = '\0'; *len = (size_t)n; }
    return b;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

TEST(crazyflie_real_sweep)
{
    const char *path = "tests/data/crazyflie21/cf2.1-stock-prop.csv";
    size_t len = 0;
    char *text = slurp(path, &len);
    CHECK(text != NULL, "cannot read %s (run from the repository root)", path);
    if (!text) return;
    bf_read_opts_t ro;
    bf_read_opts_default(&ro);
    bf_data_t d;
    if (parse(text, len, path, &ro, &d)) { free(text); return; }
    CHECK(strcmp(d.layout, "crazyflie thrust stand") == 0 && d.n_motors == 4, "layout %s", d.layout);
    bf_fit_opts_t fo;
    bf_fit_opts_default(&fo);
    fo.hover_thrust_n = 0.0277 * AR_GRAVITY_M_S2 / 4; /* a 27.7 g Crazyflie */
    bf_result_t r;
    CHECK(bf_fit(&d, &fo, &r) == 0, "fit");

    /* the independent check: the file read here with sscanf, C in g per rpm^2 */
    double s_ws = 0, s_ss = 0, ratio[4096];
    int n_ratio = 0, n_rows = 0;
    double uk_num = 0, uk_den = 0; /* the unloaded Eq. 20: Vcc alpha = K phi */
    double ld[3][3] = {{0}}, lr[3] = {0}; /* loaded: normal equations in (phi, phi^2) */
    const char *s = strchr(text, '\n');
    while (s && *++s) {
        double w, pwm, vb, rpm[4], v, i, p;
        if (sscanf(s, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &w, &pwm, &vb, &rpm[0], &rpm[1], &rpm[2],
                   &rpm[3], &v, &i, &p) == 10) {
            n_rows++;
            double ss = 0;
            for (int m = 0; m < 4; m++) ss += rpm[m] * rpm[m];
            s_ws += w * ss;
            s_ss += ss * ss;
            if (w > 5 && n_ratio < 4096) ratio[n_ratio++] = w / ss;
            for (int m = 0; m < 4; m++) {
                double phi = rpm[m] * 2 * PI / 60, y = vb * pwm / 65535;
                if (!(phi > 0 && pwm > 0)) continue;
                uk_num += y * phi;
                uk_den += phi * phi;
                double x[2] = {phi, phi * phi};
                for (int a = 0; a < 2; a++) {
                    for (int b = 0; b < 2; b++) ld[a][b] += x[a] * x[b];
                    lr[a] += x[a] * y;
                }
            }
        }
        s = strchr(s, '\n');
    }
    CHECK(n_rows == 2573 && (size_t)n_rows == d.n, "rows %d / %zu", n_rows, d.n);
    /* grams-force per rpm^2 of all four rotors -> N per (rad/s)^2 per rotor */
    double c_g_rpm = s_ws / s_ss;
    double cl_direct = c_g_rpm * AR_GRAVITY_M_S2 * 1e-3 * pow(60 / (2 * PI), 2);
    CHECK_REL(r.c_lift.value, cl_direct, 1e-9);
    qsort(ratio, (size_t)n_ratio, sizeof ratio[0], cmp_d);
    double cl_median = ratio[n_ratio / 2] * AR_GRAVITY_M_S2 * 1e-3 * pow(60 / (2 * PI), 2);
    CHECK_REL(r.c_lift.value, cl_median, 0.05);
    CHECK(r.c_lift.value > 1.9e-8 && r.c_lift.value < 2.2e-8, "C_L %g in the expected 1.9e-8..2.2e-8",
          r.c_lift.value);
    /* the loaded steady state: the 2x2 normal equations solved by Cramer here */
    double det = ld[0][0] * ld[1][1] - ld[0][1] * ld[1][0];
    double kt = (lr[0] * ld[1][1] - ld[0][1] * lr[1]) / det, c2 = (ld[0][0] * lr[1] - ld[1][0] * lr[0]) / det;
    CHECK_REL(r.k_t.value, kt, 1e-6);
    CHECK_REL(r.c2.value, c2, 1e-5);
    /* ... which fits better than one K_t without the load */
    double k_unloaded = uk_num / uk_den, sse_u = 0, sse_l = 0;
    s = strchr(text, '\n');
    while (s && *++s) {
        double w, pwm, vb, rpm[4];
        if (sscanf(s, "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &w, &pwm, &vb, &rpm[0], &rpm[1], &rpm[2], &rpm[3]) == 7)
            for (int m = 0; m < 4; m++) {
                double phi = rpm[m] * 2 * PI / 60, y = vb * pwm / 65535;
                if (!(phi > 0 && pwm > 0)) continue;
                sse_u += pow(y - k_unloaded * phi, 2);
                sse_l += pow(y - kt * phi - c2 * phi * phi, 2);
            }
        s = strchr(s, '\n');
    }
    CHECK(sse_l < 0.8 * sse_u, "loaded SSE %g vs unloaded %g", sse_l, sse_u);
    /* a sensible effective K_t(alpha): 0.6e-3..1.5e-3 V s/rad above 20 % duty, rising with duty
     * up to 60 %, and the loaded fit's K_t below the high-duty reading */
    int checked = 0;
    double prev = 0;
    for (int b = 0; b < r.n_bins; b++) {
        const bf_bin_t *bin = &r.bin[b];
        if (bin->duty_lo < 0.2 - 1e-9) continue;
        CHECK(bin->kt_eff_mean > 6e-4 && bin->kt_eff_mean < 1.5e-3, "bin %.2f: %g", bin->duty_lo, bin->kt_eff_mean);
        if (bin->duty_hi <= 0.6 + 1e-9) {
            CHECK(bin->kt_eff_mean > prev, "K_t(alpha) rises at %.2f", bin->duty_lo);
            prev = bin->kt_eff_mean;
        }
        checked++;
    }
    CHECK(checked >= 15, "bins above 20 %%: %d", checked);
    CHECK(r.k_t.value < r.bin[r.n_bins - 1].kt_eff_mean, "K_t %g below the unloaded top reading %g",
          r.k_t.value, r.bin[r.n_bins - 1].kt_eff_mean);
    CHECK(!r.theta.ok && !r.j_rotor.ok, "no transients in a sweep");
    printf("    crazyflie: C_L %.5g (direct %.5g, median %.5g) K_t %.5g c2 %.4g R %.4g kappa %.4g\n",
           r.c_lift.value, cl_direct, cl_median, r.k_t.value, r.c2.value, r.r_motor.value, r.kappa_final.value);
    bf_result_free(&r);
    bf_data_free(&d);
    free(text);
}

/* ---- malformed input ---- */

static void refused(const char *text, size_t len, const bf_read_opts_t *o, const char *want_prefix,
                    const char *want)
{
    bf_data_t d;
    bf_err_t e;
    memset(&e, 0, sizeof e);
    int rc = bf_read_buffer(text, len, "bad.csv", o, &d, &e);
    CHECK(rc != 0, "accepted: %.40s", text);
    if (rc == 0) { bf_data_free(&d); return; }
    CHECK(strncmp(e.msg, want_prefix, strlen(want_prefix)) == 0, "message '%s' should start '%s'", e.msg,
          want_prefix);
    CHECK(strstr(e.msg, want) != NULL, "message '%s' should say '%s'", e.msg, want);
    CHECK(d.n == 0 && d.s == NULL, "nothing kept");
}

#define REFUSED(t, prefix, want) refused((t), sizeof(t) - 1, &ro, (prefix), (want))

TEST(malformed_files)
{
    bf_read_opts_t ro;
    bf_read_opts_default(&ro);
    REFUSED("", "bad.csv: ", "empty");
    REFUSED("# only a comment\n", "bad.csv: ", "no header");
    REFUSED("time,duty\n0,0.5\n", "bad.csv:1: ", "no column for rotor speed");
    REFUSED("# c\nt_s,duty,rpm,thrust (furlong)\n0,0.5,100,1\n", "bad.csv:2: ", "unknown unit 'furlong'");
    REFUSED("t_s,duty,rpm,weight\n0,0.5,100,1\n", "bad.csv:1: ", "needs a unit");
    REFUSED("t_s,duty,rpm\n0,0.5,100\n0.1,abc,200\n", "bad.csv:3: ", "'abc' is not a number");
    REFUSED("t_s,duty,rpm\n0,0.5,100\n0.1,0x1p3,200\n", "bad.csv:3: ", "not a number");
    REFUSED("t_s,duty,rpm\n", "bad.csv: ", "no data rows");
    REFUSED("t_s,duty,rpm\n0,0.5,100\n\x01\x02\x00\x03", "bad.csv:3: ", "not a text log");
    REFUSED("\xA5\x42garbage that is no record at all, not even close to one", "bad.csv: ", "--poles");
    REFUSED("t_s,duty,Motor Electrical Speed (RPM)\n0,0.5,1000\n", "bad.csv:1: ", "--poles");
    REFUSED("t_s,duty,rpm\n1,0.5,100\n0.5,0.5,100\n", "bad.csv:3: ", "time order");
    REFUSED("t_s,duty,rpm\n1,1.5,100\n", "bad.csv:2: ", "outside 0..1");
    REFUSED("t_s,pwm,rpm\n1,30000,100\n", "bad.csv:1: ", "--pwm-full");
    REFUSED("rpm,thrust (N),thrust (gf)\n100,1,2\n", "bad.csv:1: ", "two columns for thrust");
    REFUSED("rpm1,rpm3,thrust (N)\n100,100,1\n", "bad.csv:1: ", "without gaps");
    REFUSED("\"rpm,thrust (N)\n100,1\n", "bad.csv:1: ", "cannot split");
    REFUSED("\xFF\xFEr\0p\0m\0", "bad.csv: ", "UTF-16");
    REFUSED("rpm,speed (furlong/s)\n1,2\n", "bad.csv:1: ", "unknown unit");
    ro.columns = "thrust=Nope";
    REFUSED("rpm,thrust (N)\n100,1\n", "bad.csv:1: ", "no column 'Nope'");
    ro.columns = "colour=rpm";
    REFUSED("rpm,thrust (N)\n100,1\n", "bad.csv: ", "unknown quantity");
    ro.columns = NULL;
    ro.poles = 14;
    REFUSED("\xA5\x42garbage that is no record at all, not even close to one", "bad.csv: ", "no valid bench records");

    /* --columns picks one of two thrust columns */
    ro.poles = 0;
    ro.columns = "thrust=Thrust (gf)";
    bf_data_t d;
    const char two[] = "rpm,Thrust (N),Thrust (gf)\n100,1,2000\n";
    if (parse(two, sizeof two - 1, "two.csv", &ro, &d) == 0) {
        CHECK_NEAR(d.s[0].thrust_n, 2 * AR_GRAVITY_M_S2, 1e-12);
        bf_data_free(&d);
    }
    ro.columns = NULL;

    /* fewer points than parameters: read, but the fits say so */
    const char one[] = "t_s,duty,rpm,thrust (N),voltage\n0,0.5,1000,1,12\n";
    if (parse(one, sizeof one - 1, "one.csv", &ro, &d) == 0) {
        bf_fit_opts_t fo;
        bf_fit_opts_default(&fo);
        bf_result_t r;
        CHECK(bf_fit(&d, &fo, &r) != 0, "nothing identifiable from one row");
        CHECK(!r.c_lift.ok && strstr(r.c_lift.how, "need more than 1"), "C_L: %s", r.c_lift.how);
        CHECK(!r.k_t.ok && strstr(r.k_t.how, "too few"), "K_t: %s", r.k_t.how);
        bf_result_free(&r);
        bf_data_free(&d);
    }
}

TEST(reader_units_and_layouts)
{
    /* every unit path against its factor by hand */
    const char text[] = "Time (ms);Throttle (%);Speed (rad/s);Thrust (kgf);Torque (kgf\xC2\xB7" "cm);Voltage (mV);"
                        "Current (mA)\r\n1000;50;100;0,5;2;12000;1500\r\n1010;50;;;;;\r\n";
    bf_read_opts_t ro;
    bf_read_opts_default(&ro);
    bf_data_t d;
    if (parse(text, sizeof text - 1, "units.csv", &ro, &d) == 0) {
        CHECK(d.n == 2, "rows %zu (an almost empty row is kept)", d.n);
        CHECK_NEAR(d.s[0].t_s, 1.0, 1e-12);
        CHECK_NEAR(d.s[0].duty, 0.5, 1e-12);
        CHECK_NEAR(d.s[0].phi_rad_s[0], 100, 1e-12);
        CHECK_NEAR(d.s[0].thrust_n, 0.5 * 9.80665, 1e-12);
        CHECK_NEAR(d.s[0].torque_nm, 2 * 9.80665 * 0.01, 1e-12);
        CHECK_NEAR(d.s[0].vcc_v, 12, 1e-12);
        CHECK_NEAR(d.s[0].current_a, 1.5, 1e-12);
        CHECK(isnan(d.s[1].phi_rad_s[0]) && isnan(d.s[1].thrust_n) && d.s[1].line == 3, "empty cells are NaN");
        bf_data_free(&d);
    }
    /* pulse in us with a custom range, rpm in Hz, snake-case units */
    const char t2[] = "t_s,pulse_us,rpm_hz,thrust_n\n0,1100,50,1\n0.1,900,50,1\n0.2,2100,50,1\n";
    ro.pwm_min_us = 1100;
    ro.pwm_max_us = 1900;
    if (parse(t2, sizeof t2 - 1, "t2.csv", &ro, &d) == 0) {
        CHECK_NEAR(d.s[0].duty, 0, 1e-12);
        CHECK_NEAR(d.s[1].duty, 0, 1e-12);   /* below the range: 0 */
        CHECK_NEAR(d.s[2].duty, 1, 1e-12);   /* above: 1 */
        CHECK_NEAR(d.s[0].phi_rad_s[0], 50 * 2 * PI, 1e-9);
        bf_data_free(&d);
    }
}

int main(void)
{
    RUN(lsq_against_closed_form);
    RUN(synthetic_recovery_within_1pc);
    RUN(multi_motor_sweep);
    RUN(rcbenchmark_export);
    RUN(input_delay_fit);
    RUN(named_columns_exact);
    RUN(tare_modes);
    RUN(crazyflie_real_sweep);
    RUN(malformed_files);
    RUN(reader_units_and_layouts);
    TEST_MAIN_END();
}
