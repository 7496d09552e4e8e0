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
 * the fixed table does not link this code (--gc-sections). The fixed state
 * (mixer_fx_state.h) lives in mixer_t.fx and is set up from the configured
 * float mixer by mixer_use_backend; mixer_set_priority and mixer_set_tilt
 * prepare it again themselves.
 *
 * F (f_frac) is chosen per airframe, the most fraction bits with which N
 * rotors at 4 f_ref (twice the nominal speed) still sum below 2^30: 28 for
 * a 27 g nano quad (LSB 4e-9 N), 23 for quad_x, 19 for a 20 kg octo (2e-6 N).
 * A fixed Q16.16 (1.5e-5 N, N m) would cost a nano quad ~1e-2 of duty on a
 * yaw demand (its M maps a newton-metre of yaw to ~50 N per rotor). */
#ifndef MIXER_MIXER_FIXED_H
#define MIXER_MIXER_FIXED_H

#include <stdint.h>
#include "mixer/mixer.h"   /* and mixer_fx_state.h: mixer_fx_t */

/* Quantise a configured float mixer for control period dt_s; the observer
 * starts from mx->obs's speeds. Returns 0, or -1 when the airframe does not
 * fit the Q formats, has more than AR_FIXED_MAX_ROTORS rotors or the mixer
 * narrows its bounds per rotor (mixer_config_t.rate_bounds; then the float
 * backend must be used). The integer M and B are copies of the allocator in
 * use: mixer_use_backend calls this, and the mixer again after a priority or
 * tilt change. */
int mixer_fx_prepare(mixer_fx_t *fx, const mixer_t *mx, float dt_s);

/* One control period (mixer_step's contract; in->dt_s is the period given to
 * mixer_fx_prepare). Returns out->alloc_status. */
int mixer_fx_step(mixer_t *mx, mixer_fx_t *fx, const mixer_input_t *in, mixer_output_t *out);

/* mixer_observe / mixer_advance of the fixed observer (float copies updated). */
void mixer_fx_observe(mixer_t *mx, mixer_fx_t *fx, const float *phi_meas_rad_s, uint32_t valid_mask);
void mixer_fx_advance(mixer_t *mx, mixer_fx_t *fx, const float *duty, float vcc_v, float dt_s);

#endif
