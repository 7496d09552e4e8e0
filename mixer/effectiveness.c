/* mixer/effectiveness.c - B from the model parameters (seed Eq. 9 per unit thrust). */
#include "mixer/effectiveness.h"

void effectiveness_from_params_f(const model_params_f *mp, float B[ALLOC_AXES][AR_MAX_ROTORS])
{
    for (int i = 0; i < AR_MAX_ROTORS; i++) {
        const int on = i < mp->n_rotors;
        for (int a = 0; a < 3; a++) {
            B[a][i] = on ? mp->k_f[i][a] : 0.0f;
            B[3 + a][i] = on ? mp->p_x_k[i][a] + mp->kappa_m * mp->k_tau[i][a] : 0.0f;
        }
    }
}
