/* tests/bench/rc_m4/main.c - Cortex-M4 instruction counts of the RC path
 * (firmware/rc/rc_rx.h) in QEMU (netduinoplus2, -icount shift=3: SysTick
 * ticks / 1.344 = instructions; run.sh converts): a receiver's stream at its
 * frame rate (CRSF RC_CHANNELS_PACKED at 150 Hz with a LINK_STATISTICS frame
 * after every tenth; SBUS every 7 ms), every byte through rc_rx_feed, one
 * rc_rx_step per 1 ms period (attitude mode, armed, sticks moving), 3 s.
 * Mean and worst of a byte and of a period; the worst byte is the one that
 * completes a frame (CRC, channel unpacking). Semihosting output. */
#include <stdint.h>
#include <string.h>
#include "firmware/rc/rc_rx.h"
#include "tests/bench/alloc_m4/probe.h"

/* 16 x 11 bits, LSB first */
static void pack(const uint16_t v[16], uint8_t out[22])
{
    memset(out, 0, 22);
    for (int i = 0; i < 16 * 11; i++)
        if ((v[i / 11] >> (i % 11)) & 1u) out[i / 8] |= (uint8_t)(1u << (i % 8));
}

static rc_rx_t rx;

static void run(const char *name, rc_protocol_t proto)
{
    sh_puts(name);
    sh_puts("\n");
    rc_rx_init(&rx, proto, NULL, 0.001f);
    rc_vehicle_t v = {1, 1, 0.2f, {0.0f, 0.0f, 1.0f}, 0.4f};
    uint32_t byte_total = 0, byte_worst = 0, step_total = 0, step_worst = 0, n_bytes = 0, n_steps = 0;
    uint32_t period_us = proto == RC_PROTO_SBUS ? 7000u : 6667u, next_us = 500u, frames = 0;
    for (uint32_t k = 0; k < 3000; k++) {
        uint32_t now = 1000u * k;
        while (next_us + 1000u <= now) {
            uint16_t ch[16];
            for (int i = 0; i < 16; i++) ch[i] = (uint16_t)(992 + ((k * 7u + (uint32_t)i * 31u) % 400u) - 200);
            ch[4] = 1811; /* AUX1 on */
            uint8_t f[64], p[22];
            size_t n;
            pack(ch, p);
            if (proto == RC_PROTO_SBUS) {
                f[0] = 0x0F; memcpy(f + 1, p, 22); f[23] = 0; f[24] = 0; n = 25;
            } else {
                n = crsf_frame_build(CRSF_TYPE_RC_CHANNELS, p, 22, f, sizeof f);
                if (++frames % 10 == 0) {
                    uint8_t ls[10] = {60, 62, 100, 9, 0, 4, 3, 70, 100, 8};
                    n += crsf_frame_build(CRSF_TYPE_LINK_STATS, ls, 10, f + n, sizeof f - n);
                }
            }
            uint32_t byte_us = proto == RC_PROTO_SBUS ? 120u : 24u;
            for (size_t i = 0; i < n; i++) {
                uint32_t t0 = SYST_CVR;
                rc_rx_feed(&rx, f[i], next_us + byte_us * (uint32_t)i);
                uint32_t d = (t0 - SYST_CVR) & 0xFFFFFF;
                byte_total += d;
                n_bytes++;
                if (d > byte_worst) byte_worst = d;
            }
            next_us += period_us;
        }
        fc_cmd_t c;
        uint32_t t0 = SYST_CVR;
        rc_rx_step(&rx, now, &v, &c);
        uint32_t d = (t0 - SYST_CVR) & 0xFFFFFF;
        if (k >= 1000) { /* past the link-up */
            step_total += d;
            n_steps++;
            if (d > step_worst) step_worst = d;
        }
    }
    put_u("  stage (0 = ok) ", rx.fs.stage);
    put_u("  byte mean ticks ", byte_total / n_bytes);
    put_u("  byte worst ticks ", byte_worst);
    put_u("  step mean ticks ", step_total / n_steps);
    put_u("  step worst ticks ", step_worst);
    put_u("  sizeof(rc_rx_t) bytes ", (uint32_t)sizeof(rc_rx_t));
}

int main(void)
{
    SYST_RVR = 0xFFFFFF;
    SYST_CVR = 0;
    SYST_CSR = 5;
    run("crsf", RC_PROTO_CRSF);
    run("sbus", RC_PROTO_SBUS);
    return 0;
}
