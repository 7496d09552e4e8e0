/* model/config.h - compile-time limits and constants shared by every module. */
#ifndef MODEL_CONFIG_H
#define MODEL_CONFIG_H

/* N up to AR_MAX_ROTORS rotors (the airframe parser refuses more). 12 by
 * default; a board image may be built for fewer (hal/stm32f4/firmware.mk:
 * the F405 images with -DAR_MAX_ROTORS=8, which is what their ESC outputs
 * allow) to fit its RAM: every per-rotor array shrinks with it. */
#ifndef AR_MAX_ROTORS
#define AR_MAX_ROTORS 12
#endif
/* The mixer arithmetic a build uses when its caller does not choose
 * (fc_init): 0 = float, 1 = fixed point (mixer/mixer_fixed.h; the netduino2
 * Cortex-M3 image, which has no FPU, builds with -DAR_MIXER_FIXED=1). A value
 * read as a constant condition, never an #if: the backend it does not name
 * is not linked. */
#ifndef AR_MIXER_FIXED
#define AR_MIXER_FIXED 0
#endif
/* Rotors the fixed-point mixer's state holds (mixer/mixer_fixed.h): all of them
 * by default; an image that never runs the fixed mixer (the F405s) builds
 * with 1, so that its fc_t carries no dead state (a larger airframe then
 * gets the float mixer). */
#ifndef AR_FIXED_MAX_ROTORS
#define AR_FIXED_MAX_ROTORS AR_MAX_ROTORS
#endif
_Static_assert(AR_FIXED_MAX_ROTORS >= 1 && AR_FIXED_MAX_ROTORS <= AR_MAX_ROTORS, "AR_FIXED_MAX_ROTORS in 1..AR_MAX_ROTORS");
#define AR_STATE_BASE 13            /* p(3) v(3) q(4) omega(3), seed Eq. 14 */
#define AR_STATE_MAX (AR_STATE_BASE + AR_MAX_ROTORS)
#define AR_GRAVITY_M_S2 9.80665     /* standard gravity; g^w = (0, 0, -g), world z up */

#endif
