/* firmware/bench_mode.c - bench mode: profile generator, safety limits and log
 * record (see bench_mode.h for the hook and the record layout). float32 only. */
#include <string.h>
#include "firmware/bench_mode.h"
#include "model/fmath.h"

#define BENCH_MAX_PROFILE_S 3600.0f   /* keeps t_us (since start) far from its 71 min wrap */
#define BENCH_MIN_RAMP_DOWN_PER_S 0.01f

static int finite_in(float x, float lo, float hi)
{
    return fm_isfinitef(x) && x >= lo && x <= hi;
}

int bench_profile_add(bench_profile_t *p, const bench_segment_t *s)
{
    if (p->n_segments < 0 || p->n_segments >= BENCH_MAX_SEGMENTS) return -1;
    if ((unsigned)s->kind >= (unsigned)BENCH_SEG_KIND_COUNT) return -1; /* also a negative kind */
    if (!finite_in(s->duty, 0.0f, 1.0f) || !finite_in(s->hold_s, 0.0f, BENCH_MAX_PROFILE_S))
        return -1;
    if (s->kind != BENCH_SEG_STEP && !finite_in(s->time_s, 0.0f, BENCH_MAX_PROFILE_S)) return -1;
    if (s->kind == BENCH_SEG_CHIRP) {
        if (!finite_in(s->amp, 0.0f, 0.5f) || s->duty - s->amp < 0.0f || s->duty + s->amp > 1.0f)
            return -1;
        if (!finite_in(s->f0_hz, 0.0f, 1e4f) || !finite_in(s->f1_hz, 0.0f, 1e4f)) return -1;
        if (!(s->time_s > 0.0f)) return -1;
    }
    p->seg[p->n_segments++] = *s;
    return 0;
}

static float seg_length_s(const bench_segment_t *s)
{
    return (s->kind == BENCH_SEG_STEP ? 0.0f : s->time_s) + s->hold_s;
}

float bench_profile_duration_s(const bench_profile_t *p)
{
    float t = 0.0f;
    for (int i = 0; i < p->n_segments && i < BENCH_MAX_SEGMENTS; i++) t += seg_length_s(&p->seg[i]);
    return t;
}

/* duty of segment s at local time u_s, starting from duty0 */
static float seg_duty(const bench_segment_t *s, float duty0, float u_s)
{
    switch (s->kind) {
    case BENCH_SEG_RAMP:
        if (u_s < s->time_s && s->time_s > 0.0f) return duty0 + (s->duty - duty0) * (u_s / s->time_s);
        return s->duty;
    case BENCH_SEG_CHIRP:
        if (u_s < s->time_s) {
            /* linear sweep: phase = 2 pi (f0 u + (f1 - f0) u^2 / (2 T)); keep only the
             * fractional cycle so the sine argument stays small and precise */
            float cycles = s->f0_hz * u_s + (s->f1_hz - s->f0_hz) * u_s * u_s / (2.0f * s->time_s);
            float frac = cycles - (float)(int32_t)cycles;
            return s->duty + s->amp * fm_sinf(2.0f * FM_PI_F * frac);
        }
        return s->duty;
    default:
        return s->duty;
    }
}

float bench_profile_duty(const bench_profile_t *p, float tau_s)
{
    float t0 = 0.0f, duty0 = 0.0f;
    for (int i = 0; i < p->n_segments && i < BENCH_MAX_SEGMENTS; i++) {
        float len = seg_length_s(&p->seg[i]);
        if (tau_s < t0 + len) return seg_duty(&p->seg[i], duty0, tau_s - t0);
        t0 += len;
        duty0 = p->seg[i].duty;
    }
    return duty0;
}

