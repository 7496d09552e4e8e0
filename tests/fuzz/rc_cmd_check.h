/* tests/fuzz/rc_cmd_check.h - the RC command source's invariant, shared by the
 * CRSF and SBUS fuzz targets: every command it yields is valid (mode in
 * range, flags 0/1, link alive, throttle in [0, 1], a unit quaternion, every
 * setpoint finite); abort() otherwise. */
#ifndef TESTS_FUZZ_RC_CMD_CHECK_H
#define TESTS_FUZZ_RC_CMD_CHECK_H

#include <math.h>
#include <stdlib.h>
#include "firmware/cmd_source.h"

static inline void rc_cmd_check(const fc_cmd_t *c)
{
    if (c->mode >= FC_MODE_COUNT || c->arm > 1 || c->link_alive != 1 || c->land > 1) abort();
    if (!(c->throttle >= 0.0f && c->throttle <= 1.0f)) abort();
    float n = 0.0f;
    for (int k = 0; k < 4; k++) n += c->q_bw[k] * c->q_bw[k];
    if (!(fabsf(n - 1.0f) < 1e-3f)) abort();
    for (int k = 0; k < 3; k++)
        if (!isfinite(c->p_w_m[k]) || !isfinite(c->v_w_m_s[k]) || !isfinite(c->rate_b_rad_s[k])) abort();
    if (!isfinite(c->yaw_rad)) abort();
}

#endif
