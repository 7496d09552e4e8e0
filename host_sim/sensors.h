/* host_sim/sensors.h - the simulated sensors the firmware sees in SITL: IMU
 * (gyro and accelerometer with white noise and a constant bias per axis),
 * external position (and heading) at a lower rate with noise, rotor-speed
 * telemetry (bidirectional DShot eRPM) with relative noise, battery voltage.
 *
 * The accelerometer reads the specific force averaged over the last control
 * period, f^b = R^T ((v^w(t) - v^w(t - dt)) / dt - g^w): exactly what the
 * plant did, including external pushes, drag and ground contact, with no
 * second copy of the force model. Noise is Gaussian-like: the sum of four
 * 8-bit uniforms, two numbers from each xoshiro256** draw, scaled to exactly
 * unit variance (bounded at +-3.45 sigma, 1021 levels; cheap, and the same
 * bits on every machine). The generator
 * lives in the struct, seeded from --seed: the same seed gives the same run.
 * Faults can be injected at a time (sensor failure tests and scenarios).
 * Vibration (off by default): each spinning rotor shakes the IMU at its own
 * frequency phi_i / (2 pi) - a rotating imbalance, in the body x-y plane:
 * accel += A (cos th_i, sin th_i, 0), gyro += G (sin th_i, cos th_i, 0) - and at
 * twice it along z (blade pass: accel z += h2 A cos 2 th_i, gyro z += h2 G sin 2 th_i),
 * th_i the rotor's angle (its true speed integrated); the amplitudes are
 * those at the level-hover speed sqrt(m g / (N C_L)) and grow with the speed
 * squared (an imbalance's force). */
#ifndef HOST_SIM_SENSORS_H
#define HOST_SIM_SENSORS_H

#include <stdint.h>
#include "firmware/fc.h"
#include "host_sim/plant.h"

typedef struct {
    double gyro_noise_rad_s;      /* sigma per sample */
    double gyro_bias_rad_s;       /* each axis' bias drawn uniformly in +-this */
    double accel_noise_m_s2;
    double accel_bias_m_s2;
    double pos_rate_hz;           /* external position rate (0 = none) */
    double pos_noise_m;
    int yaw_enabled;              /* external heading with the position */
    double yaw_noise_rad;
    double rotor_rate_hz;         /* rotor-speed telemetry rate (0 = none) */
    double rotor_noise_rel;       /* sigma as a share of the speed */
    double rotor_noise_abs_rad_s; /* plus this (independent: the variances add) */
    double vbat_noise_v;
    double vib_accel_m_s2;        /* rotor vibration amplitude per rotor at hover speed (0 = off) */
    double vib_gyro_rad_s;
    double vib_h2;                /* 2nd harmonic's amplitude as a share of the 1st */
} sensors_cfg_t;

typedef enum {
    SENS_FAULT_NONE = 0,
    SENS_FAULT_GYRO_NAN,
    SENS_FAULT_GYRO_RANGE,        /* reads far beyond full scale */
    SENS_FAULT_GYRO_FROZEN,       /* repeats its last sample */
    SENS_FAULT_ACCEL_NAN,
    SENS_FAULT_ACCEL_FROZEN,
    SENS_FAULT_ACCEL_RANGE,
    SENS_FAULT_POS_LOST,          /* no more external position */
    SENS_FAULT_VBAT_NAN,
    SENS_FAULT_COUNT
} sens_fault_t;

typedef struct {
    sensors_cfg_t cfg;
    uint64_t rng[4];              /* xoshiro256** state */
    double gauss_spare;           /* the second number of the last draw (sensors_gauss) */
    int gauss_spare_ok;
    double gyro_bias[3], accel_bias[3];
    double v_w_prev[3];           /* world velocity at the previous sample */
    double next_pos_s, next_rotor_s;
    sens_fault_t fault;
    double fault_t_s;
    float last_gyro[3], last_acc[3];
    double rotor_angle_rad[AR_MAX_ROTORS]; /* for the vibration, wrapped to [0, 2 pi) */
    double vib_ref_rad_s;         /* the speed of the vibration amplitudes (hover) */
} sensors_t;

/* Default noise (noise != 0) or ideal sensors with a 1-LSB dither (noise == 0:
 * a real IMU never repeats exactly, and the frozen-sensor check relies on it). */
void sensors_cfg_default(sensors_cfg_t *c, int noise);

void sensors_init(sensors_t *s, const sensors_cfg_t *cfg, uint64_t seed, const plant_t *p);

/* Sample everything for the control period that starts at the plant's time,
 * dt_s after the previous call, into the sensor fields of *in (the commands
 * are left alone). */
void sensors_sample(sensors_t *s, const plant_t *p, double dt_s, fc_input_t *in);

/* Inject a fault from time t_s on. */
void sensors_set_fault(sensors_t *s, sens_fault_t f, double t_s);

/* One standard-normal-like number (the generator above); exposed for tests. */
double sensors_gauss(sensors_t *s);
uint64_t sensors_next_u64(sensors_t *s);

#endif
