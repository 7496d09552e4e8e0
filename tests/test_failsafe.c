/* tests/test_failsafe.c - the arming/failsafe state machine and the sensor
 * monitor (firmware/failsafe.h), against the transition table in the header:
 * every transition and every refusal, with its reason and timing. */
#include <math.h>
#include <string.h>
#include "firmware/failsafe.h"
#include "tests/harness.h"

static fs_cfg_t cfg(void)
{
    fs_cfg_t c;
    memset(&c, 0, sizeof c);
    c.dt_s = 0.001f;
    c.gyro_max_rad_s = 34.9f;
    c.accel_max_m_s2 = 157.0f;
    c.frozen_samples = 51;
    c.vbat_min_v = 6.0f;
    c.vbat_max_v = 16.0f;
    c.vbat_low_samples = 500;
    c.link_timeout_s = 0.3f;
    c.hold_s = 3.0f;
    c.crash_angle_rad = 1.0472f;
    c.crash_s = 0.3f;
    c.land_detect_s = 0.5f;
    c.arm_tilt_max_rad = 0.5236f;
    c.ready_s = 0.5f;
    return c;
}

/* everything healthy, pilot not yet arming */
static fs_inputs_t healthy(void)
{
    fs_inputs_t in;
    memset(&in, 0, sizeof in);
    in.link_alive = 1;
    in.thrust_low = 1;
    in.airframe_ok = 1;
    in.estimate_ready = 1;
    in.pos_ok = 1;
    in.needs_position = 1;
    return in;
}

/* run n periods with the same inputs; returns the number of events and the last one */
static int run(failsafe_t *fs, const fs_inputs_t *in, int n, fs_event_t *last)
{
    int events = 0;
    fs_event_t ev;
    for (int i = 0; i < n; i++)
        if (fs_step(fs, in, &ev)) { events++; if (last) *last = ev; }
    return events;
}

/* a machine that is armed after a clean arming sequence */
static void armed(failsafe_t *fs)
{
    fs_cfg_t c = cfg();
    fs_init(fs, &c);
    fs_inputs_t in = healthy();
    run(fs, &in, 600, NULL); /* healthy for ready_s */
    in.arm_request = 1;
    run(fs, &in, 1, NULL);
}

TEST(arms_on_rising_edge_only_when_ready)
{
    fs_cfg_t c = cfg();
    failsafe_t fs;
    fs_init(&fs, &c);
    fs_inputs_t in = healthy();
    in.arm_request = 1; /* switch already on at power-up */
    CHECK(run(&fs, &in, 700, NULL) == 0, "a switch on at power-up must not arm");
    CHECK(fs.state == FS_DISARMED, "state %d", fs.state);
    in.arm_request = 0;
    run(&fs, &in, 1, NULL);
    in.arm_request = 1;
    fs_event_t ev;
    CHECK(run(&fs, &in, 1, &ev) == 1, "rising edge reported");
    CHECK(fs.state == FS_ARMED && ev.from == FS_DISARMED && ev.to == FS_ARMED && ev.reason == FS_R_ARM_REQUEST,
          "armed: %d %d->%d %d", fs.state, ev.from, ev.to, ev.reason);
}

TEST(sensors_must_be_healthy_for_ready_s)
{
    fs_cfg_t c = cfg();
    failsafe_t fs;
    fs_init(&fs, &c);
    fs_inputs_t in = healthy();
    run(&fs, &in, 300, NULL); /* 0.3 s < ready_s */
    in.arm_request = 1;
    fs_event_t ev;
    CHECK(run(&fs, &in, 1, &ev) == 1 && ev.reason == FS_R_REFUSE_SENSORS && ev.to == FS_DISARMED,
          "early arm refused for sensors, got %d", ev.reason);
    CHECK(fs.state == FS_DISARMED, "still disarmed");
}