int bench_cfg_check(const bench_cfg_t *cfg)
{
    if (cfg->n_rotors < 1 || cfg->n_rotors > AR_MAX_ROTORS) return -1;
    uint32_t all = (cfg->n_rotors >= 32) ? 0xFFFFFFFFu : ((1u << cfg->n_rotors) - 1u);
    if (cfg->motor_mask == 0 || (cfg->motor_mask & ~all) != 0) return -1;
    if (!finite_in(cfg->duty_max, 0.0f, 1.0f) || !(cfg->duty_max > 0.0f)) return -1;
    if (!finite_in(cfg->ramp_down_per_s, BENCH_MIN_RAMP_DOWN_PER_S, 1e6f)) return -1;
    if (!finite_in(cfg->link_timeout_s, 1e-4f, 60.0f)) return -1;
    if (!finite_in(cfg->current_max_a, 0.0f, 1e4f) || !finite_in(cfg->vbat_min_v, 0.0f, 1e3f))
        return -1;
    if (cfg->abort_ramp_per_s != 0.0f && !finite_in(cfg->abort_ramp_per_s, BENCH_MIN_RAMP_DOWN_PER_S, 1e6f))
        return -1;
    const bench_profile_t *p = &cfg->profile;
    if (p->n_segments < 1 || p->n_segments > BENCH_MAX_SEGMENTS) return -1;
    for (int i = 0; i < p->n_segments; i++) {
        bench_profile_t probe = {0, {{0}}};
        if (bench_profile_add(&probe, &p->seg[i])) return -1;
    }
    float total = bench_profile_duration_s(p);
    if (!(total > 0.0f) || total > BENCH_MAX_PROFILE_S) return -1;
    return 0;
}

int bench_start(bench_t *b, const bench_cfg_t *cfg, uint32_t t_us, int armed)
{
    if (armed || bench_cfg_check(cfg)) return -1;
    memset(b, 0, sizeof *b);
    b->cfg = *cfg;
    b->state = BENCH_RUNNING;
    b->t0_us = t_us;
    b->t_last_us = t_us;
    b->t_link_us = t_us; /* the start command itself came over the link */
    return 0;
}

int bench_active(const bench_t *b)
{
    return b->state == BENCH_RUNNING || b->state == BENCH_RAMP_DOWN;
}

static void stop(bench_t *b, bench_state_t s, bench_abort_t why)
{
    b->state = s;
    b->abort_reason = why;
    b->duty = 0.0f;
}

/* the safety checks of one step; returns the abort reason or NONE */
static bench_abort_t safety(const bench_t *b, const bench_in_t *in)
{
    if ((int32_t)(in->t_us - b->t_last_us) < 0) return BENCH_ABORT_TIME;
    if (in->stop_cmd) return BENCH_ABORT_STOP;
    if (in->armed) return BENCH_ABORT_ARMED;
    float silent_s = (float)(in->t_us - b->t_link_us) * 1e-6f;
    if (!in->link_frame && silent_s > b->cfg.link_timeout_s) return BENCH_ABORT_LINK;
    if (b->cfg.current_max_a > 0.0f && fm_isfinitef(in->current_a) &&
        in->current_a > b->cfg.current_max_a)
        return BENCH_ABORT_OVERCURRENT;
    if (b->cfg.vbat_min_v > 0.0f && fm_isfinitef(in->vbat_v) && in->vbat_v >= 0.0f &&
        in->vbat_v < b->cfg.vbat_min_v)
        return BENCH_ABORT_UNDERVOLTAGE;
    return BENCH_ABORT_NONE;
}

static float measured(float x)
{
    return (fm_isfinitef(x) && x >= 0.0f) ? x : __builtin_nanf("");
}

