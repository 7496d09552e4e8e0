/* mixer/thrust_bounds.c - per-rotor thrust bounds (thrust_bounds.h). */
#include "mixer/thrust_bounds.h"
#include "mixer/rotor_observer.h"

static float vcc_or_nominal(const model_params_f *mp, float vcc_v)
{
    return (vcc_v > 0.0f && vcc_v - vcc_v == 0.0f) ? vcc_v : mp->vcc_v; /* finite: x - x == 0 */
}

void thrust_bounds_steady(const model_params_f *mp, float duty_min, float duty_max, float vcc_v,
                          float *f_min_n, float *f_max_n)
{
    vcc_v = vcc_or_nominal(mp, vcc_v);
    *f_min_n = rotor_thrust_n_f(mp, rotor_speed_steady_rad_s_f(mp, duty_min, vcc_v));
    *f_max_n = rotor_thrust_n_f(mp, rotor_speed_steady_rad_s_f(mp, duty_max, vcc_v));
}

void thrust_bounds_all(const model_params_f *mp, float duty_min, float duty_max, float vcc_v,
                       const float *phi_est_rad_s, float dt_s, uint32_t failed_mask,
                       float *f_min_n, float *f_max_n)
{
    vcc_v = vcc_or_nominal(mp, vcc_v);
    float lo0, hi0;
    thrust_bounds_steady(mp, duty_min, duty_max, vcc_v, &lo0, &hi0);
    const float lo = lo0, hi = hi0; /* copies no pointer escapes to: kept in registers over the loop */
    int reach = phi_est_rad_s != 0 && dt_s > 0.0f && dt_s - dt_s == 0.0f;
    for (int i = 0; i < mp->n_rotors; i++) {
        if (failed_mask & (1u << i)) {
            f_min_n[i] = f_max_n[i] = 0.0f;
            continue;
        }
        float a = lo, b = hi;
        float p = reach ? phi_est_rad_s[i] : -1.0f;
        if (reach && p >= 0.0f && p - p == 0.0f) { /* reach tested first: steady bounds skip it all */
            /* the motor ODE is monotone in duty: full duty bounds the speed
             * from above after dt, the minimum duty from below */
            float f_up = rotor_thrust_n_f(mp, rotor_predict_f(mp, p, duty_max, vcc_v, dt_s));
            float f_dn = rotor_thrust_n_f(mp, rotor_predict_f(mp, p, duty_min, vcc_v, dt_s));
            if (f_up < b) b = f_up;
            if (f_dn > a) a = f_dn;
            /* no overlap: the rotor is outside its steady range (spinning up
             * from rest, or above it after a voltage drop); the nearest
             * reachable thrust is then the only sensible bound */
            if (a > b) a = b = (f_dn > hi) ? f_dn : f_up;
        }
        f_min_n[i] = a;
        f_max_n[i] = b;
    }
}
