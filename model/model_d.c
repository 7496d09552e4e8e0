/* model/model_d.c - the double (host plant) variant of the model: model_tmpl.c with real_t = double. */
#include <string.h>
#include "model/model.h"

/* the state struct is read as a flat array by the integrators */
#define REAL_IS_DOUBLE
#include "model/real_begin.h"
_Static_assert(sizeof(NAME(model_state)) == AR_STATE_MAX * sizeof(real_t),
               "model_state must be 13 + AR_MAX_ROTORS reals with no padding");
/* model_set_tilt's hint for model_deriv: are all thrust axes exactly body z? */
static void NAME(axes_hint)(NAME(model_params) *mp)
{
    int z = 1;
    for (int i = 0; i < mp->n_rotors; i++)
        z &= mp->k_f[i][0] == 0 && mp->k_f[i][1] == 0 && mp->k_f[i][2] == 1;
    mp->axes_z = z;
}
#include "model/model_tmpl.inc"
#include "model/real_end.h"
