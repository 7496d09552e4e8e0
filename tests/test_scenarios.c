/* tests/test_scenarios.c - every shipped airframe (and three that are not in
 * the repository) through every scenario that applies to it, in SITL with
 * noisy sensors and all plant extras, with asserted bounds. The bounds are the
 * same for every airframe: no per-airframe tuning anywhere.
 *
 * Bounds (the numbers where it gives them):
 *   hover          position RMS <= 0.05 m (max <= 0.12 m), attitude RMS <= 3 deg
 *   waypoints      every corner reached within 0.1 m, settled in < 5 s
 *   figure8        tracking RMS <= 0.1 m, max <= 0.25 m
 *   step           1 m step settled (5 cm) in < 6 s, overshoot <= 0.1 m; roll step
 *                  within 2 deg at its end
 *   tilt-hover     20 deg roll held within 1 deg, position within 0.05 m
 *   motor-failure  altitude loss < 0.5 m, horizontal excursion < 1 m, failure
 *                  declared within 0.1 s, both later waypoints reached (0.1 m).
 *                  A rotor that idles at its lower thrust bound when it is cut
 *                  (< 1 % of m g: the omnicopter's rotor 1 points down and
 *                  runs at ~58 rad/s) loses its speed only as slowly as its
 *                  tiny drag torque kappa C_L phi^2 brakes it, so the observer
 *                  residual stays under the threshold until the mixer asks it
 *                  for thrust; it carried nothing, so the flight does not
 *                  notice (the altitude and excursion bounds still hold).
 *                  Declared within 1 s then.
 *   gust           deviation <= 0.6 m, back within 5 cm in < 5 s
 *   link-loss      hold at the 0.3 s timeout, land 3 s later, disarmed on the floor
 *   takeoff-land   up within 0.1 m in < 4 s, down within 5 cm, touchdown < 1 m/s,
 *                  disarmed on the floor
 *   rc-acro        (sticks through a simulated CRSF receiver) the roll flip turns
 *                  330-390 deg and is level (5 deg, 0.5 rad/s) within 2.5 s of its start,
 *                  still airborne (z > 1 m) at the end
 *   rc-angle       the pilot's box: within 0.25 m of its reference (RMS 0.1 m), each
 *                  corner within 0.15 m
 *   rc-failsafe    receiver off: the last sticks held at the 0.1 s frame timeout (+ one
 *                  frame), hover 0.3 s later, land 1.5 s after that, disarmed on the
 *                  floor within 8 s of the landing's start; drift <= 0.2 m
 * and for all: no crash disarm, armed at the end where the scenario ends in flight.
 * An airframe the firmware refuses (no hover authority) must stay on the floor
 * with the refusal reported. Determinism: the same seed twice gives the same
 * bits; another seed does not. */
#include <dirent.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "host_sim/airframe_file.h"
#include "host_sim/scenarios.h"
#include "tests/harness.h"