/* each arming condition alone refuses with its own reason */
TEST(each_refusal_has_its_reason)
{
    struct { const char *what; fs_reason_t want; } cases[] = {
        {"link", FS_R_REFUSE_LINK},         {"airframe", FS_R_REFUSE_AIRFRAME},
        {"gyro", FS_R_REFUSE_SENSORS},      {"estimate", FS_R_REFUSE_SENSORS},
        {"position", FS_R_REFUSE_POSITION}, {"throttle", FS_R_REFUSE_THROTTLE},
        {"tilt", FS_R_REFUSE_TILT},         {"vbat", FS_R_REFUSE_SENSORS},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        fs_cfg_t c = cfg();
        failsafe_t fs;
        fs_init(&fs, &c);
        fs_inputs_t in = healthy();
        run(&fs, &in, 600, NULL);
        const char *w = cases[k].what;
        if (!strcmp(w, "link")) in.link_alive = 0;
        if (!strcmp(w, "airframe")) in.airframe_ok = 0;
        if (!strcmp(w, "gyro")) in.sensor_faults = FS_SENS_GYRO_NAN;
        if (!strcmp(w, "estimate")) in.estimate_ready = 0;
        if (!strcmp(w, "position")) in.pos_ok = 0;
        if (!strcmp(w, "throttle")) in.thrust_low = 0;
        if (!strcmp(w, "tilt")) in.tilt_rad = 0.8f;
        if (!strcmp(w, "vbat")) in.sensor_faults = FS_SENS_VBAT;
        in.arm_request = 0;
        run(&fs, &in, 1, NULL);
        in.arm_request = 1;
        fs_event_t ev;
        memset(&ev, 0, sizeof ev);
        int n = run(&fs, &in, 1, &ev);
        CHECK(n == 1 && ev.from == FS_DISARMED && ev.to == FS_DISARMED && ev.reason == cases[k].want,
              "%s: n %d reason %s (want %s)", w, n, fs_reason_name(ev.reason), fs_reason_name(cases[k].want));
        CHECK(fs.state == FS_DISARMED, "%s: stays disarmed", w);
    }
}

TEST(position_needed_only_in_position_mode)
{
    fs_cfg_t c = cfg();
    failsafe_t fs;
    fs_init(&fs, &c);
    fs_inputs_t in = healthy();
    in.pos_ok = 0;
    in.needs_position = 0; /* attitude mode */
    run(&fs, &in, 600, NULL);
    in.arm_request = 1;
    run(&fs, &in, 1, NULL);
    CHECK(fs.state == FS_ARMED, "attitude mode arms without position: %d", fs.state);
}

TEST(link_loss_hold_then_land_then_disarm)
{
    failsafe_t fs;
    armed(&fs);
    CHECK(fs.state == FS_ARMED, "armed first");
    fs_inputs_t in = healthy();
    in.arm_request = 1;
    in.link_alive = 0;
    fs_event_t ev;
    /* just under the timeout: still armed */
    CHECK(run(&fs, &in, 299, NULL) == 0 && fs.state == FS_ARMED, "armed until the timeout");
    CHECK(run(&fs, &in, 1, &ev) == 1 && fs.state == FS_HOLD && ev.reason == FS_R_LINK_LOST,
          "HOLD at 0.3 s: %d %s", fs.state, fs_reason_name(ev.reason));
    CHECK(run(&fs, &in, 2999, NULL) == 0 && fs.state == FS_HOLD, "hold for 3 s");
    CHECK(run(&fs, &in, 1, &ev) == 1 && fs.state == FS_LAND && ev.reason == FS_R_HOLD_TIMEOUT,
          "LAND after hold: %d %s", fs.state, fs_reason_name(ev.reason));
    /* the link coming back does not cancel a landing */
    in.link_alive = 1;
    CHECK(run(&fs, &in, 100, NULL) == 0 && fs.state == FS_LAND, "landing kept");
    in.landed = 1;
    CHECK(run(&fs, &in, 499, NULL) == 0 && fs.state == FS_LAND, "landed must last 0.5 s");
    CHECK(run(&fs, &in, 1, &ev) == 1 && fs.state == FS_DISARMED && ev.reason == FS_R_LANDED,
          "disarmed when landed: %d %s", fs.state, fs_reason_name(ev.reason));
}

TEST(link_back_during_hold_resumes)
{
    failsafe_t fs;
    armed(&fs);
    fs_inputs_t in = healthy();
    in.arm_request = 1;
    in.link_alive = 0;
    run(&fs, &in, 400, NULL);
    CHECK(fs.state == FS_HOLD, "in hold");
    in.link_alive = 1;
    fs_event_t ev;
    CHECK(run(&fs, &in, 1, &ev) == 1 && fs.state == FS_ARMED && ev.reason == FS_R_LINK_BACK, "resumed: %d", fs.state);
}

