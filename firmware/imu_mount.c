/* firmware/imu_mount.c - IMU mounting matrix <-> loop rotation (imu_mount.h). */
#include "firmware/imu_mount.h"

#include "firmware/loop.h"

int imu_mount_rotation(const int8_t r[9])
{
    for (int rot = 0; rot < LOOP_ROT_COUNT; rot++) {
        int same = 1;
        for (int j = 0; j < 3 && same; j++) {  /* column j = R e_j */
            float e[3] = {0.0f, 0.0f, 0.0f}, c[3];
            e[j] = 1.0f;
            loop_rotate((uint8_t)rot, e, c);
            for (int i = 0; i < 3; i++) same = same && c[i] == (float)r[3 * i + j];
        }
        if (same) return rot;
    }
    return -1;
}
