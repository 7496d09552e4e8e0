/* firmware/rc/rc_failsafe.c - RC failsafe stages (rc_failsafe.h). */
#include "firmware/rc/rc_failsafe.h"

void rc_fs_init(rc_fs_t *fs)
{
    fs->stage = RC_FS_IDLE; /* no link yet: recovery (the first good second) makes it OK */
    fs->t_stage_us = 0;
    fs->good_since_us = 0;
    fs->good = 0;
    fs->was_up = 0;
    fs->kill = 0;
}

static uint32_t us_of(float s) { return s > 0.0f ? (uint32_t)(s * 1e6f + 0.5f) : 0u; }

static int go(rc_fs_t *fs, rc_fs_stage_t to, rc_reason_t why, uint32_t now_us, rc_fs_event_t *ev)
{
    ev->from = (uint8_t)fs->stage;
    ev->to = (uint8_t)to;
    ev->reason = (uint8_t)why;
    fs->stage = to;
    fs->t_stage_us = now_us;
    return 1;
}

int rc_fs_step(rc_fs_t *fs, const rc_settings_t *s, const rc_fs_in_t *in, uint32_t now_us, rc_fs_event_t *ev)
{
    if (in->link_bad) fs->good = 0;
    else if (!fs->good) { fs->good = 1; fs->good_since_us = now_us; }
    int recovered = fs->good && (uint32_t)(now_us - fs->good_since_us) >= us_of(s->fs_recover_s);
    uint32_t in_stage = now_us - fs->t_stage_us;
    switch (fs->stage) {
    case RC_FS_OK:
        if (in->link_bad) return go(fs, in->armed ? RC_FS_HOLD : RC_FS_IDLE, (rc_reason_t)in->why, now_us, ev);
        return 0;
    case RC_FS_HOLD:
        if (!in->armed) return go(fs, RC_FS_IDLE, RC_R_DISARMED, now_us, ev);
        if (recovered && in->sticks_near) return go(fs, RC_FS_OK, RC_R_RECOVERED, now_us, ev);
        if (in_stage >= us_of(s->fs_hold_s))
            return in->pos_ok ? go(fs, RC_FS_HOVER, RC_R_HOLD_ELAPSED, now_us, ev)
                              : go(fs, RC_FS_LAND, RC_R_NO_POSITION, now_us, ev);
        return 0;
    case RC_FS_HOVER:
        if (!in->armed) return go(fs, RC_FS_IDLE, RC_R_DISARMED, now_us, ev);
        if (recovered && in->sticks_near) return go(fs, RC_FS_OK, RC_R_RECOVERED, now_us, ev);
        if (!in->pos_ok) return go(fs, RC_FS_LAND, RC_R_NO_POSITION, now_us, ev);
        if (in_stage >= us_of(s->fs_hover_s)) return go(fs, RC_FS_LAND, RC_R_HOVER_ELAPSED, now_us, ev);
        return 0;
    case RC_FS_LAND:
        if (!in->armed) return go(fs, RC_FS_IDLE, RC_R_DISARMED, now_us, ev);
        if (in->pos_ok) fs->t_stage_us = now_us; /* the timeout counts blind descent only */
        else if (in_stage >= us_of(s->fs_land_max_s)) {
            fs->kill = 1;
            return go(fs, RC_FS_IDLE, RC_R_LAND_TIMEOUT, now_us, ev);
        }
        return 0;
    case RC_FS_IDLE:
    default:
        if (!in->armed) fs->kill = 0;
        if (fs->good && !fs->was_up) { fs->was_up = 1; return go(fs, RC_FS_OK, RC_R_LINK_UP, now_us, ev); }
        if (recovered) return go(fs, RC_FS_OK, RC_R_RECOVERED, now_us, ev);
        return 0;
    }
}

const char *rc_fs_stage_name(rc_fs_stage_t s)
{
    static const char *const n[RC_FS_STAGE_COUNT] = {"ok", "hold sticks", "hover in place", "land", "idle"};
    return (unsigned)s < RC_FS_STAGE_COUNT ? n[s] : "?";
}

const char *rc_reason_name(rc_reason_t r)
{
    static const char *const n[RC_R_COUNT] = {
        "none", "no frames", "receiver failsafe flag", "low link quality", "hold elapsed",
        "no position source", "hover elapsed", "disarmed", "link recovered", "arm switch on at boot",
        "RC failsafe active", "link up", "land timeout"};
    return (unsigned)r < RC_R_COUNT ? n[r] : "?";
}
