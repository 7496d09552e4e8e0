/* firmware/cmd_source.h - where the flight stack's one command comes from.
 *
 * A command source (the anyrotor link, an RC receiver, a ground station) keeps
 * the last command it delivered and when; it is fresh while that is younger
 * than its own timeout. Times are microseconds of a free-running 32-bit clock
 * (wraps every 71 min: ages are unsigned differences). Portable, no heap.
 *
 * The rule (cmd_select), in two halves by the vehicle's state, which the
 * caller reports after every fc_step (cmd_select_vehicle):
 *  - Disarmed: the command of the first fresh source in priority order
 *    (default: RC, ground station, link: a pilot's radio overrides a script).
 *    The source selected in the period the vehicle arms becomes its OWNER.
 *  - Armed: only the owner's command is flown. Its arm = 0 disarms (the owner
 *    can always disarm); no other source's command reaches the flight stack,
 *    however fresh, so a bystander's neutral or disarmed command (arm = 0)
 *    can never disarm a flying vehicle. When the owner is stale, its last
 *    command goes on with link_alive = 0: the flight stack's failsafe (hold,
 *    land, disarm; firmware/failsafe.h) - never a lower-priority source.
 *  - Takeover (armed): another fresh source takes the vehicle over only by a
 *    deliberate act, a rising edge of its arm flag (its arm switch turned on,
 *    a ground station's ARM) delivered while the vehicle is armed, and only
 *    when it has a higher priority than the owner, or the owner is stale, or
 *    the owner flies its own failsafe (cmd_source_failsafe: an RC receiver in
 *    its hold / hover / land stages). It is then the owner. An edge counts
 *    in the first selection after it arrived: refused, it is forgotten (the
 *    source must drop its arm and raise it again); edges from before the
 *    arming do not count either.
 *  - Disarmed again: no owner.
 * With no source fresh at all (disarmed), the last selected command repeats
 * with link_alive = 0. */
#ifndef FIRMWARE_CMD_SOURCE_H
#define FIRMWARE_CMD_SOURCE_H

#include <stdint.h>

typedef enum { FC_MODE_POSITION = 0, FC_MODE_ATTITUDE, FC_MODE_RATE, FC_MODE_COUNT } fc_mode_t;

/* Pilot / ground-station commands, as the link last delivered them. */
typedef struct {
    uint8_t mode;               /* fc_mode_t */
    uint8_t arm;                /* arm switch (arming needs its rising edge) */
    uint8_t link_alive;         /* a valid command frame arrived recently (link layer) */
    uint8_t land;               /* 1: land where the vehicle is, then disarm (a ground
                                 * station's LAND; an RC failsafe's descent) */
    uint8_t waypoint;           /* position mode: 1 = p is a waypoint the onboard reference
                                 * approaches; 0 = (p, v, a) is the setpoint itself */
    float p_w_m[3], v_w_m_s[3], a_w_m_s2[3];
    float yaw_rad;              /* heading (position mode) */
    uint8_t use_q;              /* position mode, fully actuated: hold q_bw */
    float q_bw[4];              /* attitude setpoint (attitude mode; see use_q) */
    float rate_b_rad_s[3];      /* rate mode */
    float throttle;             /* attitude/rate modes: [0, 1] of the thrust limit */
} fc_cmd_t;

/* A command block with everything neutral (position mode, level, disarmed). */
void fc_cmd_neutral(fc_cmd_t *c);

typedef enum { CMD_SRC_LINK = 0, CMD_SRC_RC, CMD_SRC_GCS, CMD_SRC_COUNT } cmd_src_t;

typedef struct {
    fc_cmd_t cmd;               /* the last command this source delivered */
    uint32_t last_us;           /* when it arrived */
    uint32_t timeout_us;        /* fresh while now - last_us < timeout_us */
    uint8_t seen;               /* a command arrived since init */
    uint8_t lost;               /* the source says its own link is down (RC failsafe flag) */
    uint8_t arm_edge;           /* its arm rose (0 -> 1) while armed, not yet looked at: a bid */
    uint8_t own_fs;             /* it flies its own failsafe (cmd_source_failsafe) */
} cmd_source_t;

typedef struct {
    cmd_source_t src[CMD_SRC_COUNT];
    uint8_t order[CMD_SRC_COUNT]; /* priority, first is highest (cmd_src_t values) */
    uint8_t selected;           /* source of the last fresh selection; CMD_SRC_COUNT: none yet */
    uint8_t armed;              /* the vehicle as the caller last reported it */
    uint8_t owner;              /* the source flying the armed vehicle; CMD_SRC_COUNT: none */
    uint32_t takeovers;         /* ownership changes while armed */
} cmd_select_t;

/* Every source unseen, neutral command, default order; timeout_us per source. */
void cmd_select_init(cmd_select_t *s, const uint32_t timeout_us[CMD_SRC_COUNT]);
/* A source delivered a command at now_us (clears its lost flag). */
void cmd_source_put(cmd_select_t *s, cmd_src_t id, const fc_cmd_t *c, uint32_t now_us);
/* A source reports its link down (stays stale until its next put). */
void cmd_source_lost(cmd_select_t *s, cmd_src_t id);
int cmd_source_fresh(const cmd_select_t *s, cmd_src_t id, uint32_t now_us);
/* A source says whether it flies its own failsafe now (it stays fresh and the
 * owner, but another source may take over by an arm edge). */
void cmd_source_failsafe(cmd_select_t *s, cmd_src_t id, int on);
/* After fc_step: is the vehicle armed now? The first armed report makes the
 * source selected in that period the owner; a disarmed one clears it. */
void cmd_select_vehicle(cmd_select_t *s, int armed);
/* The command for this period into *out, by the rule above, with the source's
 * own link_alive flag (0 when it is stale). Returns the source flown, or -1
 * when that one is not fresh (then link_alive = 0). */
int cmd_select(cmd_select_t *s, uint32_t now_us, fc_cmd_t *out);

#endif
