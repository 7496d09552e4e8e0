/* model/model_f.c - the float (firmware) variant of the model: model_tmpl.c with real_t = float. */
#include <string.h>
#include "model/model.h"

/* the state struct is read as a flat array by the integrators */
#define REAL_IS_FLOAT
#include "model/real_begin.h"
_Static_assert(sizeof(NAME(model_state)) == AR_STATE_MAX * sizeof(real_t),
               "model_state must be 13 + AR_MAX_ROTORS reals with no padding");
/* model_set_tilt's hint for model_deriv: none (axes_z stays 0, the general
 * rotor loop). The firmware never runs model_deriv_f; its flash goes first. */
static void NAME(axes_hint)(NAME(model_params) *mp) { mp->axes_z = 0; }
#include "model/model_tmpl.inc"
#include "model/real_end.h"
