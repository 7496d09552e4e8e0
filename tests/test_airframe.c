/* tests/test_airframe.c - the airframe parser: every shipped file parses, the
 * values are read exactly, and a table of bad files is refused with the line
 * and the expected message, leaving the output untouched. */
#include <stdio.h>
#include <stdlib.h>
#include "host_sim/airframe_file.h"
#include "tests/harness.h"

#define GOOD_HEAD                                   \
    "name t\nmass 1.0\ninertia 0.011 0.011 0.021 0 0 0\n" \
    "c_lift 8.9e-6\nkappa 0.016\nk_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n"
#define ROTORS4                                     \
    "rotor 0.12 0.12 0 0 0 1 cw\nrotor 0.12 -0.12 0 0 0 1 ccw\n" \
    "rotor -0.12 -0.12 0 0 0 1 cw\nrotor -0.12 0.12 0 0 0 1 ccw\n"

static int parse(const char *text, airframe_t *af, af_error_t *e)
{
    return airframe_parse(text, strlen(text), af, e);
}

TEST(shipped_airframes_parse)
{
    const char *files[] = {"quad_x", "quad_plus", "hexa_x", "octo_x", "y6", "tilted_hexa",
                           "omnicopter", "cf21_nano"};
    int rotors[] = {4, 4, 6, 8, 6, 6, 8, 4};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[128], err[256];
        snprintf(path, sizeof path, "firmware/airframes/%s.af", files[i]);
        airframe_t af;
        int rc = airframe_load(path, &af, err, sizeof err);
        CHECK(rc == 0, "%s", err);
        if (rc == 0) {
            CHECK(strcmp(af.name, files[i]) == 0, "name %s in %s", af.name, path);
            CHECK(af.n_rotors == rotors[i], "%s: %d rotors", path, af.n_rotors);
        }
    }
}

TEST(values_read_exactly)
{
    airframe_t af;
    af_error_t e;
    const char *t = GOOD_HEAD ROTORS4 "duty_min 0.07\nesc_protocol oneshot125\nmotor_poles 12\n"
                    "alloc_weights 1 1 2 1e4 1e4 100\n";
    CHECK(parse(t, &af, &e) == 0, "%d: %s", e.line, e.msg);
    CHECK(af.c_lift == 8.9e-6 && af.kappa_m == 0.016 && af.k_t == 0.0104 && af.vcc_v == 12.4);
    CHECK(af.j_rotor_kg_m2 == 3.0e-5 && af.r_motor_ohm == 0.10 && af.mass_kg == 1.0);
    CHECK(af.rotor[1].pos_m[1] == -0.12 && af.rotor[1].spin == -1 && af.rotor[0].spin == 1);
    CHECK(af.duty_min == 0.07 && af.duty_max == 1.0 && af.esc_protocol == AF_ESC_ONESHOT125);
    CHECK(af.motor_poles == 12 && af.has_alloc_weight && af.alloc_weight[3] == 1e4);
    /* an un-normalised axis is normalised; a tilt axis is read */
    const char *t2 = GOOD_HEAD "rotor 0 0 0.1  3 0 4 cw 0 2 0\n";
    CHECK(parse(t2, &af, &e) == 0, "%d: %s", e.line, e.msg);
    CHECK(af.rotor[0].axis[0] == 0.6 && af.rotor[0].axis[2] == 0.8);
    CHECK(af.rotor[0].tilt_axis[1] == 1.0);
    /* comments, blank lines, CRLF and tabs */
    const char *t3 = "# a comment\r\n\r\n" GOOD_HEAD "\trotor 0 0 0 0 0 1 ccw   # trailing\r\n";
    CHECK(parse(t3, &af, &e) == 0, "%d: %s", e.line, e.msg);
}

typedef struct {
    const char *what;
    const char *text;
    int line;            /* expected line, 0 = whole file */
    const char *expect;  /* substring of the message */
} bad_case_t;

