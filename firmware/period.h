/* firmware/period.h - one control period from the board's own readings.
 *
 * A period_sample_t is what the board has at the start of a period, in its
 * own frame and units: the IMU sample in the chip's axes (rad/s, m/s^2, the
 * MPU-6000 driver's scaling before the board's mounting rotation), the
 * battery's voltage and current from the ADC, each rotor's eRPM from
 * bidirectional DShot, the external position/heading and the command frame
 * that the link last delivered. period_run turns it into fc_step's input
 * (body = R * sensor with the board's rotation R, entries -1/0/1, so the
 * rotation is exact in float; eRPM -> rad/s with the airframe's pole count)
 * and runs fc_step. The standalone loop, HITL on the target and the host's
 * HITL reference all call period_run, so they compute the same bits.
 * (Stand-in for the portable loop body of firmware/loop.h: filters and
 * command decoding join here once that lands.) */
#ifndef FIRMWARE_PERIOD_H
#define FIRMWARE_PERIOD_H

#include <stdint.h>

#include "firmware/fc.h"

typedef struct {
    float gyro_rad_s[3];        /* IMU sensor frame (chip axes), rad/s */
    float accel_m_s2[3];        /* sensor frame, specific force, m/s^2 */
    float vbat_v;               /* battery voltage, V */
    float ibat_a;               /* battery current, A (NaN: not measured) */
    uint32_t erpm_valid;        /* bit i: erpm[i] arrived this period */
    float erpm[AR_MAX_ROTORS];  /* electrical rev/min (bidirectional DShot) */
    uint8_t ext_pos_new;        /* external position/velocity/heading (link) */
    float ext_pos_w_m[3];
    uint8_t ext_vel_new;
    float ext_vel_w_m_s[3];
    uint8_t ext_yaw_new;
    float ext_yaw_rad;
    fc_cmd_t cmd;               /* the command frame selected for this period */
} period_sample_t;

/* out = R * in (body from sensor), R row-major: what the IMU driver does. */
void period_rotate(const int8_t rot[9], const float in[3], float out[3]);
/* out = R^T * in (sensor from body): the host's side of HITL. */
void period_rotate_inv(const int8_t rot[9], const float in[3], float out[3]);
/* eRPM of a mechanical speed (the host's ESC model): rad/s * (poles / 2) * 60 / (2 pi). */
float period_erpm_of_rad_s(float rad_s, int motor_poles);

/* The sample as fc_step's input (*in is scratch the caller owns). */
void period_input(const fc_t *fc, const int8_t rot[9], const period_sample_t *s, fc_input_t *in);
/* One period: period_input, then fc_step. */
void period_run(fc_t *fc, const int8_t rot[9], const period_sample_t *s, fc_input_t *in, fc_output_t *out);

#endif
