/* host_sim/rc_sim.c - simulated radio and receiver (rc_sim.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "firmware/rc/crsf.h"
#include "firmware/rc/sbus.h"
#include "host_sim/rc_sim.h"

#define CRSF_BYTE_S (10.0 / 420000.0)
#define SBUS_BYTE_S (12.0 / 100000.0)

void rc_sim_cfg_default(rc_sim_cfg_t *c)
{
    memset(c, 0, sizeof *c);
    c->proto = -1;
    c->period_s = 1.0 / 150.0;
    c->seed = 7;
}

static int prob(const char *cmd, const cli_opt_t *o, size_t n, const char *name, double *out)
{
    const char *s = cli_get(o, n, name);
    if (!s) return 0;
    if (cli_number(s, out) || !(*out >= 0.0 && *out <= 1.0)) {
        fprintf(stderr, "anyrotor %s: %s must be a probability in [0, 1]\n", cmd, name);
        return 2;
    }
    return 0;
}

int rc_sim_cli(const char *cmd, const cli_opt_t *o, size_t n, rc_sim_cfg_t *c)
{
    const char *s = cli_get(o, n, "--rc");
    if (s) {
        if (strcmp(s, "crsf") == 0) c->proto = RC_PROTO_CRSF;
        else if (strcmp(s, "sbus") == 0) c->proto = RC_PROTO_SBUS;
        else { fprintf(stderr, "anyrotor %s: --rc must be crsf or sbus\n", cmd); return 2; }
    }
    int sbus = c->proto == RC_PROTO_SBUS;
    c->period_s = sbus ? 0.007 : 1.0 / 150.0;
    if ((s = cli_get(o, n, "--rc-rate"))) {
        double v;
        int ok = !cli_number(s, &v);
        if (sbus) ok = ok && (v == 7.0 || v == 14.0);
        else ok = ok && (v == 50.0 || v == 150.0 || v == 250.0 || v == 500.0);
        if (!ok) {
            fprintf(stderr, "anyrotor %s: --rc-rate must be %s\n", cmd,
                    sbus ? "7 or 14 (ms, SBUS)" : "50, 150, 250 or 500 (Hz, CRSF)");
            return 2;
        }
        c->period_s = sbus ? v * 1e-3 : 1.0 / v;
    }
    if (prob(cmd, o, n, "--rc-corrupt", &c->corrupt_p) || prob(cmd, o, n, "--rc-drop", &c->drop_p) ||
        prob(cmd, o, n, "--rc-gap", &c->gap_p))
        return 2;
    if ((s = cli_get(o, n, "--rc-dropout"))) {
        double v[2];
        if (cli_number_list(s, v, 2) != 2 || !(v[0] >= 0.0 && v[1] > 0.0)) {
            fprintf(stderr, "anyrotor %s: --rc-dropout must be T0,LEN (seconds, LEN > 0)\n", cmd);
            return 2;
        }
        c->dropout_t0_s = v[0];
        c->dropout_len_s = v[1];
    }
    c->log_path = cli_get(o, n, "--rc-log");
    return 0;
}

uint16_t rc_sim_stick_us(double x)
{
    if (!(x >= -1.0)) x = -1.0;
    if (x > 1.0) x = 1.0;
    return (uint16_t)lround(1500.0 + 500.0 * x);
}

void rc_sim_init(rc_sim_t *r, const rc_sim_cfg_t *cfg, float dt_s)
{
    memset(r, 0, sizeof *r);
    r->cfg = *cfg;
    if (r->cfg.proto < 0) r->cfg.proto = RC_PROTO_CRSF;
    if (!(r->cfg.period_s > 0)) r->cfg.period_s = r->cfg.proto == RC_PROTO_SBUS ? 0.007 : 1.0 / 150.0;
    for (int i = 0; i < RC_MAX_CHANNELS; i++) r->ch_us[i] = 1500;
    r->ch_us[2] = 1000; /* throttle low */
    r->ch_us[4] = 1000; /* arm switch off */
    r->rx_on = r->tx_on = 1;
    r->lq = 100;
    r->rng = cfg->seed * 2654435761u + 88172645463325252ull;
    r->next_frame_s = 0.0021; /* not in step with the control loop */
    rc_rx_init(&r->rx, (rc_protocol_t)r->cfg.proto, NULL, dt_s);
    crsf_tlm_init(&r->tlm, 0.0f);
    r->dt_s = dt_s;
    r->next_tlm_s = 0.02;
    r->screen.bat_pct = -1;
}

