/* host_sim/benchfit_read.c - benchfit_read.h: the table, the file loader, the
 * format sniffing, and the reader of the firmware's binary bench records. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "firmware/bench_mode.h"
#include "host_sim/benchfit_read.h"

#define PI 3.14159265358979323846

void bf_read_opts_default(bf_read_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->pwm_min_us = 1000.0;
    o->pwm_max_us = 2000.0;
}

void bf_data_init(bf_data_t *d) { memset(d, 0, sizeof *d); }

void bf_data_free(bf_data_t *d)
{
    free(d->s);
    bf_data_init(d);
}

static int fail(bf_err_t *err, const char *name, long line, const char *fmt, ...)
{
    char m[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m, sizeof m, fmt, ap);
    va_end(ap);
    if (line > 0) snprintf(err->msg, sizeof err->msg, "%s:%ld: %s", name, line, m);
    else snprintf(err->msg, sizeof err->msg, "%s: %s", name, m);
    return -1;
}

int bf_read_records(const unsigned char *buf, size_t len, const char *name, const bf_read_opts_t *o,
                    bf_data_t *d, bf_err_t *err)
{
    if (o->poles <= 0 || o->poles % 2 != 0 || o->poles > 200)
        return fail(err, name, 0, "binary bench records carry electrical rpm: give --poles N "
                                  "(an even number of magnet poles)");
    snprintf(d->source, sizeof d->source, "%s", name);
    snprintf(d->layout, sizeof d->layout, "anyrotor bench records (binary)");
    snprintf(d->columns, sizeof d->columns, "time, duty, voltage, current, erpm<-records");
    d->poles = o->poles;
    d->has_time = d->has_duty = 1;
    size_t skipped = 0, lost = 0;
    long rec_no = 0;
    int have_prev = 0, n_motors = -1;
    uint16_t seq_prev = 0;
    uint32_t t_prev = 0;
    double t_base = 0;
    for (size_t i = 0; i + BENCH_RECORD_BYTES <= len;) {
        bench_record_t r;
        if (buf[i] != BENCH_RECORD_SYNC || bench_record_decode(buf + i, &r) != 0) {
            i++;
            skipped++;
            continue;
        }
        i += BENCH_RECORD_BYTES;
        rec_no++;
        if (r.state == 0) continue; /* idle: the bench was not driving */
        if (n_motors < 0) n_motors = r.n_erpm;
        if (r.n_erpm != n_motors || n_motors == 0) {
            bf_data_free(d);
            return fail(err, name, rec_no, "record drives %d logged motors, the first drove %d",
                        r.n_erpm, n_motors);
        }
        if (have_prev) {
            uint16_t gap = (uint16_t)(r.seq - seq_prev);
            if (gap != 1) lost += (size_t)(uint16_t)(gap - 1);
            if (r.t_us < t_prev) t_base += 4294967296.0; /* the microsecond clock wrapped */
        }
        have_prev = 1;
        seq_prev = r.seq;
        t_prev = r.t_us;
        bf_sample_t s;
        s.line = rec_no;
        s.t_s = (t_base + (double)r.t_us) * 1e-6;
        s.duty = r.duty;
        s.vcc_v = isnan(r.vbat_v) ? (o->vcc_v > 0 ? o->vcc_v : NAN) : r.vbat_v;
        s.current_a = r.current_a;
        s.thrust_n = s.torque_nm = NAN;
        for (int m = 0; m < BF_MAX_MOTORS; m++) s.phi_rad_s[m] = NAN;
        for (int m = 0; m < n_motors; m++)
            s.phi_rad_s[m] = r.erpm[m] * (2 * PI / 60) / (o->poles / 2);
        if (!isnan(r.vbat_v)) d->has_vcc = 1;
        if (!isnan(r.current_a)) d->has_current = 1;
        if (d->n == d->cap) {
            size_t cap = d->cap ? 2 * d->cap : 1024;
            bf_sample_t *p = realloc(d->s, cap * sizeof *p);
            if (!p) { bf_data_free(d); return fail(err, name, rec_no, "out of memory"); }
            d->s = p;
            d->cap = cap;
        }
        d->s[d->n++] = s;
    }
    if (d->n == 0) {
        bf_data_free(d);
        return fail(err, name, 0, "no valid bench records (sync 0xA5 0x42, CRC-16) in %zu bytes", len);
    }
    if (o->vcc_v > 0) d->has_vcc = 1;
    d->n_motors = n_motors;
    char m[160];
    m[0] = '\0';
    if (skipped) snprintf(m, sizeof m, "%zu bytes between records skipped", skipped);
    if (lost) snprintf(m + strlen(m), sizeof m - strlen(m), "%s%zu records lost (sequence gaps)",
                       m[0] ? "; " : "", lost);
    snprintf(d->notes, sizeof d->notes, "%s", m);
    return 0;
}

int bf_read_buffer(const char *buf, size_t len, const char *name, const bf_read_opts_t *o,
                   bf_data_t *d, bf_err_t *err)
{
    bf_data_init(d);
    if (len == 0) return fail(err, name, 0, "empty file");
    int rc;
    if (len >= 2 && (unsigned char)buf[0] == BENCH_RECORD_SYNC && (unsigned char)buf[1] == BENCH_RECORD_TYPE)
        rc = bf_read_records((const unsigned char *)buf, len, name, o, d, err);
    else
        rc = bf_read_csv(buf, len, name, o, d, err);
    if (rc) bf_data_free(d);
    return rc;
}

int bf_read_file(const char *path, const bf_read_opts_t *o, bf_data_t *d, bf_err_t *err)
{
    bf_data_init(d);
    FILE *f = fopen(path, "rb");
    if (!f) return fail(err, path, 0, "cannot open: %s", strerror(errno));
    char *buf = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (len == cap) {
            if (cap >= (size_t)BF_FILE_MAX) {
                free(buf);
                fclose(f);
                return fail(err, path, 0, "larger than %ld bytes", (long)BF_FILE_MAX);
            }
            cap = cap ? 2 * cap : 65536;
            char *p = realloc(buf, cap);
            if (!p) { free(buf); fclose(f); return fail(err, path, 0, "out of memory"); }
            buf = p;
        }
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) break;
    }
    int read_err = ferror(f);
    fclose(f);
    if (read_err) {
        free(buf);
        return fail(err, path, 0, "read error");
    }
    int rc = bf_read_buffer(buf, len, path, o, d, err);
    free(buf);
    return rc;
}