TEST(bad_files_refused_with_line_and_reason)
{
    static const bad_case_t cases[] = {
        {"unknown key", GOOD_HEAD "colour red\n" ROTORS4, 10, "unknown key 'colour'"},
        {"junk after number", "name t\nmass 1.0kg\n", 2, "expected a number"},
        {"nan", GOOD_HEAD "rotor nan 0 0 0 0 1 cw\n", 10, "expected a number"},
        {"inf", "name t\nmass inf\n", 2, "expected a number"},
        {"huge exponent", "name t\nmass 1e999\n", 2, "out of range"},
        {"zero-length axis", GOOD_HEAD "rotor 0.1 0 0 0 0 0 cw\n", 10, "zero length"},
        {"zero tilt axis", GOOD_HEAD "rotor 0.1 0 0 0 0 1 cw 0 0 0\n", 10, "tilt axis"},
        {"unknown spin", GOOD_HEAD "rotor 0.1 0 0 0 0 1 clockwise\n", 10, "'cw' or 'ccw'"},
        {"missing required key", "name t\nmass 1\n" ROTORS4, 0, "missing required key"},
        {"no rotors", GOOD_HEAD, 0, "no rotor"},
        {"not positive definite", "name t\nmass 1.0\ninertia 0.01 0.01 0.02 0.02 0 0\n"
         "c_lift 8.9e-6\nkappa 0.016\nk_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n" ROTORS4,
         3, "not positive definite"},
        {"negative inertia", "name t\nmass 1.0\ninertia -0.01 0.01 0.02 0 0 0\n"
         "c_lift 8.9e-6\nkappa 0.016\nk_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n" ROTORS4,
         3, "not positive definite"},
        {"short rotor line", GOOD_HEAD "rotor 0.1 0 0 0 0 1\n", 10, "expected 'rotor px"},
        {"binary garbage", "name t\n\x01\x02\xff\xfe", 2, "unexpected byte"},
        {"embedded NUL", "name t\nmass 1\0\n", 2, "unexpected byte 0x00"},
        {"empty file", "", 0, "missing required key 'name'"},
        {"duplicate key", "name t\nmass 1\nmass 2\n", 3, "duplicate key 'mass'"},
        {"too many rotors", GOOD_HEAD ROTORS4 ROTORS4 ROTORS4 "rotor 0 0 0 0 0 1 cw\n", 22, "too many rotors"},
        {"negative mass", "name t\nmass -1\n", 2, "outside its allowed range"},
        {"zero resistance", GOOD_HEAD "r_motor 0\n", 10, "duplicate key"},
        {"wrong value count", "name t\ninertia 1 1 1\n", 2, "expected this many values"},
        {"bad protocol", "name t\nesc_protocol can\n", 2, "esc_protocol"},
        {"fractional poles", "name t\nmotor_poles 7.5\n", 2, "whole number"},
        {"odd poles", GOOD_HEAD ROTORS4 "motor_poles 7\n", 0, "even"},
        {"duty range", GOOD_HEAD ROTORS4 "duty_min 0.5\nduty_max 0.4\n", 0, "duty_max"},
        {"bad name", "name two words\n", 1, "expected this many values"},
        {"lone sign", "name t\nmass -\n", 2, "expected a number"},
        {"exponent without digits", "name t\nmass 1e\n", 2, "expected a number"},
        {"long line", "name t\n# ok comment can be long ......................................................................................................................................................................................................................................................................\nmass 1 .....................................................................................................................................................................................................................................................................\n", 3, ""},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const bad_case_t *c = &cases[i];
        airframe_t af;
        memset(&af, 0x5a, sizeof af);
        airframe_t before = af;
        af_error_t e = {0, ""};
        size_t len = strlen(c->text);
        if (strcmp(c->what, "embedded NUL") == 0) len = 15;
        int rc = airframe_parse(c->text, len, &af, &e);
        CHECK(rc == -1, "%s: accepted", c->what);
        CHECK(memcmp(&af, &before, sizeof af) == 0, "%s: output changed", c->what);
        CHECK(e.line == c->line, "%s: line %d, expected %d (%s)", c->what, e.line, c->line, e.msg);
        CHECK(strstr(e.msg, c->expect) != NULL, "%s: message '%s' lacks '%s'", c->what, e.msg,
              c->expect);
    }
}