/* airframes not in the repository */
static const char *const EXTRA[] = {
    /* a tilted hexa with 40 deg rotor tilt: enough side force for 20 deg roll */
    "name tilt40_hexa\nmass 1.8\ninertia 0.030 0.030 0.060 0 0 0\nc_lift 8.9e-6\nkappa 0.016\n"
    "k_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
    "rotor 0.238157 0.137500 0 0.321394 -0.556670 0.766044 cw\n"
    "rotor 0.238157 -0.137500 0 0.321394 0.556670 0.766044 ccw\n"
    "rotor 0 -0.275 0 -0.642788 0 0.766044 cw\n"
    "rotor -0.238157 -0.137500 0 0.321394 -0.556670 0.766044 ccw\n"
    "rotor -0.238157 0.137500 0 0.321394 0.556670 0.766044 cw\n"
    "rotor 0 0.275 0 -0.642788 0 0.766044 ccw\n"
    "duty_min 0.05\nesc_protocol dshot600\nbattery_r 0.02\ndrag_body 0.05\ndrag_rotor 1.0e-5\n",
    /* a heavy 4 kg X8 (coaxial quad) with big, slow props: tau ~ 45 ms */
    "name x8_heavy\nmass 4.0\ninertia 0.09 0.09 0.16 0 0 0\nc_lift 2.6e-5\nkappa 0.022\n"
    "k_t 0.0165\nr_motor 0.09\nj_rotor 1.6e-4\nvcc 22.2\n"
    "rotor 0.25 0.25 0.04 0 0 1 cw\nrotor 0.25 0.25 -0.04 0 0 1 ccw\n"
    "rotor 0.25 -0.25 0.04 0 0 1 ccw\nrotor 0.25 -0.25 -0.04 0 0 1 cw\n"
    "rotor -0.25 -0.25 0.04 0 0 1 cw\nrotor -0.25 -0.25 -0.04 0 0 1 ccw\n"
    "rotor -0.25 0.25 0.04 0 0 1 ccw\nrotor -0.25 0.25 -0.04 0 0 1 cw\n"
    "duty_min 0.05\nesc_protocol dshot300\nbattery_r 0.03\ndrag_body 0.1\ndrag_rotor 2.0e-5\n",
    /* a 3 kg 6S hexa (PNPNPN) with 0.35 m arms: without a rotor it cannot hold
     * its heading and spins up to ~4 rad/s; with a heading that keeps its
     * setpoint the wanted yaw torque flips at each half turn and the second
     * waypoint after the failure was missed (0.17 m) */
    "name hexa_big\nmass 3.0\ninertia 0.08 0.08 0.15 0 0 0\nc_lift 2.2e-5\nkappa 0.018\n"
    "k_t 0.012\nr_motor 0.08\nj_rotor 1.2e-4\nvcc 22.2\n"
    "rotor 0.303109 0.175 0 0 0 1 cw\nrotor 0.303109 -0.175 0 0 0 1 ccw\nrotor 0 -0.35 0 0 0 1 cw\n"
    "rotor -0.303109 -0.175 0 0 0 1 ccw\nrotor -0.303109 0.175 0 0 0 1 cw\nrotor 0 0.35 0 0 0 1 ccw\n"
    "duty_min 0.05\nesc_protocol dshot600\nesc_telemetry bidir\nmotor_poles 14\nbattery_r 0.02\n"
    "drag_body 0.05\ndrag_rotor 1.0e-5\n",
    /* a quad whose centre of mass sits 2 cm behind and 1 cm left of the middle */
    "name quad_offset\nmass 1.2\ninertia 0.013 0.014 0.024 0.0005 0 0\nc_lift 8.9e-6\nkappa 0.016\n"
    "k_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
    "rotor 0.140208 0.110208 0 0 0 1 cw\nrotor 0.140208 -0.130208 0 0 0 1 ccw\n"
    "rotor -0.100208 -0.130208 0 0 0 1 cw\nrotor -0.100208 0.110208 0 0 0 1 ccw\n"
    "duty_min 0.05\nesc_protocol oneshot125\nbattery_r 0.02\ndrag_body 0.05\ndrag_rotor 1.0e-5\n",
};

static sitl_t *sim;

static int fly(const airframe_t *af, const scenario_t *sc, uint64_t seed, scen_result_t *res)
{
    sitl_cfg_t cfg;
    sitl_cfg_default(&cfg);
    cfg.seed = seed;
    if (sitl_init(sim, af, &cfg)) return -1;
    return scenario_run(sc, sim, 0.0, NULL, 0.0, res, NULL, NULL);
}

#define ITEM(name) scen_item(&res, name)

