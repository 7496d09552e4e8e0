/* firmware/imu_mount.h - the board's IMU mounting (hal_board_t.imu_rot, a signed
 * permutation matrix: body = R * sensor) as the loop body's rotation
 * (firmware/loop.h loop_rotation_t), and its inverse for the host's side of
 * HITL, which turns the plant's body-frame readings into the board's sensor
 * frame. Both are exact in float (sign flips and axis swaps, signed zeros kept). */
#ifndef FIRMWARE_IMU_MOUNT_H
#define FIRMWARE_IMU_MOUNT_H

#include <stdint.h>

/* The loop_rotation_t with loop_rotate(rot, .) = R, or -1 if R is none of them. */
int imu_mount_rotation(const int8_t r[9]);
/* sensor = R^T body (R a signed permutation; anything else gives NaN). */
void imu_mount_to_sensor(const int8_t r[9], const float body[3], float sensor[3]);

#endif