TEST(a_stale_switch_on_a_dead_link_does_not_disarm)
{
    failsafe_t fs;
    armed(&fs);
    fs_inputs_t in = healthy();
    in.link_alive = 0;
    in.arm_request = 0; /* garbage from a dead link */
    run(&fs, &in, 100, NULL);
    CHECK(fs.state == FS_ARMED, "not disarmed by a dead link's switch: %d", fs.state);
    in.link_alive = 1;
    fs_event_t ev;
    CHECK(run(&fs, &in, 1, &ev) == 1 && fs.state == FS_DISARMED && ev.reason == FS_R_DISARM_REQUEST,
          "a live link's disarm is obeyed");
}

TEST(faults_in_flight)
{
    struct { uint32_t fault; fs_state_t to; fs_reason_t why; } cases[] = {
        {FS_SENS_GYRO_NAN, FS_DISARMED, FS_R_GYRO_FAULT},
        {FS_SENS_GYRO_FROZEN, FS_DISARMED, FS_R_GYRO_FAULT},
        {FS_SENS_GYRO_RANGE, FS_DISARMED, FS_R_GYRO_FAULT},
        {FS_SENS_ACC_NAN, FS_LAND, FS_R_ACCEL_FAULT},
        {FS_SENS_ACC_FROZEN, FS_LAND, FS_R_ACCEL_FAULT},
        {FS_SENS_VBAT, FS_LAND, FS_R_VBAT_FAULT},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        failsafe_t fs;
        armed(&fs);
        fs_inputs_t in = healthy();
        in.arm_request = 1;
        in.sensor_faults = cases[k].fault;
        fs_event_t ev;
        CHECK(run(&fs, &in, 1, &ev) == 1 && fs.state == cases[k].to && ev.reason == cases[k].why,
              "fault 0x%x: state %s reason %s", cases[k].fault, fs_state_name(fs.state), fs_reason_name(ev.reason));
    }
    /* position lost while needed: land */
    failsafe_t fs;
    armed(&fs);
    fs_inputs_t in = healthy();
    in.arm_request = 1;
    in.pos_ok = 0;
    fs_event_t ev;
    CHECK(run(&fs, &in, 1, &ev) == 1 && fs.state == FS_LAND && ev.reason == FS_R_POS_LOST, "position lost");
    /* a gyro fault while landing still disarms */
    in.sensor_faults = FS_SENS_GYRO_NAN;
    CHECK(run(&fs, &in, 1, &ev) == 1 && fs.state == FS_DISARMED && ev.reason == FS_R_GYRO_FAULT, "gyro in land");
}

TEST(crash_needs_crash_s_beyond_the_angle)
{
    failsafe_t fs;
    armed(&fs);
    fs_inputs_t in = healthy();
    in.arm_request = 1;
    in.att_error_rad = 1.2f;
    CHECK(run(&fs, &in, 299, NULL) == 0 && fs.state == FS_ARMED, "0.299 s beyond: still armed");
    in.att_error_rad = 0.2f; /* back inside: the count restarts */
    run(&fs, &in, 1, NULL);
    in.att_error_rad = 1.2f;
    CHECK(run(&fs, &in, 299, NULL) == 0, "restarted count");
    fs_event_t ev;
    CHECK(run(&fs, &in, 1, &ev) == 1 && fs.state == FS_DISARMED && ev.reason == FS_R_CRASH, "crash disarm");
    /* NaN attitude error counts as beyond */
    armed(&fs);
    in.att_error_rad = NAN;
    CHECK(run(&fs, &in, 300, &ev) == 1 && ev.reason == FS_R_CRASH, "NaN attitude error is a crash");
}

