/* tests/test_plant_extras.c - the plant's rotor drag summed over the rotors
 * (host_sim/plant.c, frames whose rotors share one axis) against a second
 * method: the same drag worked rotor by rotor (fd_i = -c phi_i P (v + w x p_i),
 * torque p_i x fd_i), which the plant uses for frames with differing axes.
 * Both run the same spinning, tumbling flight; they must agree to double
 * rounding. */
#include <math.h>
#include <stdio.h>
#include "host_sim/airframe_file.h"
#include "host_sim/plant.h"
#include "tests/harness.h"

static int load(const char *name, airframe_t *af)
{
    char path[128], err[256];
    snprintf(path, sizeof path, "firmware/airframes/%s.af", name);
    if (airframe_load(path, af, err, sizeof err)) {
        printf("%s\n", err);
        return -1;
    }
    return 0;
}

static plant_t p1, p2;

TEST(summed_rotor_drag_equals_rotor_by_rotor)
{
    const char *names[] = {"quad_x", "hexa_x", "octo_x", "cf21_nano"};
    for (int a = 0; a < 4; a++) {
        airframe_t af;
        CHECK(load(names[a], &af) == 0, "load %s", names[a]);
        CHECK(af.drag_rotor_coef > 0, "%s has no rotor drag to test", names[a]);
        plant_extras_t ex;
        plant_extras_parse("all", &ex);
        plant_init(&p1, &af, &ex);
        plant_init(&p2, &af, &ex);
        CHECK(p1.drag_common_axis == 1, "%s: rotors share an axis", names[a]);
        p2.drag_common_axis = 0; /* rotor by rotor */
        double duty[AR_MAX_ROTORS];
        for (int i = 0; i < AR_MAX_ROTORS; i++) duty[i] = 0.3 + 0.05 * i;
        plant_set_duty(&p1, duty);
        plant_set_duty(&p2, duty);
        const double w0[3] = {0.5, -0.3, 0.8}, v0[3] = {1.0, -2.0, 0.5};
        for (int k = 0; k < 3; k++) {
            p1.x.w_b_rad_s[k] = p2.x.w_b_rad_s[k] = w0[k];
            p1.x.v_b_m_s[k] = p2.x.v_b_m_s[k] = v0[k];
        }
        for (int s = 0; s < 2000; s++) {
            plant_step(&p1, 0.001);
            plant_step(&p2, 0.001);
        }
        double worst = 0, scale = 1;
        for (int k = 0; k < 3; k++) {
            worst = fmax(worst, fabs(p1.x.v_b_m_s[k] - p2.x.v_b_m_s[k]));
            worst = fmax(worst, fabs(p1.x.w_b_rad_s[k] - p2.x.w_b_rad_s[k]));
            scale = fmax(scale, fmax(fabs(p1.x.v_b_m_s[k]), fabs(p1.x.w_b_rad_s[k])));
        }
        CHECK(worst <= 1e-12 * scale, "%s: summed vs per rotor differ by %g (scale %g)", names[a], worst, scale);
        /* and the drag does act: without it the flight differs by far more */
        plant_extras_t nodrag = ex;
        nodrag.drag = 0;
        plant_init(&p2, &af, &nodrag);
        plant_set_duty(&p2, duty);
        for (int k = 0; k < 3; k++) {
            p2.x.w_b_rad_s[k] = w0[k];
            p2.x.v_b_m_s[k] = v0[k];
        }
        for (int s = 0; s < 2000; s++) plant_step(&p2, 0.001);
        double dd = 0;
        for (int k = 0; k < 3; k++) dd = fmax(dd, fabs(p1.x.v_b_m_s[k] - p2.x.v_b_m_s[k]));
        CHECK(dd > 1e-3, "%s: drag has no effect (%g)", names[a], dd);
    }
}

TEST(tilted_frames_take_the_rotor_by_rotor_path)
{
    airframe_t af;
    CHECK(load("tilted_hexa", &af) == 0, "load");
    plant_extras_t ex;
    plant_extras_parse("all", &ex);
    plant_init(&p1, &af, &ex);
    CHECK(p1.drag_common_axis == 0, "tilted_hexa taken for a common-axis frame");
}

int main(void)
{
    RUN(summed_rotor_drag_equals_rotor_by_rotor);
    RUN(tilted_frames_take_the_rotor_by_rotor_path);
    TEST_MAIN_END();
}
