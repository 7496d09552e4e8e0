/* firmware/rc/rc_rx.c - the RC receiver as a command source (rc_rx.h). */
#include <string.h>
#include "firmware/estimator.h"
#include "firmware/failsafe.h"
#include "firmware/rc/rc_rx.h"
#include "model/fmath.h"

int rc_rx_init(rc_rx_t *rx, rc_protocol_t proto, const rc_settings_t *s, float dt_s)
{
    memset(rx, 0, sizeof *rx);
    rc_settings_t d;
    rc_settings_default(&d);
    int bad = s && rc_settings_check(s) != 0;
    rc_map_init(&rx->map, (s && !bad) ? s : &d, dt_s);
    rx->proto = proto == RC_PROTO_SBUS ? RC_PROTO_SBUS : RC_PROTO_CRSF;
    if (rx->proto == RC_PROTO_SBUS) sbus_init(&rx->dec.sbus);
    else crsf_init(&rx->dec.crsf);
    rc_fs_init(&rx->fs);
    rx->stage_prev = (uint8_t)rx->fs.stage;
    return bad ? -1 : 0;
}

int rc_rx_feed(rc_rx_t *rx, uint8_t byte, uint32_t t_us)
{
    const rc_frame_t *f;
    if (rx->proto == RC_PROTO_SBUS) {
        if (!sbus_feed(&rx->dec.sbus, byte, t_us)) return 0;
        f = &rx->dec.sbus.last;
    } else {
        if (crsf_feed(&rx->dec.crsf, byte, t_us) != CRSF_GOT_CHANNELS) {
            rx->frame.lq = rx->dec.crsf.last.lq; /* link statistics between channel frames */
            return 0;
        }
        f = &rx->dec.crsf.last;
    }
    rx->frame = *f;
    rx->seen = 1;
    rx->frame_new = 1;
    rc_map_frame(&rx->map, t_us);
    return 1;
}

const rc_counters_t *rc_rx_counters(const rc_rx_t *rx)
{
    return rx->proto == RC_PROTO_SBUS ? &rx->dec.sbus.cnt : &rx->dec.crsf.cnt;
}

static void push(rc_rx_t *rx, uint32_t now_us, uint8_t from, uint8_t to, uint8_t reason)
{
    tlm_event_t e;
    e.t_ms = now_us / 1000u;
    e.kind = TLM_EV_RC;
    e.from = from;
    e.to = to;
    e.reason = reason;
    e.arg = 0;
    if (rx->ev_n == RC_EVENT_QUEUE) { /* drop the oldest */
        rx->ev_head = (uint8_t)((rx->ev_head + 1u) % RC_EVENT_QUEUE);
        rx->ev_n--;
        rx->ev_dropped++;
    }
    rx->ev[(rx->ev_head + rx->ev_n) % RC_EVENT_QUEUE] = e;
    rx->ev_n++;
}

int rc_rx_pop_event(rc_rx_t *rx, tlm_event_t *ev)
{
    if (!rx->ev_n) return 0;
    *ev = rx->ev[rx->ev_head];
    rx->ev_head = (uint8_t)((rx->ev_head + 1u) % RC_EVENT_QUEUE);
    rx->ev_n--;
    return 1;
}

static uint32_t us_of(float s) { return (uint32_t)(s * 1e6f + 0.5f); }