TEST(load_names_the_file_and_line)
{
    const char *path = "build/test_airframe_bad.af";
    FILE *f = fopen(path, "w");
    CHECK(f != NULL);
    if (!f) return;
    fputs("name x\nmass 1.0.0\n", f);
    fclose(f);
    airframe_t af;
    char err[256];
    CHECK(airframe_load(path, &af, err, sizeof err) == -1);
    CHECK(strstr(err, "build/test_airframe_bad.af:2:") == err, "%s", err);
    CHECK(airframe_load("build/no/such/file.af", &af, err, sizeof err) == -1);
    CHECK(strstr(err, "cannot open") != NULL, "%s", err);
    remove(path);
}

/* The decimal reader is exact where a correctly rounded conversion is (the
 * C library's strtod is the second method here; the parser does not use it). */
TEST(numbers_agree_with_strtod)
{
    const char *nums[] = {"0.1", "12.4", "8.9e-6", "3.0e-5", "-0.120208", "999.999999999999",
                          "0.000000001", "2.5E+2", "0.1234567890123456789012", "+7", ".5", "5.", "16.571710e-6", "0.016"};
    for (size_t i = 0; i < sizeof nums / sizeof nums[0]; i++) {
        char text[256];
        snprintf(text, sizeof text, GOOD_HEAD "rotor %s 0 0 0 0 1 cw\n", nums[i]);
        airframe_t af;
        af_error_t e;
        int rc = parse(text, &af, &e);
        CHECK(rc == 0, "%s: %s", nums[i], e.msg);
        if (rc == 0 && fabs(strtod(nums[i], NULL)) <= 1e3)
            CHECK(af.rotor[0].pos_m[0] == strtod(nums[i], NULL), "%s read as %.17g", nums[i],
                  af.rotor[0].pos_m[0]);
    }
}

/* The allowed ranges are inclusive and their ends are the decimal values
 * themselves: a number just past an end (15 digits, so read exactly) is
 * refused, the end accepted. */
TEST(range_ends_are_exact_and_inclusive)
{
    static const struct { const char *line; int ok; } cases[] = {
        {"duty_min 0.99", 1}, {"duty_min 0.990000000000001", 0},
        {"duty_min 0\nduty_max 0.01", 1}, {"duty_min 0\nduty_max 0.00999999999999999", 0},
        {"alloc_weights 1e12 1e-9 1 1 1 1", 1}, {"alloc_weights 1.00000000000001e12 1 1 1 1 1", 0},
        {"alloc_weights 1 9.99999999999999e-10 1 1 1 1", 0},
        {"esc_resolution 1000000", 1}, {"esc_resolution 1000001", 0}, {"motor_poles 2", 1}, {"motor_poles 0", 0},
        {"battery_r 0", 1}, {"battery_r -0", 1}, {"battery_r -1e-300", 0}, {"battery_r 100", 1},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char text[512];
        snprintf(text, sizeof text, GOOD_HEAD ROTORS4 "%s\n", cases[i].line);
        airframe_t af;
        af_error_t e;
        int rc = parse(text, &af, &e);
        CHECK((rc == 0) == cases[i].ok, "'%s': rc %d (%s)", cases[i].line, rc, e.msg);
        if (!cases[i].ok) CHECK(strstr(e.msg, "outside its allowed range") != NULL, "%s: %s", cases[i].line, e.msg);
    }
    /* c_lift's lower end, 1e-15, with the rest of a good file */
    static const char *const c_lift[2] = {"1e-15", "9.99999999999999e-16"};
    for (int i = 0; i < 2; i++) {
        char text[512];
        snprintf(text, sizeof text, "name t\nmass 1.0\ninertia 0.011 0.011 0.021 0 0 0\nc_lift %s\n"
                 "kappa 0.016\nk_t 0.0104\nr_motor 0.10\nj_rotor 3.0e-5\nvcc 12.4\n" ROTORS4, c_lift[i]);
        airframe_t af;
        af_error_t e;
        int rc = parse(text, &af, &e);
        CHECK(i == 0 ? rc == 0 && af.c_lift == 1e-15 : rc == -1 && strstr(e.msg, "outside") != NULL, "c_lift %s: %s", c_lift[i], e.msg);
    }
}

int main(void)
{
    RUN(shipped_airframes_parse);
    RUN(values_read_exactly);
    RUN(bad_files_refused_with_line_and_reason);
    RUN(load_names_the_file_and_line);
    RUN(numbers_agree_with_strtod);
    RUN(range_ends_are_exact_and_inclusive);
    TEST_MAIN_END();
}
