/* model/model.h - the rotorcraft model in double (_d, host plant) and float (_f, firmware).
 * One definition: model_tmpl.h / model_tmpl.c, instantiated by model_d.c and model_f.c. */
#ifndef MODEL_MODEL_H
#define MODEL_MODEL_H

#include "model/airframe.h"
#include "model/config.h"

#define REAL_IS_DOUBLE
#include "model/real_begin.h"
#include "model/vecmath_tmpl.h"
#include "model/model_tmpl.h"
#include "model/real_end.h"
#undef REAL_IS_DOUBLE

#define REAL_IS_FLOAT
#include "model/real_begin.h"
#include "model/vecmath_tmpl.h"
#include "model/model_tmpl.h"
#include "model/real_end.h"
#undef REAL_IS_FLOAT

#endif
