/* model/model_d.c - the double (host plant) variant of the model: model_tmpl.c with real_t = double. */
#include <string.h>
#include "model/model.h"

/* the state struct is read as a flat array by the integrators */
#define REAL_IS_DOUBLE
#include "model/real_begin.h"
_Static_assert(sizeof(NAME(model_state)) == AR_STATE_MAX * sizeof(real_t),
               "model_state must be 13 + AR_MAX_ROTORS reals with no padding");
#include "model/model_tmpl.inc"
#include "model/real_end.h"
