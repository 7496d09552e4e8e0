/* firmware/imu_mount.h - the board's IMU mounting (hal_board_t.imu_rot, a signed
 * permutation matrix: body = R * sensor, what the board's IMU driver applies)
 * as the loop body's rotation (firmware/loop.h loop_rotation_t): HITL hands
 * the board's loop sensor-frame samples, which it turns with this rotation,
 * and reports it to the host, whose SITL mounts its simulated IMU the same. */
#ifndef FIRMWARE_IMU_MOUNT_H
#define FIRMWARE_IMU_MOUNT_H

#include <stdint.h>

/* The loop_rotation_t with loop_rotate(rot, .) = R, or -1 if R is none of them. */
int imu_mount_rotation(const int8_t r[9]);

#endif