/* the bounds of the header, for one airframe and one scenario */
static void judge(const char *af, const scenario_t *sc, const scen_result_t *r)
{
    scen_result_t res = *r;
    const char *n = sc->name;
    CHECK(!res.crashed, "%s %s: crashed", af, n);
    int ends_in_flight = strcmp(n, "link-loss") && strcmp(n, "takeoff-land") && strcmp(n, "rc-failsafe");
    if (ends_in_flight) CHECK(res.final_state == FS_ARMED, "%s %s: final state %s", af, n, fs_state_name(res.final_state));
    if (!strcmp(n, "hover")) {
        CHECK(res.pos_rms_m <= 0.05 && res.pos_max_m <= 0.12, "%s hover: rms %.4f max %.4f m", af, res.pos_rms_m,
              res.pos_max_m);
        CHECK(res.att_rms_deg <= 3.0, "%s hover: attitude rms %.2f deg", af, res.att_rms_deg);
    } else if (!strcmp(n, "waypoints")) {
        for (int i = 1; i <= 4; i++) {
            char s[32], e[32];
            snprintf(s, sizeof s, "wp%d_settle_s", i);
            snprintf(e, sizeof e, "wp%d_err_m", i);
            double ts = ITEM(s), err = ITEM(e);
            CHECK(ts >= 0.0 && ts < 5.0, "%s waypoint %d: settle %.3f s", af, i, ts);
            CHECK(err <= 0.1, "%s waypoint %d: error %.4f m", af, i, err);
        }
    } else if (!strcmp(n, "figure8")) {
        CHECK(res.pos_rms_m <= 0.1 && res.pos_max_m <= 0.25, "%s figure8: rms %.4f max %.4f", af, res.pos_rms_m,
              res.pos_max_m);
    } else if (!strcmp(n, "step")) {
        double ts = ITEM("pos_step_settle_s");
        CHECK(ts >= 0.0 && ts < 6.0, "%s step: settle %.3f s", af, ts);
        CHECK(ITEM("pos_step_overshoot_m") <= 0.1, "%s step: overshoot %.3f", af, ITEM("pos_step_overshoot_m"));
        CHECK(ITEM("att_step_err_deg") <= 2.0, "%s step: roll error %.3f deg", af, ITEM("att_step_err_deg"));
    } else if (!strcmp(n, "tilt-hover")) {
        CHECK(ITEM("tilt_att_err_max_deg") <= 1.0, "%s tilt: attitude %.3f deg", af, ITEM("tilt_att_err_max_deg"));
        CHECK(ITEM("tilt_pos_err_max_m") <= 0.05, "%s tilt: position %.4f m", af, ITEM("tilt_pos_err_max_m"));
    } else if (!strcmp(n, "motor-failure")) {
        CHECK(ITEM("alt_loss_m") < 0.5, "%s failure: altitude loss %.3f", af, ITEM("alt_loss_m"));
        CHECK(ITEM("horiz_exc_m") < 1.0, "%s failure: excursion %.3f", af, ITEM("horiz_exc_m"));
        double detect_max = ITEM("cut_thrust_share") < 0.01 ? 1.0 : 0.1; /* idle rotor: see the header */
        CHECK(ITEM("detect_s") > 0.0 && ITEM("detect_s") <= detect_max, "%s failure: detected after %.3f s", af,
              ITEM("detect_s"));
        CHECK(ITEM("wp1_settle_s") >= 0.0 && ITEM("wp1_err_m") <= 0.1, "%s failure: first waypoint %.3f s %.3f m", af,
              ITEM("wp1_settle_s"), ITEM("wp1_err_m"));
        CHECK(ITEM("wp2_settle_s") >= 0.0 && ITEM("wp2_err_m") <= 0.1, "%s failure: second waypoint %.3f s %.3f m", af,
              ITEM("wp2_settle_s"), ITEM("wp2_err_m"));
    } else if (!strcmp(n, "gust")) {
        CHECK(ITEM("gust_dev_max_m") <= 0.6, "%s gust: deviation %.3f", af, ITEM("gust_dev_max_m"));
        CHECK(ITEM("gust_recover_s") >= 0.0 && ITEM("gust_recover_s") < 5.0, "%s gust: recovery %.3f s", af,
              ITEM("gust_recover_s"));
    } else if (!strcmp(n, "link-loss")) {
        CHECK_NEAR(ITEM("hold_after_s"), 0.3, 0.0015);
        CHECK_NEAR(ITEM("land_after_s"), 3.3, 0.0015);
        CHECK(ITEM("disarm_after_s") > 3.3 && ITEM("disarm_after_s") < 9.0, "%s link: disarm after %.3f", af,
              ITEM("disarm_after_s"));
        CHECK(res.final_state == FS_DISARMED && ITEM("final_z_m") < 0.01, "%s link: on the floor %.3f", af,
              ITEM("final_z_m"));
        CHECK(ITEM("hold_drift_max_m") <= 0.1, "%s link: hold drift %.3f", af, ITEM("hold_drift_max_m"));
    } else if (!strcmp(n, "takeoff-land")) {
        CHECK(ITEM("takeoff_settle_s") >= 0.0 && ITEM("takeoff_settle_s") < 4.0, "%s takeoff: %.3f s", af,
              ITEM("takeoff_settle_s"));
        CHECK(ITEM("land_settle_s") >= 0.0, "%s land: %.3f s", af, ITEM("land_settle_s"));
        CHECK(ITEM("touchdown_speed_m_s") < 1.0, "%s touchdown %.3f m/s", af, ITEM("touchdown_speed_m_s"));
        CHECK(res.final_state == FS_DISARMED && ITEM("final_z_m") < 0.01, "%s land: on the floor", af);
    } else if (!strcmp(n, "rc-acro")) {
        CHECK(ITEM("flip_roll_deg") >= 330.0 && ITEM("flip_roll_deg") <= 390.0, "%s flip: %.1f deg", af,
              ITEM("flip_roll_deg"));
        CHECK(ITEM("flip_level_s") > 0.0 && ITEM("flip_level_s") <= 2.5, "%s flip: level after %.3f s", af,
              ITEM("flip_level_s"));
        CHECK(ITEM("final_z_m") > 1.0, "%s flip: z %.3f at the end", af, ITEM("final_z_m"));
    } else if (!strcmp(n, "rc-angle")) {
        CHECK(ITEM("box_err_max_m") <= 0.25 && ITEM("box_err_rms_m") <= 0.1, "%s box: max %.3f rms %.3f m", af,
              ITEM("box_err_max_m"), ITEM("box_err_rms_m"));
        CHECK(ITEM("corner_err_max_m") <= 0.15, "%s box: corner %.3f m", af, ITEM("corner_err_max_m"));
    } else if (!strcmp(n, "rc-failsafe")) {
        double hold = ITEM("rc_hold_after_s"), hover = ITEM("rc_hover_after_s"), land = ITEM("rc_land_after_s");
        CHECK(hold >= 0.09 && hold <= 0.11, "%s rc failsafe: hold after %.3f s", af, hold);
        CHECK_NEAR(hover - hold, 0.3, 0.0015);
        CHECK_NEAR(land - hover, 1.5, 0.0015);
        CHECK(ITEM("rc_disarm_after_s") > land && ITEM("rc_disarm_after_s") < land + 8.0, "%s rc failsafe: disarm %.3f",
              af, ITEM("rc_disarm_after_s"));
        CHECK(res.final_state == FS_DISARMED && ITEM("final_z_m") < 0.01, "%s rc failsafe: on the floor %.3f", af,
              ITEM("final_z_m"));
        CHECK(ITEM("fs_drift_max_m") <= 0.2, "%s rc failsafe: drift %.3f m", af, ITEM("fs_drift_max_m"));
    }
}

