/* mixer/mixer_fixed.h - the mixer chain of mixer.h with its per-period hot
 * path in integers, for MCUs without an FPU (netduino2's Cortex-M3):
 *
 *   bounds      thrust at duty_min / duty_max and the measured Vcc, newtons in
 *               Q(31-F).F (motor_inv_fx_thrust_of_duty: one pair for all rotors;
 *               failed rotors [0, 0])
 *   allocation  f = clamp(f0 + M v), wrench and thrusts in Q(31-F).F
 *               (alloc_fixed.h). When a rotor is clamped the float active-set
 *               solver (alloc_solve) takes the period instead, so saturated
 *               demands keep the float path's exact priorities; its thrusts
 *               are then quantised to Q(31-F).F.
 *   inversion   thrust -> duty, battery- and lag-compensated (motor_inverse_fixed.h)
 *   observer    rotor speeds by one RK4 step per period and the gain-L
 *               correction (rotor_observer_fixed.h)
 *
 * Floats appear only at the edges, as conversions: the wanted wrench in, the
 * duties out (exact: Q1.15 / 2^15), the ESC values (dshot.h / esc_protocol.h
 * on that duty, as mixer_step does), the achieved wrench (B in Q4.28 times
 * f, int64), and a float copy of the fixed observer's speeds, residuals and
 * measured mask in mixer_t.obs so that callers read the estimates in one
 * place whichever backend runs. Integer arithmetic is exact on every target,
 * and the float edges are single IEEE operations, so the host and the M3 give
 * the same bits.
 *
 * A backend is a table (mixer_backend_t, mixer.h): the caller picks
 * mixer_backend_float or mixer_backend_fixed, and an image that never names
 * the fixed table does not link this code (--gc-sections). The fixed state is
 * set up from a configured float mixer (after mixer_init and
 * mixer_set_priority, which change the allocator's M): mixer_fx_prepare.
 *
 * F (f_frac) is chosen per airframe, the most fraction bits with which N
 * rotors at 4 f_ref (twice the nominal speed) still sum below 2^30: 28 for
 * a 27 g nano quad (LSB 4e-9 N), 23 for quad_x, 19 for a 20 kg octo (2e-6 N).
 * A fixed Q16.16 (1.5e-5 N, N m) would cost a nano quad ~1e-2 of duty on a
 * yaw demand (its M maps a newton-metre of yaw to ~50 N per rotor). */
#ifndef MIXER_MIXER_FIXED_H
#define MIXER_MIXER_FIXED_H

#include <stdint.h>
#include "mixer/alloc_fixed.h"
#include "mixer/mixer.h"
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

/* Quantise a configured float mixer for control period dt_s; the observer
 * starts from mx->obs's speeds. Returns 0, or -1 when the airframe does not
 * fit the Q formats, has more than AR_FIXED_MAX_ROTORS rotors or the mixer
 * narrows its bounds per rotor (mixer_config_t.rate_bounds; then the float
 * backend must be used). The integer M and B are copies: after
 * mixer_set_priority or mixer_set_tilt, prepare again. */
int mixer_fx_prepare(mixer_fx_t *fx, const mixer_t *mx, float dt_s);

/* One control period (mixer_step's contract; in->dt_s is the period given to
 * mixer_fx_prepare). Returns out->alloc_status. */
int mixer_fx_step(mixer_t *mx, mixer_fx_t *fx, const mixer_input_t *in, mixer_output_t *out);

/* mixer_observe / mixer_advance of the fixed observer (float copies updated). */
void mixer_fx_observe(mixer_t *mx, mixer_fx_t *fx, const float *phi_meas_rad_s, uint32_t valid_mask);
void mixer_fx_advance(mixer_t *mx, mixer_fx_t *fx, const float *duty, float vcc_v, float dt_s);

#endif
