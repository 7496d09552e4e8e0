/* model/config.h - compile-time limits and constants shared by every module. */
#ifndef MODEL_CONFIG_H
#define MODEL_CONFIG_H

#define AR_MAX_ROTORS 12            /* N up to 12 rotors (airframe parser refuses more) */
#define AR_STATE_BASE 13            /* p(3) v(3) q(4) omega(3), seed Eq. 14 */
#define AR_STATE_MAX (AR_STATE_BASE + AR_MAX_ROTORS)
#define AR_GRAVITY_M_S2 9.80665     /* standard gravity; g^w = (0, 0, -g), world z up */

#endif