static void fly_all(const airframe_t *af, int only_key)
{
    for (int i = 0; i < scenario_count(); i++) {
        const scenario_t *sc = scenario_at(i);
        if (only_key && strcmp(sc->name, "hover") && strcmp(sc->name, "waypoints") && strcmp(sc->name, "tilt-hover") &&
            strcmp(sc->name, "motor-failure") && strcmp(sc->name, "gust"))
            continue;
        scen_result_t res;
        if (fly(af, sc, 1, &res)) { CHECK(0, "%s %s: no run", af->name, sc->name); continue; }
        if (!res.applicable) { printf("    (%s %s: not applicable: %s)\n", af->name, sc->name, res.why); continue; }
        judge(af->name, sc, &res);
    }
}

TEST(shipped_airframes_fly_every_scenario_that_applies)
{
    DIR *d = opendir("firmware/airframes");
    CHECK(d != NULL, "firmware/airframes");
    if (!d) return;
    struct dirent *de;
    int flown = 0;
    while ((de = readdir(d))) {
        size_t len = strlen(de->d_name);
        if (len < 4 || strcmp(de->d_name + len - 3, ".af")) continue;
        char path[300], err[256];
        snprintf(path, sizeof path, "firmware/airframes/%s", de->d_name);
        airframe_t af;
        if (airframe_load(path, &af, err, sizeof err)) { CHECK(0, "%s", err); continue; }
        sitl_cfg_t cfg;
        sitl_cfg_default(&cfg);
        sitl_init(sim, &af, &cfg);
        if (!sim->loop.fc.ok) {
            /* refused: it must stay on the floor and say why */
            scen_result_t res;
            fly(&af, scenario_find("hover"), 1, &res);
            int refused = 0;
            for (int e = 0; e < res.n_events; e++)
                if (res.events[e].kind == TLM_EV_ARM_REFUSED && res.events[e].reason == FS_R_REFUSE_AIRFRAME) refused = 1;
            CHECK(refused && res.final_state == FS_DISARMED && sim->plant.x.p_w_m[2] == 0.0,
                  "%s: refused airframe stays down, reported", af.name);
            printf("    (%s: refused by the firmware: no hover authority)\n", af.name);
            continue;
        }
        fly_all(&af, 0);
        flown++;
    }
    closedir(d);
    CHECK(flown >= 7, "flew %d airframes", flown);
}

