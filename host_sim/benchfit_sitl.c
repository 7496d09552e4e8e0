/* host_sim/benchfit_sitl.c - bench mode in SITL against the plant (benchfit_sitl.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/benchfit_sitl.h"

#define PI 3.14159265358979323846

void bf_sitl_opts_default(bf_sitl_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->rate_hz = 1000;
    o->dt_max_s = 1e-4;
    o->seed = 1;
    o->load_cell = 1;
    o->log_current = 1;
}

/* xorshift64* and Box-Muller: reproducible noise */
typedef struct {
    unsigned long long s;
} rng_t;

static double urand(rng_t *g)
{
    g->s ^= g->s >> 12;
    g->s ^= g->s << 25;
    g->s ^= g->s >> 27;
    return (double)((g->s * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}

static double grand(rng_t *g)
{
    double u1 = urand(g), u2 = urand(g);
    if (u1 < 1e-300) u1 = 1e-300;
    return sqrt(-2 * log(u1)) * cos(2 * PI * u2);
}

static void cell(FILE *f, rng_t *g, double missing, double v, int last)
{
    if (isfinite(v) && !(missing > 0 && urand(g) < missing)) fprintf(f, "%.9g", v);
    fputc(last ? '\n' : ',', f);
}

int bf_sitl_run(const airframe_t *af, const plant_extras_t *ex, const bench_cfg_t *cfg,
                const bf_sitl_opts_t *o, FILE *csv, FILE *bin, bf_sitl_summary_t *sum, char *msg,
                size_t msg_len)
{
    memset(sum, 0, sizeof *sum);
    int poles = o->poles > 0 ? o->poles : af->motor_poles;
    if (poles < 2 || poles % 2) {
        snprintf(msg, msg_len, "motor poles must be even and >= 2 (got %d)", poles);
        return -1;
    }
    if (!(o->rate_hz > 0 && o->rate_hz <= 1e5) || !(o->dt_max_s > 0) ||
        !(o->jitter_s >= 0 && o->jitter_s < 0.5 / o->rate_hz)) {
        snprintf(msg, msg_len, "rate must be in (0, 1e5] Hz and jitter below half a loop period");
        return -1;
    }
    if (cfg->n_rotors != af->n_rotors) {
        snprintf(msg, msg_len, "bench configuration is for %d ESCs, the airframe has %d", cfg->n_rotors,
                 af->n_rotors);
        return -1;
    }
    plant_t *p = malloc(sizeof *p);
    if (!p) {
        snprintf(msg, msg_len, "out of memory");
        return -1;
    }
    if (plant_init(p, af, ex)) {
        free(p);
        snprintf(msg, msg_len, "singular inertia");
        return -1;
    }
    bench_t b;
    if (bench_start(&b, cfg, 0, 0)) {
        free(p);
        snprintf(msg, msg_len, "bench configuration refused (profile, motors or limits)");
        return -1;
    }
    rng_t g = {o->seed * 0x9E3779B97F4A7C15ull + 0x2545F4914F6CDD1Dull};
    int driven[BENCH_LOG_MOTORS], n_driven = 0;
    for (int i = 0; i < af->n_rotors && n_driven < BENCH_LOG_MOTORS; i++)
        if (cfg->motor_mask & (1u << i)) driven[n_driven++] = i;
    if (csv) {
        fprintf(csv, "# anyrotor bench log v1\n# poles %d\n# motors ", poles);
        for (int k = 0; k < n_driven; k++) fprintf(csv, "%s%d", k ? "," : "", driven[k] + 1);
        fprintf(csv, "\n# airframe %s\n# rate_hz %g\n# source %s\nt_s,state,duty,vbat_v,current_a", af->name,
                o->rate_hz, o->source ? o->source : "sitl");
        for (int k = 0; k < n_driven; k++) fprintf(csv, ",erpm%d", k + 1);
        fprintf(csv, o->load_cell ? ",thrust_n,torque_nm\n" : "\n");
    }
    double duty_d[AR_MAX_ROTORS] = {0};
    double t = 0;
    long k = 0;
    double limit_s = bench_profile_duration_s(&cfg->profile) + 1.0 / cfg->ramp_down_per_s + 1.0;
    bench_state_t st = BENCH_RUNNING;
    int rc = 0;
    for (;;) {
        /* the next loop instant, jittered */
        double t_next = (double)k / o->rate_hz + (k > 0 && o->jitter_s > 0 ? (2 * urand(&g) - 1) * o->jitter_s : 0);
        while (t < t_next - 1e-12) { /* the plant runs to the loop instant under the held duties */
            double h = fmin(o->dt_max_s, t_next - t);
            plant_step(p, h);
            t += h;
        }
        t = t_next;
        /* measurements at this instant, from the state and the duties applied so far */
        double applied[AR_MAX_ROTORS], vcc, ibat;
        for (int i = 0; i < af->n_rotors; i++) applied[i] = p->duty_esc[i] * p->motor_health[i];
        plant_battery(p, &p->x, applied, &vcc, &ibat);
        bench_in_t in;
        memset(&in, 0, sizeof in);
        in.t_us = (uint32_t)llround(t * 1e6);
        long beat = (long)(o->rate_hz * 0.05);
        in.link_frame = (k % (beat > 1 ? beat : 1)) == 0; /* the host's heartbeat at 20 Hz */
        in.vbat_v = (float)(vcc + o->noise_v_abs * grand(&g));
        in.current_a = o->log_current ? (float)(ibat + o->noise_i_abs * grand(&g)) : NAN;
        for (int i = 0; i < af->n_rotors; i++) {
            double erpm = p->x.phi_rad_s[i] * 60 / (2 * PI) * (poles / 2);
            in.erpm[i] = (float)(erpm * (1 + o->noise_rpm_rel * grand(&g)));
        }
        float duty_f[AR_MAX_ROTORS];
        bench_record_t rec;
        st = o->step_fn ? o->step_fn(o->step_ctx, &b, &in, duty_f, &rec) : bench_step(&b, &in, duty_f, &rec);
        for (int i = 0; i < af->n_rotors; i++) duty_d[i] = duty_f[i];
        plant_set_duty(p, duty_d);
        /* the record crosses the link: what the host logs is what the bytes say */
        uint8_t bytes[BENCH_RECORD_BYTES];
        bench_record_encode(&rec, bytes);
        bench_record_t got;
        if (bench_record_decode(bytes, &got)) {
            snprintf(msg, msg_len, "record failed its own CRC");
            rc = -1;
            break;
        }
        if (bin && fwrite(bytes, 1, sizeof bytes, bin) != sizeof bytes) {
            snprintf(msg, msg_len, "write error (records)");
            rc = -1;
            break;
        }
        if (csv) {
            double thrust = 0, torque = 0;
            for (int j = 0; j < n_driven; j++) {
                int i = driven[j];
                thrust += rotor_thrust_n_d(&p->mp, p->x.phi_rad_s[i]);
                torque += rotor_motor_torque_nm_d(&p->mp, p->x.phi_rad_s[i], applied[i], vcc);
            }
            double miss = o->missing_frac;
            fprintf(csv, "%.6f,%d,", (double)got.t_us * 1e-6, got.state);
            fprintf(csv, "%.7g,", (double)got.duty);
            cell(csv, &g, miss, got.vbat_v, 0);
            cell(csv, &g, miss, got.current_a, 0);
            for (int j = 0; j < got.n_erpm; j++) cell(csv, &g, miss, got.erpm[j], !o->load_cell && j == got.n_erpm - 1);
            if (o->load_cell) {
                cell(csv, &g, miss, thrust * (1 + o->noise_thrust_rel * grand(&g)), 0);
                cell(csv, &g, miss, torque * (1 + o->noise_torque_rel * grand(&g)), 1);
            }
            if (ferror(csv)) {
                snprintf(msg, msg_len, "write error (log)");
                rc = -1;
                break;
            }
        }
        for (int i = 0; i < af->n_rotors; i++)
            if (p->x.phi_rad_s[i] > sum->phi_max_rad_s) sum->phi_max_rad_s = p->x.phi_rad_s[i];
        sum->rows++;
        k++;
        if (st == BENCH_DONE || st == BENCH_ABORTED) break;
        if (t > limit_s) {
            snprintf(msg, msg_len, "bench did not finish in %.3g s", limit_s);
            rc = -1;
            break;
        }
    }
    sum->duration_s = t;
    sum->final_state = st;
    sum->abort_reason = b.abort_reason;
    free(p);
    return rc;
}

/* ---- profiles ---- */

static int add_seg(bench_profile_t *p, bench_seg_kind_t k, double duty, double time_s, double hold_s,
                   double amp, double f0, double f1)
{
    bench_segment_t s = {k, (float)duty, (float)time_s, (float)hold_s, (float)amp, (float)f0, (float)f1};
    return bench_profile_add(p, &s);
}

static int preset_steps(bench_profile_t *p)
{
    int rc = 0;
    for (int i = 1; i <= 9; i++) rc |= add_seg(p, BENCH_SEG_STEP, 0.1 * i, 0, 0.8, 0, 0, 0);
    for (int i = 8; i >= 1; i -= 2) rc |= add_seg(p, BENCH_SEG_STEP, 0.1 * i, 0, 0.8, 0, 0, 0);
    return rc;
}

int bf_profile_parse(const char *s, bench_profile_t *p, char *msg, size_t msg_len)
{
    memset(p, 0, sizeof *p);
    if (strcmp(s, "steps") == 0) return preset_steps(p) ? (snprintf(msg, msg_len, "preset too long"), -1) : 0;
    if (strcmp(s, "identify") == 0) {
        int rc = 0;
        for (int i = 1; i <= 9; i += 2) rc |= add_seg(p, BENCH_SEG_STEP, 0.1 * i, 0, 1.2, 0, 0, 0);
        for (int i = 8; i >= 2; i -= 2) rc |= add_seg(p, BENCH_SEG_STEP, 0.1 * i, 0, 1.2, 0, 0, 0);
        rc |= add_seg(p, BENCH_SEG_RAMP, 0.8, 4.0, 0.5, 0, 0, 0);
        rc |= add_seg(p, BENCH_SEG_STEP, 0.5, 0, 1.2, 0, 0, 0);
        rc |= add_seg(p, BENCH_SEG_CHIRP, 0.5, 6.0, 0.5, 0.1, 0.5, 15.0);
        rc |= add_seg(p, BENCH_SEG_STEP, 0.3, 0, 1.2, 0, 0, 0);
        return rc ? (snprintf(msg, msg_len, "preset too long"), -1) : 0;
    }
    const char *q = s;
    while (*q) {
        size_t n = strcspn(q, ",");
        char item[128];
        if (n == 0 || n >= sizeof item) {
            snprintf(msg, msg_len, "profile: empty or overlong segment near '%.20s'", q);
            return -1;
        }
        memcpy(item, q, n);
        item[n] = '\0';
        double v[6];
        int nv = 0;
        char *colon = strchr(item, ':');
        if (!colon) {
            snprintf(msg, msg_len, "profile: '%s' needs KIND:values", item);
            return -1;
        }
        *colon = '\0';
        for (char *tok = colon + 1; tok && nv < 7;) {
            char *next = strchr(tok, ':');
            if (next) *next++ = '\0';
            char *end;
            if (nv == 6) { nv = 7; break; }
            v[nv] = strtod(tok, &end);
            if (end == tok || *end || !isfinite(v[nv])) {
                snprintf(msg, msg_len, "profile: '%s' is not a number in segment %s", tok, item);
                return -1;
            }
            nv++;
            tok = next;
        }
        int rc;
        if (strcmp(item, "step") == 0 && nv == 2) rc = add_seg(p, BENCH_SEG_STEP, v[0], 0, v[1], 0, 0, 0);
        else if (strcmp(item, "ramp") == 0 && nv == 3) rc = add_seg(p, BENCH_SEG_RAMP, v[0], v[1], v[2], 0, 0, 0);
        else if (strcmp(item, "chirp") == 0 && nv == 6)
            rc = add_seg(p, BENCH_SEG_CHIRP, v[0], v[4], v[5], v[1], v[2], v[3]);
        else {
            snprintf(msg, msg_len, "profile: '%s' with %d values: expected step:DUTY:HOLD, "
                                   "ramp:DUTY:TIME:HOLD or chirp:DUTY:AMP:F0:F1:TIME:HOLD", item, nv);
            return -1;
        }
        if (rc) {
            snprintf(msg, msg_len, "profile: segment %s refused (duty outside [0,1], negative time, "
                                   "or more than %d segments)", item, BENCH_MAX_SEGMENTS);
            return -1;
        }
        q += n;
        if (*q == ',') {
            q++;
            if (!*q) { snprintf(msg, msg_len, "profile: trailing comma"); return -1; }
        }
    }
    if (p->n_segments == 0) {
        snprintf(msg, msg_len, "profile: no segments");
        return -1;
    }
    return 0;
}
