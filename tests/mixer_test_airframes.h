/* tests/mixer_test_airframes.h - airframes for the mixer tests, inline so the
 * tests do not depend on which files firmware/airframes/ ships yet. Motor
 * numbers are plausible for each class (see each comment); geometry is what
 * the tests need (X quad, X hexa, big X octo, nano quad, tilted hexa,
 * omnicopter). Parse with mta_parse(). */
#ifndef TESTS_MIXER_TEST_AIRFRAMES_H
#define TESTS_MIXER_TEST_AIRFRAMES_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "model/airframe.h"

/* the shipped quad_x.af, copied (hover duty 0.4707 in its comments) */
static const char MTA_QUAD_X[] =
    "name quad_x\nmass 1.0\ninertia 0.011 0.011 0.021 0 0 0\nc_lift 8.9e-6\nkappa 0.016\n"
    "k_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
    "rotor 0.120208 0.120208 0.0 0 0 1 cw\nrotor 0.120208 -0.120208 0.0 0 0 1 ccw\n"
    "rotor -0.120208 -0.120208 0.0 0 0 1 cw\nrotor -0.120208 0.120208 0.0 0 0 1 ccw\n"
    "duty_min 0.05\nduty_max 1.0\nesc_protocol dshot600\nmotor_poles 14\n";

/* 1.5 kg X hexa, quad_x's motors, arms 0.2 m at 30 + 60 k degrees, spins alternate */
static const char MTA_HEXA_X[] =
    "name hexa_x\nmass 1.5\ninertia 0.03 0.03 0.055 0 0 0\nc_lift 8.9e-6\nkappa 0.016\n"
    "k_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
    "rotor 0.173205 0.1 0 0 0 1 cw\nrotor 0 0.2 0 0 0 1 ccw\nrotor -0.173205 0.1 0 0 0 1 cw\n"
    "rotor -0.173205 -0.1 0 0 0 1 ccw\nrotor 0 -0.2 0 0 0 1 cw\nrotor 0.173205 -0.1 0 0 0 1 ccw\n"
    "duty_min 0.05\nduty_max 1.0\nesc_protocol oneshot125\nmotor_poles 14\n";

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

/* hexa with each rotor tilted +-30 degrees about its arm (alternating), so its
 * six thrust lines span all six wrench directions */
static const char MTA_TILTED_HEXA[] =
    "name tilted_hexa\nmass 1.8\ninertia 0.03 0.03 0.055 0 0 0\nc_lift 8.9e-6\nkappa 0.016\n"
    "k_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
    "rotor 0.2 0 0 0 -0.5 0.866025 cw\n"
    "rotor 0.1 0.173205 0 -0.433013 0.25 0.866025 ccw\n"
    "rotor -0.1 0.173205 0 0.433013 0.25 0.866025 cw\n"
    "rotor -0.2 0 0 0 -0.5 0.866025 ccw\n"
    "rotor -0.1 -0.173205 0 -0.433013 0.25 0.866025 cw\n"
    "rotor 0.1 -0.173205 0 0.433013 0.25 0.866025 ccw\n"
    "duty_min 0.05\nduty_max 1.0\n";

/* omnicopter: 8 rotors at the corners of a cube, axes along the four body
 * diagonals' normals in pairs (any attitude, any wrench direction) */
static const char MTA_OMNI[] =
    "name omnicopter\nmass 1.5\ninertia 0.02 0.02 0.02 0 0 0\nc_lift 8.9e-6\nkappa 0.016\n"
    "k_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
    "rotor 0.15 0.15 0.15 1 -1 0 cw\nrotor 0.15 -0.15 0.15 0 1 1 ccw\n"
    "rotor -0.15 0.15 0.15 0 -1 1 ccw\nrotor -0.15 -0.15 0.15 -1 1 0 cw\n"
    "rotor 0.15 0.15 -0.15 0 1 -1 ccw\nrotor 0.15 -0.15 -0.15 -1 -1 0 cw\n"
    "rotor -0.15 0.15 -0.15 1 1 0 cw\nrotor -0.15 -0.15 -0.15 0 -1 -1 ccw\n"
    "duty_min 0.05\nduty_max 1.0\n";

static inline void mta_parse(const char *text, airframe_t *af)
{
    af_error_t e;
    if (airframe_parse(text, strlen(text), af, &e) != 0) {
        printf("test airframe refused: line %d: %s\n", e.line, e.msg);
        exit(2);
    }
}

#endif