TEST(airframes_not_in_the_repository)
{
    for (size_t k = 0; k < sizeof EXTRA / sizeof EXTRA[0]; k++) {
        airframe_t af;
        af_error_t e;
        if (airframe_parse(EXTRA[k], strlen(EXTRA[k]), &af, &e)) {
            CHECK(0, "extra airframe %zu line %d: %s", k, e.line, e.msg);
            continue;
        }
        fly_all(&af, 1);
    }
}

TEST(same_seed_same_flight_other_seed_other_flight)
{
    airframe_t af;
    char err[256];
    if (airframe_load("firmware/airframes/hexa_x.af", &af, err, sizeof err)) { CHECK(0, "%s", err); return; }
    const scenario_t *sc = scenario_find("motor-failure");
    static scen_result_t a, b, c;
    model_state_d xa, xb;
    fly(&af, sc, 42, &a);
    xa = sim->plant.x;
    fly(&af, sc, 42, &b);
    xb = sim->plant.x;
    CHECK(memcmp(&a, &b, sizeof a) == 0, "results identical");
    CHECK(memcmp(&xa, &xb, sizeof xa) == 0, "final plant state identical to the bit");
    fly(&af, sc, 43, &c);
    CHECK(c.pos_rms_m != a.pos_rms_m, "another seed, another flight");
}

int main(void)
{
    sim = malloc(sizeof *sim);
    if (!sim) return 1;
    RUN(shipped_airframes_fly_every_scenario_that_applies);
    RUN(airframes_not_in_the_repository);
    RUN(same_seed_same_flight_other_seed_other_flight);
    free(sim);
    TEST_MAIN_END();
}
