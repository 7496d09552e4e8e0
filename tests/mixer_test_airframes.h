/* tests/mixer_test_airframes.h - airframes for the mixer tests: every shipped
 * firmware/airframes/NAME.af (read from the repository root, where tests/run.sh
 * runs) plus two inline extremes of the motor range that the shipped set
 * lacks - a big 20 kg octo on 12S and a second nano quad - and quad_x inline
 * for tests that need it without the file. */
#ifndef TESTS_MIXER_TEST_AIRFRAMES_H
#define TESTS_MIXER_TEST_AIRFRAMES_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/airframe_file.h"
#include "model/airframe.h"

/* the shipped quad_x.af, copied (hover duty 0.4707 in its comments) */
static const char MTA_QUAD_X[] =
    "name quad_x\nmass 1.0\ninertia 0.011 0.011 0.021 0 0 0\nc_lift 8.9e-6\nkappa 0.016\n"
    "k_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
    "rotor 0.120208 0.120208 0.0 0 0 1 cw\nrotor 0.120208 -0.120208 0.0 0 0 1 ccw\n"
    "rotor -0.120208 -0.120208 0.0 0 0 1 cw\nrotor -0.120208 0.120208 0.0 0 0 1 ccw\n"
    "duty_min 0.05\nduty_max 1.0\nesc_protocol dshot600\nmotor_poles 14\n";

/* 20 kg X octo on 12S (44.4 V), 22-inch props (C_L 1e-4), 170 KV (K_t 0.056),
 * J 2e-3 (tau ~ 60 ms), arms 0.6 m; hover duty ~ 0.64 */
static const char MTA_OCTO_BIG[] =
    "name octo_big\nmass 20\ninertia 1.2 1.2 2.2 0 0 0\nc_lift 1.0e-4\nkappa 0.02\n"
    "k_t 0.056\nr_motor 0.10\nj_rotor 2.0e-3\nvcc 44.4\n"
    "rotor 0.554328 0.229610 0 0 0 1 cw\nrotor 0.229610 0.554328 0 0 0 1 ccw\n"
    "rotor -0.229610 0.554328 0 0 0 1 cw\nrotor -0.554328 0.229610 0 0 0 1 ccw\n"
    "rotor -0.554328 -0.229610 0 0 0 1 cw\nrotor -0.229610 -0.554328 0 0 0 1 ccw\n"
    "rotor 0.229610 -0.554328 0 0 0 1 cw\nrotor 0.554328 -0.229610 0 0 0 1 ccw\n"
    "duty_min 0.08\nduty_max 0.95\nesc_protocol pwm\nmotor_poles 28\n";

/* a Crazyflie-class 27 g nano quad: 1S (3.7 V) coreless motors, C_L 2e-8,
 * kappa 0.005, K_t 1e-3 (~9500 KV), R 1.3 ohm, J 2.5e-8 (tau ~ 20 ms); hover duty ~ 0.61 */
static const char MTA_NANO_QUAD[] =
    "name nano_quad\nmass 0.027\ninertia 1.66e-5 1.67e-5 2.93e-5 0 0 0\nc_lift 2.0e-8\n"
    "kappa 0.005\nk_t 1.0e-3\nr_motor 1.3\nj_rotor 2.5e-8\nvcc 3.7\n"
    "rotor 0.0325 0.0325 0 0 0 1 ccw\nrotor 0.0325 -0.0325 0 0 0 1 cw\n"
    "rotor -0.0325 -0.0325 0 0 0 1 ccw\nrotor -0.0325 0.0325 0 0 0 1 cw\n"
    "duty_min 0.0\nduty_max 1.0\nesc_protocol pwm\n";

static inline void mta_parse(const char *text, airframe_t *af)
{
    af_error_t e;
    if (airframe_parse(text, strlen(text), af, &e) != 0) {
        printf("test airframe refused: line %d: %s\n", e.line, e.msg);
        exit(2);
    }
}

static const char *const MTA_SHIPPED[] = {"quad_x", "quad_plus", "hexa_x", "octo_x", "y6",
                                          "tilted_hexa", "omnicopter", "cf21_nano"};
#define MTA_N_SHIPPED (int)(sizeof MTA_SHIPPED / sizeof MTA_SHIPPED[0])
#define MTA_N_ALL (MTA_N_SHIPPED + 2)

/* a shipped airframe by name; a missing file ends the test program (no result line) */
static inline void mta_load(const char *name, airframe_t *af)
{
    char path[128], err[256];
    snprintf(path, sizeof path, "firmware/airframes/%s.af", name);
    if (airframe_load(path, af, err, sizeof err) != 0) {
        printf("cannot load a shipped airframe (run from the repository root): %s\n", err);
        exit(2);
    }
}

/* airframe k of 0..MTA_N_ALL-1: the shipped ones, then the big octo and the nano quad */
static inline void mta_get(int k, airframe_t *af)
{
    if (k < MTA_N_SHIPPED) mta_load(MTA_SHIPPED[k], af);
    else mta_parse(k == MTA_N_SHIPPED ? MTA_OCTO_BIG : MTA_NANO_QUAD, af);
}

#endif
