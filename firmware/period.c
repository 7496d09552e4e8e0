/* firmware/period.c - one control period from the board's readings (period.h). */
#include "firmware/period.h"

#include <string.h>

#include "mixer/dshot_reply.h"
#include "model/fmath.h"

void period_rotate(const int8_t rot[9], const float in[3], float out[3])
{
    for (int i = 0; i < 3; i++)
        out[i] = (float)rot[3 * i] * in[0] + (float)rot[3 * i + 1] * in[1] + (float)rot[3 * i + 2] * in[2];
}

void period_rotate_inv(const int8_t rot[9], const float in[3], float out[3])
{
    for (int i = 0; i < 3; i++)
        out[i] = (float)rot[i] * in[0] + (float)rot[3 + i] * in[1] + (float)rot[6 + i] * in[2];
}

float period_erpm_of_rad_s(float rad_s, int motor_poles)
{
    return rad_s * (0.5f * (float)motor_poles) * (60.0f / (2.0f * FM_PI_F));
}

void period_input(const fc_t *fc, const int8_t rot[9], const period_sample_t *s, fc_input_t *in)
{
    memset(in, 0, sizeof *in);
    period_rotate(rot, s->gyro_rad_s, in->gyro_rad_s);
    period_rotate(rot, s->accel_m_s2, in->accel_m_s2);
    in->ext_pos_new = s->ext_pos_new;
    in->ext_vel_new = s->ext_vel_new;
    in->ext_yaw_new = s->ext_yaw_new;
    for (int k = 0; k < 3; k++) {
        in->ext_pos_w_m[k] = s->ext_pos_w_m[k];
        in->ext_vel_w_m_s[k] = s->ext_vel_w_m_s[k];
    }
    in->ext_yaw_rad = s->ext_yaw_rad;
    in->rotor_speed_valid = s->erpm_valid;
    for (int i = 0; i < AR_MAX_ROTORS; i++)
        in->rotor_speed_rad_s[i] = (s->erpm_valid & (1u << i)) ? dshot_rad_s_of_erpm(s->erpm[i], fc->motor_poles) : 0.0f;
    in->vbat_v = s->vbat_v;
    in->ibat_a = s->ibat_a;
    in->cmd = s->cmd;
}

void period_run(fc_t *fc, const int8_t rot[9], const period_sample_t *s, fc_input_t *in, fc_output_t *out)
{
    period_input(fc, rot, s, in);
    fc_step(fc, in, out);
}
