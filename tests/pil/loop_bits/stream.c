/* tests/pil/loop_bits/stream.c - one synthetic flight's inputs, the same bits
 * on every build (float32 arithmetic and the firmware's own fm_sinf only, no
 * libm), through loop_step, and a hash of what comes out: built for the host
 * (host_main.c) and for the Cortex-M4 (m4_main.c), the hashes must agree
 * (tests/pil/loop_bits.sh): the loop body - filters with their moving
 * notches, command selection, fc_step - gives the same ESC stream in SITL and
 * on the board (issue 13 point 2). The inputs close a loop through the
 * flight stack itself: the IMU shakes at the rotor speeds the observer holds,
 * the eRPM reads them back, the battery sags with the duties. */
#include "tests/pil/loop_bits/stream.h"

#include <string.h>
#include "model/fmath.h"

static uint32_t fnv(uint32_t h, const void *p, size_t n)
{
    const uint8_t *b = p;
    for (size_t i = 0; i < n; i++) h = (h ^ b[i]) * 16777619u;
    return h;
}

uint32_t loop_bits_run(loop_t *lp, const airframe_t *af, float rate_hz, int periods, int *state_out)
{
    const float dt = 1.0f / rate_hz, two_pi = 2.0f * FM_PI_F;
    if (loop_init(lp, af, dt, NULL)) return 0;
    const int n = lp->fc.n;
    float th[AR_MAX_ROTORS];
    for (int i = 0; i < AR_MAX_ROTORS; i++) th[i] = 0.7f * (float)i;
    fc_cmd_t cmd;
    fc_cmd_neutral(&cmd);
    cmd.link_alive = 1;
    cmd.mode = FC_MODE_POSITION;
    cmd.waypoint = 1;
    fc_output_t out;
    memset(&out, 0, sizeof out);
    uint32_t h = 2166136261u;
    for (int k = 0; k < periods; k++) {
        const float t = (float)k * dt;
        const uint32_t t_us = (uint32_t)k * (uint32_t)(1000000.0f / rate_hz + 0.5f);
        loop_sample_t s;
        memset(&s, 0, sizeof s);
        s.t_us = t_us;
        float vib = 0.0f, vib2 = 0.0f, duty_sum = 0.0f;
        for (int i = 0; i < n; i++) {
            const float phi = lp->fc.mix.obs.phi_rad_s[i];
            th[i] += phi * dt;
            if (th[i] > two_pi) th[i] -= two_pi * (float)(int)(th[i] / two_pi);
            vib += 0.2f * fm_sinf(th[i]);
            vib2 += 0.1f * fm_sinf(2.0f * th[i] + 0.3f);
            s.erpm[i] = phi * (1.0f + 0.01f * fm_sinf(7.0f * t + (float)i)) / lp->rad_s_per_erpm;
            duty_sum += out.duty[i];
        }
        s.erpm_valid = n >= 32 ? 0xffffffffu : ((1u << n) - 1u);
        s.gyro_rad_s[0] = 0.05f * fm_sinf(two_pi * 1.3f * t) + vib + 1e-3f * (float)(k % 7);
        s.gyro_rad_s[1] = 0.04f * fm_sinf(two_pi * 0.7f * t + 1.0f) + vib2 + 1e-3f * (float)(k % 5);
        s.gyro_rad_s[2] = 0.02f * fm_sinf(two_pi * 0.2f * t) + vib2;
        s.accel_m_s2[0] = 0.1f * fm_sinf(two_pi * 0.5f * t) + vib;
        s.accel_m_s2[1] = 0.1f * fm_sinf(two_pi * 0.4f * t + 2.0f);
        s.accel_m_s2[2] = 9.80665f + 2.0f * vib2 + 2e-3f * (float)(k % 3);
        s.vbat_v = 16.0f - 0.5f * duty_sum / (float)(n > 0 ? n : 1);
        s.ibat_a = 2.0f * duty_sum;
        if (k % (int)(rate_hz / 50.0f) == 0) {
            s.ext_pos_new = s.ext_yaw_new = 1;
            s.ext_pos_w_m[0] = 0.01f * fm_sinf(t);
            s.ext_pos_w_m[2] = t > 1.0f ? 0.3f * (t - 1.0f) : 0.0f;
            s.ext_yaw_rad = 0.01f * fm_sinf(0.5f * t);
        }
        cmd.arm = t >= 0.5f;
        cmd.p_w_m[2] = t >= 0.8f ? 1.0f : 0.0f;
        loop_put_cmd(lp, CMD_SRC_LINK, &cmd, t_us);
        loop_step(lp, &s, &out);
        h = fnv(h, out.dshot_value, (size_t)n * sizeof out.dshot_value[0]);
        h = fnv(h, out.duty, (size_t)n * sizeof out.duty[0]);
        h = fnv(h, lp->in.gyro_rad_s, sizeof lp->in.gyro_rad_s);
        h = fnv(h, lp->in.accel_m_s2, sizeof lp->in.accel_m_s2);
        h = fnv(h, &out.tlm.state, sizeof out.tlm.state);
    }
    if (state_out) *state_out = out.tlm.state;
    return h;
}
