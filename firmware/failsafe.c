/* firmware/failsafe.c - sensor monitor and arming/failsafe state machine
 * (failsafe.h has the transition table). */
#include <string.h>
#include "firmware/failsafe.h"
#include "model/fmath.h"

static uint32_t periods(float t_s, float dt_s)
{
    if (!(dt_s > 0.0f) || !(t_s > 0.0f)) return 1;
    float n = t_s / dt_s + 0.5f;
    return n > 4e9f ? 4000000000u : (uint32_t)n;
}

static uint32_t inc(uint32_t n) { return n < 0xffffffffu ? n + 1 : n; }

void fs_init(failsafe_t *fs, const fs_cfg_t *cfg)
{
    memset(fs, 0, sizeof *fs);
    fs->cfg = *cfg;
    fs->state = FS_DISARMED;
    fs->reason = FS_R_NONE;
    fs->prev_arm_request = 1; /* a switch already on at power-up does not arm */
    /* times as whole periods: exact, where summed float periods drift */
    fs->n_link = periods(cfg->link_timeout_s, cfg->dt_s);
    fs->n_hold = periods(cfg->hold_s, cfg->dt_s);
    fs->n_crash = periods(cfg->crash_s, cfg->dt_s);
    fs->n_landed = periods(cfg->land_detect_s, cfg->dt_s);
    fs->n_ready = periods(cfg->ready_s, cfg->dt_s);
}

void fs_sensors_init(fs_sensors_t *s)
{
    memset(s, 0, sizeof *s);
}

/* NaN or inf in any component: x * 0 is NaN exactly then (IEEE 754) */
static int vec_bad(const float v[3]) { return !((v[0] * 0.0f + v[1] * 0.0f + v[2] * 0.0f) == 0.0f); }

static int vec_over(const float v[3], float lim)
{
    return fm_fabsf(v[0]) > lim || fm_fabsf(v[1]) > lim || fm_fabsf(v[2]) > lim;
}

/* count bit-identical repeats: a stuck sensor (or bus) repeats its last word */
static int same_count(float last[3], const float now[3], int count)
{
    uint32_t diff = 0; /* the bits, compared as words (memcmp without the call) */
    for (int k = 0; k < 3; k++) {
        uint32_t a, b;
        memcpy(&a, &last[k], sizeof a);
        memcpy(&b, &now[k], sizeof b);
        diff |= a ^ b;
        memcpy(&last[k], &b, sizeof b);
    }
    if (diff) return 0;
    return count < 1000000 ? count + 1 : count;
}

uint32_t fs_sensors_check(fs_sensors_t *s, const fs_cfg_t *cfg, const float gyro[3],
                          const float acc[3], float vbat_v)
{
    uint32_t f = 0;
    if (vec_bad(gyro)) f |= FS_SENS_GYRO_NAN;
    else if (vec_over(gyro, cfg->gyro_max_rad_s)) f |= FS_SENS_GYRO_RANGE;
    s->gyro_same = same_count(s->last_gyro, gyro, s->gyro_same);
    if (s->gyro_same + 1 >= cfg->frozen_samples) f |= FS_SENS_GYRO_FROZEN;

    if (vec_bad(acc)) f |= FS_SENS_ACC_NAN;
    else if (vec_over(acc, cfg->accel_max_m_s2)) f |= FS_SENS_ACC_RANGE;
    s->acc_same = same_count(s->last_acc, acc, s->acc_same);
    if (s->acc_same + 1 >= cfg->frozen_samples) f |= FS_SENS_ACC_FROZEN;

    /* a broken reading (NaN, above the range) at once; a low one only when it
     * lasts (motors spinning up sag the pack for a moment) */
    if (!(vbat_v <= cfg->vbat_max_v)) f |= FS_SENS_VBAT; /* NaN fails too */
    s->vbat_low_n = vbat_v < cfg->vbat_min_v ? s->vbat_low_n + 1 : 0;
    if (s->vbat_low_n >= cfg->vbat_low_samples) f |= FS_SENS_VBAT;
    s->faults = f;
    return f;
}

static int go(failsafe_t *fs, fs_state_t to, fs_reason_t why, fs_event_t *ev)
{
    ev->from = fs->state;
    ev->to = to;
    ev->reason = why;
    fs->state = to;
    fs->reason = why;
    fs->crash_n = fs->landed_n = fs->hold_n = 0;
    return 1;
}

