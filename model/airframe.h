/* model/airframe.h - the vehicle description (DESIGN.md section 4) and its one parser.
 *
 * The parser runs on the host and on the target: no heap, no I/O, no locale,
 * no libc number parsing (its own decimal reader gives the same double
 * everywhere). A refused text leaves *out untouched. */
#ifndef MODEL_AIRFRAME_H
#define MODEL_AIRFRAME_H

#include <stddef.h>
#include <stdint.h>
#include "model/config.h"

#define AF_NAME_LEN 32

typedef enum {
    AF_ESC_PWM = 0,     /* 1000-2000 us standard servo PWM (pwm_min_us..pwm_max_us) */
    AF_ESC_ONESHOT125,  /* 125-250 us */
    AF_ESC_ONESHOT42,   /* 41.67-83.33 us */
    AF_ESC_MULTISHOT,   /* 5-25 us */
    AF_ESC_DSHOT150,
    AF_ESC_DSHOT300,
    AF_ESC_DSHOT600,
    AF_ESC_PROTOCOL_COUNT
} af_esc_protocol_t;

typedef enum {
    AF_ESC_TELEM_NONE = 0,  /* no speed feedback from the ESC */
    AF_ESC_TELEM_BIDIR,     /* bidirectional DShot eRPM replies */
    AF_ESC_TELEM_EDT,       /* bidirectional DShot with extended telemetry */
    AF_ESC_TELEM_COUNT
} af_esc_telemetry_t;

typedef struct {
    double pos_m[3];        /* p_i, rotor hub relative to the centre of mass, body frame (Eq. 8) */
    double axis[3];         /* k_i0, unit thrust direction at zero tilt (normalised by the parser) */
    int spin;               /* +1 cw (k* = +k), -1 ccw (k* = -k), seed Eq. 8 */
    double tilt_axis[3];    /* n_i, unit tilt/pitch axis (Eq. 10), all zero for a fixed rotor */
} af_rotor_t;

typedef struct {
    char name[AF_NAME_LEN];
    double mass_kg;                 /* m */
    double inertia_kg_m2[6];        /* Ixx Iyy Izz Ixy Ixz Iyz; products enter negated (Eq. 5) */
    double c_lift;                  /* C_L, N/(rad/s)^2 */
    double kappa_m;                 /* C_D/C_L, m */
    double k_t;                     /* K_t, V s/rad (torque and back-EMF constant) */
    double r_motor_ohm;             /* R */
    double j_rotor_kg_m2;           /* J, rotor + propeller */
    double vcc_v;                   /* nominal rail voltage */
    int n_rotors;
    af_rotor_t rotor[AR_MAX_ROTORS];

    /* optional keys (defaults in airframe_defaults) */
    double duty_min;                /* idle duty the ESC keeps while armed, [0,1) */
    double duty_max;                /* (duty_min, 1] */
    af_esc_protocol_t esc_protocol;
    double pwm_min_us, pwm_max_us;  /* pulse for duty 0 and 1 with AF_ESC_PWM */
    double esc_frame_hz;            /* firmware's ESC output frame rate (0 = the protocol's default) */
    af_esc_telemetry_t esc_telemetry;
    int motor_poles;                /* magnet poles, for eRPM -> mechanical speed */
    double alloc_weight[6];         /* mixer weights fx fy fz tx ty tz (0 = mixer default) */
    int has_alloc_weight;
    double battery_r_ohm;           /* pack internal resistance, plant battery sag */
    double esc_rate_hz;             /* plant ESC update rate (0 = continuous) */
    int esc_resolution;             /* plant ESC duty steps (0 = ideal) */
    double drag_body_n_s_m;         /* plant linear body drag, N per m/s */
    double drag_rotor_coef;         /* plant linear rotor drag: F = -c phi_i v_inplane, N/((m/s)(rad/s)) */
} airframe_t;

typedef struct {
    int line;                       /* 1-based line of the fault, 0 when it concerns the whole file */
    char msg[160];                  /* what was expected */
} af_error_t;

/* Fill the optional keys with their defaults and zero the rest. */
void airframe_defaults(airframe_t *af);

/* Parse text (len bytes, need not be NUL-terminated). Returns 0 and fills *out,
 * or -1 with *err set and *out unchanged. */
int airframe_parse(const char *text, size_t len, airframe_t *out, af_error_t *err);

/* The same with the caller's work space (a target can lend memory that is free
 * until the flight stack starts, instead of 1.3 KB of stack); work != out. */
int airframe_parse_work(const char *text, size_t len, airframe_t *out, airframe_t *work,
                        af_error_t *err);

/* The parser's range check for one number of a key (the same bounds as the
 * file's): 0 when v (binary64 bits, so that a float-only target needs no
 * double arithmetic) is a valid value of that key (integral for integer
 * keys), -1 when not or when the key is unknown or not a number key. */
int airframe_check_value(const char *key, uint64_t v_bits);
/* The parser's checks on a whole airframe (inertia positive definite (Eq. 5),
 * duty_min < duty_max, pwm_min_us < pwm_max_us, even motor_poles): 0, or -1
 * with *err set. */
int airframe_check(const airframe_t *af, af_error_t *err);

/* Name of a protocol as written in the file ("pwm", "dshot600", ...). */
const char *airframe_esc_protocol_name(af_esc_protocol_t p);
const char *airframe_esc_telemetry_name(af_esc_telemetry_t t);

#endif