static double urand(rc_sim_t *r)
{
    r->rng ^= r->rng << 13;
    r->rng ^= r->rng >> 7;
    r->rng ^= r->rng << 17;
    return (double)(r->rng >> 11) * (1.0 / 9007199254740992.0);
}

/* the host's channel packing: an accumulator, 11 bits in at a time */
static void pack11(const uint16_t v[RC_MAX_CHANNELS], uint8_t out[22])
{
    uint64_t acc = 0;
    int bits = 0, o = 0;
    for (int i = 0; i < RC_MAX_CHANNELS; i++) {
        acc |= (uint64_t)(v[i] & 0x7FFu) << bits;
        bits += 11;
        while (bits >= 8) { out[o++] = (uint8_t)acc; acc >>= 8; bits -= 8; }
    }
}

static void push_byte(rc_sim_t *r, uint8_t b, double t_s)
{
    if (r->q_n == RC_SIM_QUEUE) return; /* cannot happen at these rates */
    int i = (r->q_head + r->q_n) % RC_SIM_QUEUE;
    r->q[i] = b;
    r->q_t_us[i] = (uint32_t)llround(t_s * 1e6);
    r->q_n++;
    r->bytes++;
    if (r->cfg.log_path) {
        if (r->log_n == r->log_cap) {
            size_t cap = r->log_cap ? 2 * r->log_cap : 65536;
            uint8_t *p = realloc(r->log, cap);
            if (!p) return;
            r->log = p;
            r->log_cap = cap;
        }
        r->log[r->log_n++] = b;
    }
}

