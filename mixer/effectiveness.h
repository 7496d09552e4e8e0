/* mixer/effectiveness.h - the 6 x N effectiveness matrix B of the allocator.
 *
 * Column i is the body wrench per newton of rotor i's thrust, seed Eq. 9 with
 * the thrust C_L phi_i^2 factored out: force k_i, torque p_i x k_i + kappa k*_i
 * (k*_i = spin_i k_i, DESIGN.md section 3). Rows fx fy fz (N/N), tx ty tz
 * (N m/N). Rebuild it after model_set_tilt_f for tilting rotors. */
#ifndef MIXER_EFFECTIVENESS_H
#define MIXER_EFFECTIVENESS_H

#include "model/model.h"
#include "mixer/alloc.h"

/* B from the float model parameters (uses k_f, p_x_k, k_tau, kappa_m); columns
 * n_rotors..AR_MAX_ROTORS-1 are zeroed. */
void effectiveness_from_params_f(const model_params_f *mp, float B[ALLOC_AXES][AR_MAX_ROTORS]);

#endif
