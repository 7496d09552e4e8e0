/* mixer/thrust_bounds.h - per-rotor thrust bounds [f_min, f_max] for the allocator,
 * float32.
 *
 * Steady bounds: the ESC's duty range [duty_min, duty_max] (airframe keys) gives
 * a range of steady speeds through the loaded motor model at the measured rail
 * voltage (root of Vcc alpha = K_t phi + (R/K_t) kappa C_L phi^2,
 * rotor_speed_steady_rad_s_f), hence thrust C_L phi^2 (seed Eq. 7):
 *
 *     f_min = C_L phi_ss(duty_min, Vcc)^2,   f_max = C_L phi_ss(duty_max, Vcc)^2
 *
 * Reachable bounds (optional, tighter): the speed a rotor can reach within one
 * control period dt from its current speed, at duty_max and at duty_min (one
 * RK4 step of the motor ODE, rotor_predict_f), intersected with the steady
 * ones (a rotor outside its steady range - spinning up from rest, or above it
 * after a voltage drop - gets the single nearest reachable thrust). A failed
 * rotor gets [0, 0]: the allocator leaves it out. */
#ifndef MIXER_THRUST_BOUNDS_H
#define MIXER_THRUST_BOUNDS_H

#include <stdint.h>
#include "model/model.h"

/* Steady bounds of one rotor; a bad vcc_v (<= 0, NaN) means the nominal one. */
void thrust_bounds_steady(const model_params_f *mp, float duty_min, float duty_max, float vcc_v,
                          float *f_min_n, float *f_max_n);

/* Bounds for every rotor. phi_est_rad_s == NULL or dt_s <= 0 gives the steady
 * bounds; otherwise each rotor's range is narrowed to what it can reach in dt_s
 * from phi_est_rad_s[i]. Bit i of failed_mask forces [0, 0]. */
void thrust_bounds_all(const model_params_f *mp, float duty_min, float duty_max, float vcc_v,
                       const float *phi_est_rad_s, float dt_s, uint32_t failed_mask,
                       float *f_min_n, float *f_max_n);

#endif