int rc_rx_step(rc_rx_t *rx, uint32_t now_us, const rc_vehicle_t *v, fc_cmd_t *cmd)
{
    const rc_settings_t *s = &rx->map.set;
    uint8_t stage = (uint8_t)rx->fs.stage;
    if (rx->frame_new) {
        rx->frame_new = 0;
        rc_sticks_from_us(s, rx->frame.us, &rx->sticks);
        if (!rx->boot_checked) {
            rx->boot_checked = 1;
            rx->switch_prev = rx->sticks.arm_switch;
            if (rx->sticks.arm_switch && !v->armed) {
                rx->arm_latch = 1;
                push(rx, now_us, stage, stage, RC_R_ARM_SWITCH_AT_BOOT);
            }
        }
    }
    if (!rx->seen) return 0;

    /* the link check */
    uint8_t why = RC_R_NONE;
    if ((int32_t)(now_us - rx->frame.t_us) > (int32_t)us_of(s->rx_timeout_s)) why = RC_R_NO_FRAMES;
    else if (rx->frame.failsafe) why = RC_R_RX_FAILSAFE;
    if (rx->frame.lq != RC_LQ_NONE && rx->frame.lq < (int16_t)s->lq_min) {
        if (!rx->lq_low) { rx->lq_low = 1; rx->lq_low_since_us = now_us; }
        if (why == RC_R_NONE && (uint32_t)(now_us - rx->lq_low_since_us) >= us_of(s->lq_low_s)) why = RC_R_LOW_LQ;
    } else {
        rx->lq_low = 0;
    }
    int good = why == RC_R_NONE;
    const rc_sticks_t *st = &rx->sticks;
    rc_fs_in_t fi;
    fi.link_bad = !good;
    fi.why = why;
    fi.sticks_near = fm_fabsf(st->x[RC_ROLL]) <= s->recover_stick && fm_fabsf(st->x[RC_PITCH]) <= s->recover_stick &&
                     fm_fabsf(st->x[RC_YAW]) <= s->recover_stick &&
                     fm_fabsf(st->x[RC_THROTTLE] - RC_HOVER_STICK) <= s->recover_thr;
    fi.armed = v->armed;
    fi.pos_ok = v->pos_ok;
    rc_fs_event_t fe;
    if (rc_fs_step(&rx->fs, s, &fi, now_us, &fe)) {
        push(rx, now_us, fe.from, fe.to, fe.reason);
        if (fe.to == RC_FS_HOVER || fe.to == RC_FS_LAND) {
            memcpy(rx->hover_p, v->p_w_m, sizeof rx->hover_p);
            rx->hover_yaw = v->yaw_rad;
        }
    }
    stage = (uint8_t)rx->fs.stage;

    /* the arm switch */
    int sw = st->arm_switch;
    if (good) {
        if (!sw) rx->arm_latch = 0;
        if (sw && !rx->switch_prev && !v->armed && stage != RC_FS_OK && !rx->arm_latch) {
            rx->arm_latch = 1;
            push(rx, now_us, stage, stage, RC_R_ARM_IN_FAILSAFE);
        }
        if (sw && !v->armed && stage != RC_FS_OK) rx->arm_latch = 1;
        rx->switch_prev = (uint8_t)sw;
    }
    uint8_t arm = good ? (uint8_t)(sw && (!rx->arm_latch || v->armed)) : v->armed;

    fc_cmd_t pc;
    rc_map_step(&rx->map, st, v, &pc);
    if (rx->fs.kill && v->armed) { /* the blind landing timed out: motors off */
        fc_cmd_neutral(cmd);
        cmd->link_alive = 1;
        return 1;
    }
    switch (stage) {
    case RC_FS_OK:
        *cmd = pc;
        rx->held = pc;
        break;
    case RC_FS_HOLD:
        *cmd = rx->held;
        break;
    case RC_FS_HOVER:
        fc_cmd_neutral(cmd);
        cmd->mode = FC_MODE_POSITION;
        cmd->waypoint = 1;
        memcpy(cmd->p_w_m, rx->hover_p, sizeof cmd->p_w_m);
        cmd->yaw_rad = rx->hover_yaw;
        break;
    case RC_FS_LAND: {
        fc_cmd_neutral(cmd);
        cmd->land = 1;
        cmd->yaw_rad = rx->hover_yaw;
        if (v->pos_ok) {
            cmd->mode = FC_MODE_POSITION;
            cmd->waypoint = 1;
            memcpy(cmd->p_w_m, rx->hover_p, sizeof cmd->p_w_m);
        } else {
            float sh, ch;
            fm_sincosf(0.5f * rx->hover_yaw, &sh, &ch);
            cmd->mode = FC_MODE_ATTITUDE;
            cmd->q_bw[0] = ch;
            cmd->q_bw[3] = sh;
            cmd->throttle = v->hover_throttle;
        }
        break;
    }
    default: /* idle */
        if (!good) return 0;
        *cmd = pc;
        break;
    }
    cmd->arm = arm;
    cmd->link_alive = 1;
    return 1;
}

void rc_vehicle_from_tlm(const fc_telemetry_t *t, float hover_throttle, rc_vehicle_t *v)
{
    v->armed = (uint8_t)fs_is_armed((fs_state_t)t->state);
    v->pos_ok = t->pos_ok;
    v->yaw_rad = est_yaw_of(t->q_est);
    memcpy(v->p_w_m, t->p_est_m, sizeof v->p_w_m);
    v->hover_throttle = hover_throttle;
}
