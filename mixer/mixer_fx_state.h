/* mixer/mixer_fx_state.h - the state of the fixed-point backend
 * (mixer_fixed.h), a member of mixer_t (mixer.h) so that the mixer can
 * prepare it again itself after a priority or tilt change. */
#ifndef MIXER_MIXER_FX_STATE_H
#define MIXER_MIXER_FX_STATE_H

#include <stdint.h>
#include "mixer/alloc_fixed.h"
#include "mixer/motor_inverse_fixed.h"
#include "mixer/rotor_observer_fixed.h"

#define Q_B_FRAC 28   /* effectiveness B for the achieved wrench: Q4.28 int32 (|B| < 8 N/N, m) */

struct mixer_fx {
    int ready;                               /* mixer_fx_prepare succeeded */
    alloc_fixed_t al;                        /* M and f0 of the allocator's fast path */
    motor_inv_fx_t inv;                      /* motor constants, duty range, lag */
    rotor_obs_fx_t obs;                      /* the rotor-speed estimates (the float copy is mx->obs) */
    int32_t B_q[ALLOC_AXES][AR_FIXED_MAX_ROTORS]; /* Q_B_FRAC */
    int f_frac;                              /* F: newtons (and N m) in Q(31-F).F */
    float f_one, f_lsb;                      /* 2^F, 2^-F */
    uint32_t n_of_t_mult;                    /* Q_THRUST_FRAC -> Q F N: (f mult) >> shift */
    int n_of_t_shift;
    uint32_t t_of_n_mult;                    /* Q F N -> Q_THRUST_FRAC */
    int t_of_n_shift;
    float rad_s_per_q;                       /* phi_ref / 2^Q_SPEED_FRAC: fixed speed -> rad/s */
    float q_per_rad_s;                       /* its inverse */
    float n_per_thrust_q;                    /* f_ref / 2^Q_THRUST_FRAC: fixed thrust -> N */
};
typedef struct mixer_fx mixer_fx_t;

#endif
