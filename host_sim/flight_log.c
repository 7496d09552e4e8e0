/* host_sim/flight_log.c - see flight_log.h. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/flight_log.h"

void flight_log_init(flight_log_t *log) { memset(log, 0, sizeof *log); }

void flight_log_free(flight_log_t *log)
{
    free(log->data);
    memset(log, 0, sizeof *log);
}

int flight_log_add_col(flight_log_t *log, const char *name)
{
    if (log->n_cols >= FLIGHT_LOG_MAX_COLS || log->n_rows > 0) return -1;
    snprintf(log->names[log->n_cols], FLIGHT_LOG_NAME_LEN, "%s", name);
    return log->n_cols++;
}

int flight_log_col(const flight_log_t *log, const char *name)
{
    for (int c = 0; c < log->n_cols; c++)
        if (strcmp(log->names[c], name) == 0) return c;
    return -1;
}

double *flight_log_new_row(flight_log_t *log)
{
    if (log->n_rows == log->cap_rows) {
        size_t cap = log->cap_rows ? 2 * log->cap_rows : 1024;
        double *d = realloc(log->data, cap * (size_t)log->n_cols * sizeof(double));
        if (!d) return NULL;
        log->data = d;
        log->cap_rows = cap;
    }
    double *row = log->data + log->n_rows++ * (size_t)log->n_cols;
    memset(row, 0, (size_t)log->n_cols * sizeof(double));
    return row;
}

int flight_log_write_csv(const flight_log_t *log, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    for (int c = 0; c < log->n_cols; c++) fprintf(f, "%s%s", c ? "," : "", log->names[c]);
    fputc('\n', f);
    for (size_t r = 0; r < log->n_rows; r++) {
        const double *row = log->data + r * (size_t)log->n_cols;
        for (int c = 0; c < log->n_cols; c++) fprintf(f, "%s%.12g", c ? "," : "", row[c]);
        fputc('\n', f);
    }
    int bad = ferror(f);
    if (fclose(f) != 0 || bad) {
        if (!errno) errno = EIO;
        return -1;
    }
    return 0;
}

int flight_log_add_state_cols(flight_log_t *log, int n_rotors)
{
    static const char *const base[] = {"t",  "px", "py", "pz", "vx", "vy", "vz", "qw",
                                       "qx", "qy", "qz", "wx", "wy", "wz"};
    int t = -1;
    for (size_t k = 0; k < sizeof base / sizeof base[0]; k++) {
        int c = flight_log_add_col(log, base[k]);
        if (k == 0) t = c;
    }
    char name[16];
    for (int i = 0; i < n_rotors; i++) {
        snprintf(name, sizeof name, "phi%d", i + 1);
        flight_log_add_col(log, name);
    }
    for (int i = 0; i < n_rotors; i++) {
        snprintf(name, sizeof name, "u%d", i + 1);
        flight_log_add_col(log, name);
    }
    return t;
}

void flight_log_put_state(const flight_log_t *log, double *row, const plant_t *p)
{
    int c = flight_log_col(log, "t");
    int n = p->mp.n_rotors;
    row[c++] = p->t_s;
    for (int k = 0; k < 3; k++) row[c++] = p->x.p_w_m[k];
    for (int k = 0; k < 3; k++) row[c++] = p->x.v_b_m_s[k];
    for (int k = 0; k < 4; k++) row[c++] = p->x.q_bw[k];
    for (int k = 0; k < 3; k++) row[c++] = p->x.w_b_rad_s[k];
    for (int i = 0; i < n; i++) row[c++] = p->x.phi_rad_s[i];
    for (int i = 0; i < n; i++) row[c++] = p->duty_cmd[i];
}