static fs_reason_t arm_refusal(const failsafe_t *fs, const fs_inputs_t *in)
{
    const fs_cfg_t *c = &fs->cfg;
    if (!in->link_alive) return FS_R_REFUSE_LINK;
    if (!in->airframe_ok) return FS_R_REFUSE_AIRFRAME;
    if ((in->sensor_faults & (FS_SENS_GYRO_ANY | FS_SENS_ACC_ANY | FS_SENS_VBAT)) || !in->estimate_ready ||
        fs->healthy_n < fs->n_ready)
        return FS_R_REFUSE_SENSORS;
    if (in->needs_position && !in->pos_ok) return FS_R_REFUSE_POSITION;
    if (!in->thrust_low) return FS_R_REFUSE_THROTTLE;
    if (!(in->tilt_rad <= c->arm_tilt_max_rad)) return FS_R_REFUSE_TILT;
    return FS_R_NONE;
}

int fs_step(failsafe_t *fs, const fs_inputs_t *in, fs_event_t *ev)
{
    const fs_cfg_t *c = &fs->cfg;
    int rising = in->arm_request && !fs->prev_arm_request;
    if (in->link_alive) fs->prev_arm_request = in->arm_request; /* a dead link's switch is stale */
    fs->healthy_n = (in->sensor_faults & (FS_SENS_GYRO_ANY | FS_SENS_ACC_ANY | FS_SENS_VBAT)) ? 0 : inc(fs->healthy_n);
    fs->link_lost_n = in->link_alive ? 0 : inc(fs->link_lost_n);

    if (fs->state == FS_DISARMED) {
        if (!rising) return 0;
        fs_reason_t r = arm_refusal(fs, in);
        if (r != FS_R_NONE) {
            ev->from = ev->to = FS_DISARMED;
            ev->reason = r;
            return 1;
        }
        return go(fs, FS_ARMED, FS_R_ARM_REQUEST, ev);
    }

    /* armed: the most severe condition first */
    if (in->link_alive && !in->arm_request) return go(fs, FS_DISARMED, FS_R_DISARM_REQUEST, ev);
    if (in->sensor_faults & FS_SENS_GYRO_ANY) return go(fs, FS_DISARMED, FS_R_GYRO_FAULT, ev);
    fs->crash_n = !(in->att_error_rad <= c->crash_angle_rad) ? inc(fs->crash_n) : 0; /* NaN counts */
    if (fs->crash_n >= fs->n_crash) return go(fs, FS_DISARMED, FS_R_CRASH, ev);
    if (fs->state == FS_LAND) {
        fs->landed_n = in->landed ? inc(fs->landed_n) : 0;
        if (fs->landed_n >= fs->n_landed) return go(fs, FS_DISARMED, FS_R_LANDED, ev);
        return 0;
    }
    if (in->sensor_faults & FS_SENS_ACC_ANY) return go(fs, FS_LAND, FS_R_ACCEL_FAULT, ev);
    if (in->sensor_faults & FS_SENS_VBAT) return go(fs, FS_LAND, FS_R_VBAT_FAULT, ev);
    if (in->needs_position && !in->pos_ok) return go(fs, FS_LAND, FS_R_POS_LOST, ev);
    if (fs->state == FS_ARMED) {
        if (in->link_alive && in->land_request) return go(fs, FS_LAND, FS_R_LAND_REQUEST, ev);
        if (fs->link_lost_n >= fs->n_link) return go(fs, FS_HOLD, FS_R_LINK_LOST, ev);
        return 0;
    }
    /* HOLD */
    if (in->link_alive) return go(fs, FS_ARMED, FS_R_LINK_BACK, ev);
    fs->hold_n = inc(fs->hold_n);
    if (fs->hold_n >= fs->n_hold) return go(fs, FS_LAND, FS_R_HOLD_TIMEOUT, ev);
    return 0;
}

const char *fs_state_name(fs_state_t s)
{
    static const char *const names[FS_STATE_COUNT] = {"disarmed", "armed", "hold", "land"};
    return (unsigned)s < FS_STATE_COUNT ? names[s] : "?";
}

const char *fs_reason_name(fs_reason_t r)
{
    static const char *const names[FS_REASON_COUNT] = {
        "none", "arm request", "disarm request", "link lost", "link back", "hold timeout", "landed",
        "gyro fault", "accel fault", "battery voltage fault", "position lost", "crash",
        "refused: sensors", "refused: airframe", "refused: throttle", "refused: link",
        "refused: tilt", "refused: position", "land request"};
    return (unsigned)r < FS_REASON_COUNT ? names[r] : "?";
}