/* one frame onto the wire from t_s, with the configured impairments */
static void send_frame(rc_sim_t *r, uint8_t *f, size_t n, double t_s, double byte_s)
{
    if (urand(r) < r->cfg.drop_p) { r->dropped++; return; }
    if (urand(r) < r->cfg.corrupt_p) {
        size_t bit = (size_t)(urand(r) * 8.0 * (double)n);
        f[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        r->corrupted++;
    }
    size_t cut = n;
    if (urand(r) < r->cfg.gap_p) { cut = n / 3; r->gapped++; }
    for (size_t i = 0; i < n; i++) push_byte(r, f[i], t_s + byte_s * (double)(i + 1) + (i >= cut ? 1e-3 : 0.0));
    r->sent++;
}

static void generate(rc_sim_t *r, double t_s)
{
    while (r->next_frame_s <= t_s) {
        double t0 = r->next_frame_s;
        r->next_frame_s += r->cfg.period_s;
        if (!r->rx_on) continue;
        if (t0 >= r->cfg.dropout_t0_s && t0 < r->cfg.dropout_t0_s + r->cfg.dropout_len_s) { r->silenced++; continue; }
        uint16_t v[RC_MAX_CHANNELS];
        uint8_t f[64];
        if (r->cfg.proto == RC_PROTO_SBUS) {
            for (int i = 0; i < RC_MAX_CHANNELS; i++) {
                long x = lround(((double)r->ch_us[i] - 880.0) * 8.0 / 5.0);
                v[i] = (uint16_t)(x < 0 ? 0 : (x > 2047 ? 2047 : x));
            }
            f[0] = 0x0F;
            pack11(v, f + 1);
            f[23] = r->tx_on ? 0x00 : (SBUS_FLAG_FRAME_LOST | SBUS_FLAG_FAILSAFE);
            f[24] = 0x00;
            send_frame(r, f, 25, t0, SBUS_BYTE_S);
            continue;
        }
        double t_next = t0;
        if (r->tx_on) {
            for (int i = 0; i < RC_MAX_CHANNELS; i++) {
                long x = lround(((double)r->ch_us[i] - 988.0) * 1639.0 / 1024.0 + 172.0);
                v[i] = (uint16_t)(x < 0 ? 0 : (x > 2047 ? 2047 : x));
            }
            uint8_t p[22];
            pack11(v, p);
            size_t n = crsf_frame_build(CRSF_TYPE_RC_CHANNELS, p, sizeof p, f, sizeof f);
            send_frame(r, f, n, t0, CRSF_BYTE_S);
            t_next = t0 + CRSF_BYTE_S * (double)(n + 4);
        }
        r->n_frames++;
        int stats = r->tx_on ? r->n_frames % 10 == 0 : t0 >= r->next_stats_s;
        if (stats) {
            r->next_stats_s = t0 + 0.1;
            int lq = r->tx_on ? r->lq : 0;
            uint8_t p[10] = {(uint8_t)(r->tx_on ? 60 : 120), (uint8_t)(r->tx_on ? 62 : 120), (uint8_t)lq,
                             (uint8_t)(int8_t)(r->tx_on ? 9 : -10), 0, 4, 3, 70, (uint8_t)lq, 8};
            size_t n = crsf_frame_build(CRSF_TYPE_LINK_STATS, p, sizeof p, f, sizeof f);
            send_frame(r, f, n, t_next, CRSF_BYTE_S);
        }
    }
}

/* the radio's side: one telemetry frame, parsed field by field as EdgeTX does */
static int be(const uint8_t *p, int n)
{
    int v = 0;
    for (int i = 0; i < n; i++) v = (v << 8) | p[i];
    return v;
}

static void radio_take(rc_radio_screen_t *s, const uint8_t *f, size_t n)
{
    if (n < 4 || f[0] != CRSF_SYNC || (size_t)f[1] + 2u != n || crsf_crc8(f + 2, n - 3u) != f[n - 1]) {
        s->bad++;
        return;
    }
    const uint8_t *p = f + 3;
    size_t len = n - 4u;
    if (f[2] == CRSF_TYPE_BATTERY && len == 8) {
        s->rxbt_v = be(p, 2) / 10.0;
        s->curr_a = be(p + 2, 2) / 10.0;
        s->capa_mah = be(p + 4, 3);
        s->bat_pct = p[7];
    } else if (f[2] == CRSF_TYPE_ATTITUDE && len == 6) {
        const double k = 180.0 / 3.14159265358979323846 / 10000.0;
        s->ptch_deg = (int16_t)be(p, 2) * k;
        s->roll_deg = (int16_t)be(p + 2, 2) * k;
        s->yaw_deg = (int16_t)be(p + 4, 2) * k;
    } else if (f[2] == CRSF_TYPE_FLIGHT_MODE && len >= 1 && len <= 16 && p[len - 1] == 0) {
        memcpy(s->fm, p, len);
    } else {
        s->bad++;
        return;
    }
    s->frames++;
}

/* every 20 ms the receiver's telemetry slot: the loop body's next frame to the radio */
static void telemetry(rc_sim_t *r, loop_t *lp, double t_s)
{
    if (r->cfg.proto != RC_PROTO_CRSF || t_s < r->next_tlm_s) return;
    r->next_tlm_s += 0.02;
    if (!r->rx_on || (t_s >= r->cfg.dropout_t0_s && t_s < r->cfg.dropout_t0_s + r->cfg.dropout_len_s)) return;
    uint8_t f[64];
    size_t n = loop_tx_rc_tlm(lp, f, sizeof f);
    radio_take(&r->screen, f, n);
}

void rc_sim_attach(rc_sim_t *r, loop_t *lp)
{
    loop_attach_rc(lp, &r->rx, r->cfg.proto == RC_PROTO_CRSF ? &r->tlm : NULL);
}

void rc_sim_step(rc_sim_t *r, loop_t *lp, double t_s)
{
    telemetry(r, lp, t_s);
    generate(r, t_s);
    uint32_t now_us = (uint32_t)llround(t_s * 1e6);
    while (r->q_n > 0 && (int32_t)(r->q_t_us[r->q_head] - now_us) <= 0) {
        loop_rx_rc(lp, &r->q[r->q_head], 1, r->q_t_us[r->q_head], 0);
        r->q_head = (r->q_head + 1) % RC_SIM_QUEUE;
        r->q_n--;
    }
}

int rc_sim_finish(rc_sim_t *r, const char *cmd)
{
    int rc = 0;
    if (r->cfg.log_path) {
        FILE *f = fopen(r->cfg.log_path, "wb");
        if (!f || fwrite(r->log, 1, r->log_n, f) != r->log_n || fclose(f) != 0) {
            fprintf(stderr, "anyrotor %s: cannot write %s\n", cmd, r->cfg.log_path);
            rc = -1;
        }
    }
    free(r->log);
    r->log = NULL;
    r->log_n = r->log_cap = 0;
    return rc;
}