bench_state_t bench_step(bench_t *b, const bench_in_t *in, float duty_out[AR_MAX_ROTORS],
                         bench_record_t *rec)
{
    if (bench_active(b)) {
        bench_abort_t why = safety(b, in);
        /* armed for flight or a broken clock: let go of the ESCs now */
        if (why == BENCH_ABORT_TIME || why == BENCH_ABORT_ARMED ||
            (why != BENCH_ABORT_NONE && !(b->cfg.abort_ramp_per_s > 0.0f))) {
            stop(b, BENCH_ABORTED, why);
        } else {
            float tau = (float)(in->t_us - b->t0_us) * 1e-6f;
            if (why != BENCH_ABORT_NONE && b->abort_reason == BENCH_ABORT_NONE) {
                /* stop, link loss or a limit: ramp down from the duty applied now */
                float d0 = b->duty > b->cfg.duty_max ? b->cfg.duty_max : b->duty;
                b->state = BENCH_RAMP_DOWN;
                b->abort_reason = why;
                b->seg_t0_s = tau;
                b->seg_duty0 = d0 > 0.0f ? d0 : 0.0f;
            }
            if (in->link_frame) b->t_link_us = in->t_us;
            b->t_last_us = in->t_us;
            const bench_profile_t *p = &b->cfg.profile;
            while (b->state == BENCH_RUNNING) {
                const bench_segment_t *s = &p->seg[b->seg];
                float len = seg_length_s(s);
                if (tau < b->seg_t0_s + len) {
                    b->duty = seg_duty(s, b->seg_duty0, tau - b->seg_t0_s);
                    break;
                }
                b->seg_t0_s += len;
                b->seg_duty0 = s->duty;
                if (++b->seg >= p->n_segments) {
                    b->state = BENCH_RAMP_DOWN; /* from what was applied, not above duty_max */
                    if (b->seg_duty0 > b->cfg.duty_max) b->seg_duty0 = b->cfg.duty_max;
                }
            }
            if (b->state == BENCH_RAMP_DOWN) {
                /* seg_t0_s is where the ramp started (profile end or abort), seg_duty0 its duty */
                int aborting = b->abort_reason != BENCH_ABORT_NONE;
                float rate = aborting ? b->cfg.abort_ramp_per_s : b->cfg.ramp_down_per_s;
                float d = b->seg_duty0 - rate * (tau - b->seg_t0_s);
                if (d <= 0.0f) stop(b, aborting ? BENCH_ABORTED : BENCH_DONE, b->abort_reason);
                else b->duty = d;
            }
        }
    }

    float d = b->duty;
    if (!bench_active(b) || !(d > 0.0f)) d = 0.0f; /* also catches NaN */
    if (d > b->cfg.duty_max) d = b->cfg.duty_max;
    int n = b->cfg.n_rotors;
    for (int i = 0; i < AR_MAX_ROTORS; i++)
        duty_out[i] = (i < n && (b->cfg.motor_mask & (1u << i))) ? d : 0.0f;

    if (rec) {
        memset(rec, 0, sizeof *rec);
        rec->t_us = in->t_us - b->t0_us;
        rec->seq = b->seq++;
        rec->state = (uint8_t)b->state;
        rec->abort_reason = (uint8_t)b->abort_reason;
        rec->duty = d;
        rec->vbat_v = measured(in->vbat_v);
        rec->current_a = fm_isfinitef(in->current_a) ? in->current_a : __builtin_nanf("");
        rec->motor_mask = (uint16_t)(b->cfg.motor_mask & 0xFFFFu);
        int k = 0;
        for (int i = 0; i < n && k < BENCH_LOG_MOTORS; i++)
            if (b->cfg.motor_mask & (1u << i)) rec->erpm[k++] = measured(in->erpm[i]);
        rec->n_erpm = k;
        for (; k < BENCH_LOG_MOTORS; k++) rec->erpm[k] = __builtin_nanf("");
    }
    return b->state;
}

/* ---- binary record ---- */

uint16_t bench_crc16(const uint8_t *data, size_t n)
{
    uint16_t crc = 0xFFFFu;
    for (size_t i = 0; i < n; i++) {
        crc ^= (uint16_t)((uint16_t)data[i] << 8);
        for (int b = 0; b < 8; b++)
            crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
    }
    return crc;
}

static void put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
}
static void put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)((v >> (8 * i)) & 0xFFu);
}
static uint16_t get16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* round x >= 0 to an unsigned integer no larger than max (NaN -> 0) */
static uint32_t round_u(float x, float max)
{
    if (!(x > 0.0f)) return 0;
    if (x >= max) return (uint32_t)max;
    return (uint32_t)(x + 0.5f);
}

