/* host_sim/scenario_file.c - a trajectory from a CSV file (scenario_file.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/scenario_file.h"

enum { C_T = 0, C_X, C_Y, C_Z, C_YAW, C_VX, C_VY, C_VZ, C_LAND, C_COUNT };
static const char *const COLS[C_COUNT] = {"t", "x", "y", "z", "yaw", "vx", "vy", "vz", "land"};

int scen_file_is_path(const char *arg)
{
    size_t n = strlen(arg);
    return n > 4 && strcmp(arg + n - 4, ".csv") == 0;
}

/* one field [s, e) of a line: trimmed copy into buf */
static void field(const char *s, const char *e, char *buf, size_t cap)
{
    while (s < e && (*s == ' ' || *s == '\t')) s++;
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r')) e--;
    size_t n = (size_t)(e - s) < cap - 1 ? (size_t)(e - s) : cap - 1;
    memcpy(buf, s, n);
    buf[n] = '\0';
}

static int number(const char *s, double *out)
{
    char *end;
    if (!*s) return -1;
    double v = strtod(s, &end);
    if (*end || !isfinite(v) || fabs(v) > 1e6) return -1;
    *out = v;
    return 0;
}

int scen_file_parse(const char *text, size_t len, scen_file_t *out, char *err, size_t errlen)
{
    int col_of[32];
    int n_cols = 0, have[C_COUNT] = {0}, line = 0, header = 0;
    out->n = 0;
    out->has_v = 0;
    size_t pos = 0;
    while (pos < len) {
        line++;
        size_t end = pos;
        while (end < len && text[end] != '\n') end++;
        const char *ls = text + pos, *le = text + end;
        pos = end + 1;
        const char *q = ls;
        while (q < le && (*q == ' ' || *q == '\t' || *q == '\r')) q++;
        if (q == le || *q == '#') continue;
        if (le - ls > 1024) { snprintf(err, errlen, "line %d: longer than 1024 characters", line); return -1; }
        char vals[32][64];
        int nf = 0;
        for (const char *s = ls;;) {
            const char *c = s;
            while (c < le && *c != ',') c++;
            if (nf == 32) { snprintf(err, errlen, "line %d: more than 32 columns", line); return -1; }
            field(s, c, vals[nf++], sizeof vals[0]);
            if (c >= le) break;
            s = c + 1;
        }
        if (!header) {
            header = 1;
            n_cols = nf;
            for (int i = 0; i < nf; i++) {
                col_of[i] = -1;
                for (int k = 0; k < C_COUNT; k++)
                    if (strcmp(vals[i], COLS[k]) == 0) {
                        if (have[k]) { snprintf(err, errlen, "line %d: column '%s' twice", line, COLS[k]); return -1; }
                        col_of[i] = k;
                        have[k] = 1;
                    }
                if (col_of[i] < 0) {
                    snprintf(err, errlen, "line %d: unknown column '%.40s' (t x y z yaw vx vy vz land)", line, vals[i]);
                    return -1;
                }
            }
            for (int k = C_T; k <= C_Z; k++)
                if (!have[k]) { snprintf(err, errlen, "line %d: the header needs t, x, y, z", line); return -1; }
            if (have[C_VX] != have[C_VY] || have[C_VX] != have[C_VZ]) {
                snprintf(err, errlen, "line %d: vx, vy, vz come together", line);
                return -1;
            }
            out->has_v = have[C_VX];
            continue;
        }
        if (nf != n_cols) { snprintf(err, errlen, "line %d: %d fields, the header has %d", line, nf, n_cols); return -1; }
        if (out->n == SCEN_FILE_MAX_ROWS) { snprintf(err, errlen, "line %d: more than %d rows", line, SCEN_FILE_MAX_ROWS); return -1; }
        scen_row_t *r = &out->row[out->n];
        memset(r, 0, sizeof *r);
        for (int i = 0; i < nf; i++) {
            double v;
            if (number(vals[i], &v)) {
                snprintf(err, errlen, "line %d: column %s: not a number: '%.30s'", line, COLS[col_of[i]], vals[i]);
                return -1;
            }
            switch (col_of[i]) {
            case C_T: r->t = v; break;
            case C_X: case C_Y: case C_Z: r->p[col_of[i] - C_X] = v; break;
            case C_YAW: r->yaw = v; break;
            case C_VX: case C_VY: case C_VZ: r->v[col_of[i] - C_VX] = v; break;
            default:
                if (v != 0.0 && v != 1.0) { snprintf(err, errlen, "line %d: land is 0 or 1", line); return -1; }
                r->land = (int)v;
                break;
            }
        }
        if (r->t < 0.0 || (out->n > 0 && !(r->t > out->row[out->n - 1].t))) {
            snprintf(err, errlen, "line %d: times must increase from 0", line);
            return -1;
        }
        out->n++;
    }
    if (!header || out->n == 0) { snprintf(err, errlen, "no rows (a header t,x,y,z then one row per command)"); return -1; }
    return 0;
}