TEST(sensor_monitor)
{
    fs_cfg_t c = cfg();
    fs_sensors_t s;
    fs_sensors_init(&s);
    float g[3] = {0.01f, -0.02f, 0.003f}, a[3] = {0.1f, 0.0f, 9.8f};
    CHECK(fs_sensors_check(&s, &c, g, a, 12.0f) == 0, "healthy");
    float gn[3] = {0.0f, NAN, 0.0f};
    CHECK(fs_sensors_check(&s, &c, gn, a, 12.0f) & FS_SENS_GYRO_NAN, "NaN gyro");
    float gi[3] = {INFINITY, 0.0f, 0.0f};
    CHECK(fs_sensors_check(&s, &c, gi, a, 12.0f) & FS_SENS_GYRO_NAN, "inf gyro");
    float gr[3] = {0.0f, 40.0f, 0.0f};
    CHECK(fs_sensors_check(&s, &c, gr, a, 12.0f) & FS_SENS_GYRO_RANGE, "gyro beyond full scale");
    float ar[3] = {0.0f, -200.0f, 0.0f};
    CHECK(fs_sensors_check(&s, &c, g, ar, 12.0f) & FS_SENS_ACC_RANGE, "accel beyond full scale");
    /* frozen: the same bits frozen_samples times in a row */
    fs_sensors_init(&s);
    uint32_t f = 0;
    for (int i = 0; i < 50; i++) {
        g[0] = 0.001f * (float)i; /* the gyro moves, the accelerometer is stuck */
        f = fs_sensors_check(&s, &c, g, a, 12.0f);
    }
    CHECK(!(f & FS_SENS_ACC_FROZEN), "49 repeats are not yet frozen");
    g[0] = 1.0f;
    f = fs_sensors_check(&s, &c, g, a, 12.0f);
    CHECK((f & FS_SENS_ACC_FROZEN) && !(f & FS_SENS_GYRO_FROZEN), "frozen accel after 50 repeats: 0x%x", f);
    a[0] = 0.2f;
    f = fs_sensors_check(&s, &c, g, a, 12.0f);
    CHECK(!(f & FS_SENS_ACC_FROZEN), "moving again clears it");
    /* battery: NaN or too high at once, low only when it lasts */
    CHECK(fs_sensors_check(&s, &c, g, a, NAN) & FS_SENS_VBAT, "NaN battery");
    CHECK(fs_sensors_check(&s, &c, g, a, 20.0f) & FS_SENS_VBAT, "battery above range");
    fs_sensors_init(&s);
    for (int i = 0; i < 499; i++) {
        a[0] = (float)i; /* keep the accelerometer moving */
        f = fs_sensors_check(&s, &c, g, a, 3.0f);
    }
    CHECK(!(f & FS_SENS_VBAT), "a 0.5 s sag is not yet a fault");
    f = fs_sensors_check(&s, &c, g, a, 3.0f);
    CHECK(f & FS_SENS_VBAT, "lasting low battery is");
}

TEST(names_cover_the_enums)
{
    for (int s = 0; s < FS_STATE_COUNT; s++) CHECK(strcmp(fs_state_name((fs_state_t)s), "?") != 0, "state %d", s);
    for (int r = 0; r < FS_REASON_COUNT; r++) CHECK(strcmp(fs_reason_name((fs_reason_t)r), "?") != 0, "reason %d", r);
    CHECK(strcmp(fs_state_name((fs_state_t)99), "?") == 0, "out of range");
}

/* a land request takes an armed vehicle to LAND, which then ends disarmed once
 * landed; a dead link's land flag is not obeyed (it may be stale) */
TEST(land_request_lands_then_disarms)
{
    failsafe_t fs;
    fs_event_t ev;
    armed(&fs);
    fs_inputs_t in = healthy();
    in.arm_request = 1;
    in.land_request = 1;
    in.link_alive = 0;
    CHECK(run(&fs, &in, 1, &ev) == 0 && fs.state == FS_ARMED);
    in.link_alive = 1;
    CHECK(run(&fs, &in, 1, &ev) == 1 && ev.to == FS_LAND && ev.reason == FS_R_LAND_REQUEST);
    in.landed = 1;
    run(&fs, &in, 5000, &ev);
    CHECK(fs.state == FS_DISARMED && ev.reason == FS_R_LANDED);
}

int main(void)
{
    RUN(arms_on_rising_edge_only_when_ready);
    RUN(sensors_must_be_healthy_for_ready_s);
    RUN(each_refusal_has_its_reason);
    RUN(position_needed_only_in_position_mode);
    RUN(link_loss_hold_then_land_then_disarm);
    RUN(link_back_during_hold_resumes);
    RUN(a_stale_switch_on_a_dead_link_does_not_disarm);
    RUN(faults_in_flight);
    RUN(crash_needs_crash_s_beyond_the_angle);
    RUN(sensor_monitor);
    RUN(names_cover_the_enums);
    RUN(land_request_lands_then_disarms);
    TEST_MAIN_END();
}
