/* firmware/failsafe.h - sensor health checks, arming, and the failsafe state
 * machine. Every transition (and every refused arm request) is an event the
 * caller puts into telemetry.
 *
 *   DISARMED --arm request (rising edge) & all checks pass--> ARMED
 *   ARMED    --link lost (link_timeout_s)-------------------> HOLD
 *   HOLD     --link back--------------------------------------> ARMED
 *   HOLD     --hold_s elapsed----------------------------------> LAND
 *   ARMED/HOLD --accel, battery or position fault---------------> LAND
 *   ARMED    --land request (link alive)----------------------> LAND
 *   LAND     --landed (low thrust, still, land_detect_s)------> DISARMED
 *   any armed --gyro fault (NaN, frozen, out of range)--------> DISARMED
 *   any armed --attitude error > crash_angle for crash_s------> DISARMED (crash)
 *   any armed --disarm request (link alive)-------------------> DISARMED
 * LAND is kept once entered (a returning link does not cancel it; the pilot
 * can still disarm). Disarmed output is defined by the caller (duty 0, ESC
 * disarm value). */
#ifndef FIRMWARE_FAILSAFE_H
#define FIRMWARE_FAILSAFE_H

#include <stdint.h>

typedef enum { FS_DISARMED = 0, FS_ARMED, FS_HOLD, FS_LAND, FS_STATE_COUNT } fs_state_t;

typedef enum {
    FS_R_NONE = 0,
    FS_R_ARM_REQUEST,      /* pilot armed */
    FS_R_DISARM_REQUEST,   /* pilot disarmed */
    FS_R_LINK_LOST,
    FS_R_LINK_BACK,
    FS_R_HOLD_TIMEOUT,     /* link still lost after hold_s: land */
    FS_R_LANDED,           /* landing finished: motors off */
    FS_R_GYRO_FAULT,
    FS_R_ACCEL_FAULT,
    FS_R_VBAT_FAULT,
    FS_R_POS_LOST,         /* external position stale while it was needed */
    FS_R_CRASH,            /* attitude beyond limits */
    /* reasons an arm request was refused (no transition) */
    FS_R_REFUSE_SENSORS,   /* a sensor is unhealthy or the estimate not ready */
    FS_R_REFUSE_AIRFRAME,  /* the airframe cannot hover (mixer) or fc_init failed */
    FS_R_REFUSE_THROTTLE,  /* thrust command not low */
    FS_R_REFUSE_LINK,      /* command link not alive */
    FS_R_REFUSE_TILT,      /* not upright enough to take off */
    FS_R_REFUSE_POSITION,  /* position mode without a fresh external position */
    FS_R_LAND_REQUEST,     /* the command asked to land */
    FS_REASON_COUNT
} fs_reason_t;

/* sensor fault bits */
enum {
    FS_SENS_GYRO_NAN = 1u << 0, FS_SENS_GYRO_RANGE = 1u << 1, FS_SENS_GYRO_FROZEN = 1u << 2,
    FS_SENS_ACC_NAN = 1u << 3,  FS_SENS_ACC_RANGE = 1u << 4,  FS_SENS_ACC_FROZEN = 1u << 5,
    FS_SENS_VBAT = 1u << 6,     FS_SENS_POS_STALE = 1u << 7,  FS_SENS_POS_BAD = 1u << 8,
    FS_SENS_ROTOR = 1u << 9
};
#define FS_SENS_GYRO_ANY (FS_SENS_GYRO_NAN | FS_SENS_GYRO_RANGE | FS_SENS_GYRO_FROZEN)
#define FS_SENS_ACC_ANY (FS_SENS_ACC_NAN | FS_SENS_ACC_RANGE | FS_SENS_ACC_FROZEN)

typedef struct {
    float dt_s;
    float gyro_max_rad_s;      /* full scale: larger magnitudes are faults */
    float accel_max_m_s2;
    int frozen_samples;        /* this many bit-identical consecutive samples = frozen */
    float vbat_min_v, vbat_max_v;
    int vbat_low_samples;      /* below vbat_min_v this many samples in a row = fault */
    float link_timeout_s;      /* link silence before HOLD */
    float hold_s;              /* HOLD before LAND */
    float crash_angle_rad;     /* attitude error limit ... */
    float crash_s;             /* ... sustained this long */
    float land_detect_s;       /* landed condition sustained this long */
    float arm_tilt_max_rad;
    float ready_s;             /* sensors healthy this long before arming (bias calibration) */
} fs_cfg_t;

/* Raw sensor monitor: fed every period, keeps frozen counters. */
typedef struct {
    float last_gyro[3], last_acc[3];
    int gyro_same, acc_same;
    int vbat_low_n;            /* consecutive samples below vbat_min_v */
    uint32_t faults;           /* FS_SENS_* latched while present */
} fs_sensors_t;

/* What the state machine looks at each period. */
typedef struct {
    int arm_request;           /* pilot's arm switch (level; arming needs a rising edge) */
    int link_alive;            /* command link heard this period */
    int thrust_low;            /* pilot's thrust command is at its low end */
    int airframe_ok;           /* fc_init succeeded and the mixer can hover */
    int estimate_ready;        /* attitude initialised */
    int needs_position;        /* the active mode (or failsafe) needs the external position */
    int pos_ok;                /* external position fresh */
    uint32_t sensor_faults;    /* from fs_sensors_check */
    float tilt_rad;            /* angle of the thrust axis from up (arming check) */
    float att_error_rad;       /* attitude error against the controller's wanted attitude */
    int landed;                /* low thrust and still (from the controller) */
    int land_request;          /* the command asks to land here (link alive) */
} fs_inputs_t;

typedef struct {
    fs_state_t from, to;       /* from == to for a refused arm request */
    fs_reason_t reason;
} fs_event_t;

/* The state machine. Callers read state and reason (and cfg, as they set it)
 * and never write them; the counters are its own. */
typedef struct {
    fs_cfg_t cfg;
    fs_state_t state;
    fs_reason_t reason;        /* why the current state was entered */
    int prev_arm_request;
    uint32_t link_lost_n, hold_n, crash_n, landed_n, healthy_n;  /* periods so far */
    uint32_t n_link, n_hold, n_crash, n_landed, n_ready;         /* the cfg times in periods */
} failsafe_t;

void fs_init(failsafe_t *fs, const fs_cfg_t *cfg);
void fs_sensors_init(fs_sensors_t *s);

/* Check one period's raw IMU sample and battery voltage; returns the fault bits
 * (also kept in s->faults). */
uint32_t fs_sensors_check(fs_sensors_t *s, const fs_cfg_t *cfg, const float gyro[3],
                          const float acc[3], float vbat_v);

/* One period. Returns 1 and fills *ev when something is to be reported (a
 * transition, or a refused arm request), else 0. */
int fs_step(failsafe_t *fs, const fs_inputs_t *in, fs_event_t *ev);

static inline int fs_is_armed(fs_state_t s) { return s != FS_DISARMED; }

const char *fs_state_name(fs_state_t s);
const char *fs_reason_name(fs_reason_t r);

#endif