static void file_tick(scen_run_t *r, double t)
{
    const scen_file_t *f = (const scen_file_t *)(const void *)r->sc; /* sc is its first member */
    fc_cmd_t *c = &r->s->in.cmd;
    c->link_alive = 1;
    c->mode = FC_MODE_POSITION;
    c->arm = t >= SCEN_T_ARM;
    c->use_q = 0;
    c->q_bw[0] = 1.0f; c->q_bw[1] = c->q_bw[2] = c->q_bw[3] = 0.0f;
    /* the row in force: the last with row.t <= t (hold the first before it) */
    int i = 0;
    while (i + 1 < f->n && f->row[i + 1].t <= t) i++;
    const scen_row_t *a = &f->row[i];
    double p[3], v[3];
    for (int k = 0; k < 3; k++) { p[k] = a->p[k]; v[k] = a->v[k]; }
    if (t < a->t) /* before the first row: stay at the start (arming needs the thrust low) */
        for (int k = 0; k < 3; k++) { p[k] = r->s->plant.x.p_w_m[k] * 0.0; v[k] = 0.0; }
    if (f->has_v && i + 1 < f->n && t >= a->t) { /* setpoints: interpolate to the next row */
        const scen_row_t *b = &f->row[i + 1];
        double s = (t - a->t) / (b->t - a->t);
        for (int k = 0; k < 3; k++) { p[k] += s * (b->p[k] - a->p[k]); v[k] += s * (b->v[k] - a->v[k]); }
    }
    c->waypoint = !f->has_v;
    for (int k = 0; k < 3; k++) {
        c->p_w_m[k] = (float)p[k];
        c->v_w_m_s[k] = (float)v[k];
        c->a_w_m_s2[k] = 0.0f;
    }
    c->yaw_rad = (float)a->yaw;
    int land = 0;
    for (int k = 0; k <= i; k++) land |= f->row[k].land && f->row[k].t <= t;
    c->land = (uint8_t)land;
    if (land && r->s->out.tlm.state == FS_DISARMED && r->v[0] > 0) c->arm = 0; /* landed: stay down */
    if (r->s->out.tlm.state != FS_DISARMED) r->v[0] = 1;
}

static void file_finish(scen_run_t *r)
{
    const scen_file_t *f = (const scen_file_t *)(const void *)r->sc; /* sc is its first member */
    const scen_row_t *l = &f->row[f->n - 1];
    const double *p = r->s->plant.x.p_w_m;
    double d = 0.0;
    for (int k = 0; k < 3; k++) d += (p[k] - l->p[k]) * (p[k] - l->p[k]);
    if (r->res->n_items < SCEN_MAX_ITEMS) {
        scen_item_t *it = &r->res->items[r->res->n_items++];
        snprintf(it->name, sizeof it->name, "final_dist_to_last_row_m");
        snprintf(it->unit, sizeof it->unit, "m");
        it->value = sqrt(d);
    }
}

int scen_file_load(const char *path, scen_file_t *out, char *err, size_t errlen)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) { snprintf(err, errlen, "%s: cannot open", path); return -1; }
    static char buf[1 << 20];
    size_t n = fread(buf, 1, sizeof buf, fp);
    int too_big = !feof(fp);
    fclose(fp);
    if (too_big) { snprintf(err, errlen, "%s: larger than 1 MB", path); return -1; }
    char e2[200];
    if (scen_file_parse(buf, n, out, e2, sizeof e2)) { snprintf(err, errlen, "%s: %s", path, e2); return -1; }
    const char *base = strrchr(path, '/');
    snprintf(out->name, sizeof out->name, "%s", base ? base + 1 : path);
    memset(&out->sc, 0, sizeof out->sc);
    out->sc.name = out->name;
    out->sc.help = "a trajectory from a CSV file";
    out->sc.duration_s = out->row[out->n - 1].t + 5.0;
    out->sc.tick = file_tick;
    out->sc.finish = file_finish;
    return 0;
}
