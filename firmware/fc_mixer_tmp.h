/* firmware/fc_mixer_tmp.h - TEMPORARY stand-in for mixer/mixer.h (branch
 * `mixer`), so the flight stack can fly before mixer_t lands; deleted then.
 * Regularised pseudo-inverse allocation with torque scaling under saturation,
 * motor inversion by mixer/motor_inverse, and a controllable-directions
 * summary from the projector B B^+. */
#ifndef FIRMWARE_FC_MIXER_TMP_H
#define FIRMWARE_FC_MIXER_TMP_H

#include <stdint.h>
#include "firmware/controller.h"
#include "mixer/motor_inverse.h"
#include "model/model.h"

typedef struct {
    int n;
    float b[6][AR_MAX_ROTORS];        /* wrench per newton of rotor thrust */
    float pinv[AR_MAX_ROTORS][6];
    float null_vec[AR_MAX_ROTORS];    /* (I - B^+ B) 1: thrusts that make no wrench */
    int has_null;
    uint32_t failed_mask;             /* pinv built without these */
    motor_inverse_cfg_t mic;
    float f_max_nom_n;
} tmpmix_t;

typedef struct {
    float thrust_n[AR_MAX_ROTORS];
    float duty[AR_MAX_ROTORS];
    float achieved[6];
    uint8_t unmet_axes;
    uint8_t saturated;
} tmpmix_out_t;

int tmpmix_init(tmpmix_t *mx, const model_params_f *mp, float duty_min, float duty_max);
void tmpmix_run(tmpmix_t *mx, const model_params_f *mp, const float wrench[6], float vcc_v,
                const float *phi_est, uint32_t failed_mask, float dt_s, tmpmix_out_t *out);
void tmpmix_actuation(tmpmix_t *mx, const model_params_f *mp, ctl_actuation_t *act,
                      float *hover_speed_rad_s);

#endif