void bench_record_encode(const bench_record_t *rec, uint8_t out[BENCH_RECORD_BYTES])
{
    memset(out, 0, BENCH_RECORD_BYTES);
    out[0] = BENCH_RECORD_SYNC;
    out[1] = BENCH_RECORD_TYPE;
    put32(out + 2, rec->t_us);
    put16(out + 6, rec->seq);
    out[8] = (uint8_t)((rec->state & 0x0Fu) | ((rec->abort_reason & 0x0Fu) << 4));
    uint8_t flags = 0;
    if (fm_isfinitef(rec->vbat_v) && rec->vbat_v >= 0.0f) flags |= 0x01u;
    if (fm_isfinitef(rec->current_a)) flags |= 0x02u;
    int n = rec->n_erpm < 0 ? 0 : (rec->n_erpm > BENCH_LOG_MOTORS ? BENCH_LOG_MOTORS : rec->n_erpm);
    for (int k = 0; k < n; k++)
        if (fm_isfinitef(rec->erpm[k]) && rec->erpm[k] >= 0.0f) flags |= (uint8_t)(0x04u << k);
    out[9] = flags;
    put16(out + 10, (uint16_t)round_u(rec->duty * 65535.0f, 65535.0f));
    put16(out + 12, (flags & 0x01u) ? (uint16_t)round_u(rec->vbat_v * 1000.0f, 65535.0f) : 0);
    if (flags & 0x02u) {
        float c = rec->current_a * 100.0f;
        int32_t ci = c >= 0.0f ? (int32_t)round_u(c, 32767.0f) : -(int32_t)round_u(-c, 32767.0f);
        put16(out + 14, (uint16_t)(ci & 0xFFFF));
    }
    put16(out + 16, rec->motor_mask);
    for (int k = 0; k < BENCH_LOG_MOTORS; k++)
        put32(out + 18 + 4 * k, (flags & (0x04u << k)) ? round_u(rec->erpm[k], 4294967040.0f) : 0);
    put16(out + 34, bench_crc16(out, 34));
}

int bench_record_decode(const uint8_t in[BENCH_RECORD_BYTES], bench_record_t *rec)
{
    if (in[0] != BENCH_RECORD_SYNC || in[1] != BENCH_RECORD_TYPE) return -1;
    if (get16(in + 34) != bench_crc16(in, 34)) return -1;
    bench_record_t r;
    memset(&r, 0, sizeof r);
    r.t_us = get32(in + 2);
    r.seq = get16(in + 6);
    r.state = (uint8_t)(in[8] & 0x0Fu);
    r.abort_reason = (uint8_t)(in[8] >> 4);
    uint8_t flags = in[9];
    r.duty = (float)get16(in + 10) / 65535.0f;
    r.vbat_v = (flags & 0x01u) ? (float)get16(in + 12) * 0.001f : __builtin_nanf("");
    r.current_a = (flags & 0x02u) ? (float)(int16_t)get16(in + 14) * 0.01f : __builtin_nanf("");
    r.motor_mask = get16(in + 16);
    int set = 0;
    for (int i = 0; i < 16; i++) set += (r.motor_mask >> i) & 1;
    r.n_erpm = set < BENCH_LOG_MOTORS ? set : BENCH_LOG_MOTORS;
    for (int k = 0; k < BENCH_LOG_MOTORS; k++)
        r.erpm[k] = (k < r.n_erpm && (flags & (0x04u << k))) ? (float)get32(in + 18 + 4 * k)
                                                               : __builtin_nanf("");
    *rec = r;
    return 0;
}

const char *bench_state_name(bench_state_t s)
{
    static const char *const names[] = {"idle", "running", "ramp-down", "done", "aborted"};
    return (unsigned)s < sizeof names / sizeof names[0] ? names[s] : "?";
}

const char *bench_abort_name(bench_abort_t a)
{
    static const char *const names[] = {"none",        "stop",         "link-lost", "armed",
                                        "overcurrent", "undervoltage", "clock"};
    return (unsigned)a < sizeof names / sizeof names[0] ? names[a] : "?";
}
