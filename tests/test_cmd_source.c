/* tests/test_cmd_source.c - the command selector: priority order, each
 * source's own timeout, the lost flag, clock wrap, and the fallback to the
 * failsafe (link_alive = 0) when no source is fresh; while armed the owner
 * rule of cmd_source.h: the source that armed flies until it disarms, a stale
 * owner is the failsafe (never a disarm by a lower source's neutral command),
 * takeovers only by an arm edge (higher priority, or the owner stale or in
 * its own failsafe). The vehicle's side is played by hand here: armed is
 * reported as a flight stack that arms on the selected arm flag would. */
#include "tests/harness.h"
#include "firmware/cmd_source.h"

static const uint32_t TIMEOUTS[CMD_SRC_COUNT] = {200000u, 100000u, 500000u}; /* link, RC, GCS */

static fc_cmd_t cmd_with_throttle(float thr)
{
    fc_cmd_t c;
    fc_cmd_neutral(&c);
    c.throttle = thr;
    c.link_alive = 1;
    return c;
}

TEST(nothing_seen_gives_neutral_not_alive)
{
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t out = cmd_with_throttle(0.9f);
    CHECK(cmd_select(&s, 12345u, &out) == -1);
    CHECK(out.link_alive == 0 && out.arm == 0 && out.mode == FC_MODE_POSITION);
    CHECK(out.q_bw[0] == 1.0f && out.throttle == 0.0f);
}

TEST(rc_overrides_gcs_overrides_link)
{
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t link = cmd_with_throttle(0.1f), rc = cmd_with_throttle(0.2f), gcs = cmd_with_throttle(0.3f), out;
    cmd_source_put(&s, CMD_SRC_LINK, &link, 1000u);
    CHECK(cmd_select(&s, 1000u, &out) == CMD_SRC_LINK && out.throttle == 0.1f && out.link_alive == 1);
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 1000u);
    CHECK(cmd_select(&s, 1000u, &out) == CMD_SRC_GCS && out.throttle == 0.3f);
    cmd_source_put(&s, CMD_SRC_RC, &rc, 1000u);
    CHECK(cmd_select(&s, 1000u, &out) == CMD_SRC_RC && out.throttle == 0.2f);
}

TEST(each_source_times_out_on_its_own)
{
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t rc = cmd_with_throttle(0.2f), gcs = cmd_with_throttle(0.3f), out;
    cmd_source_put(&s, CMD_SRC_RC, &rc, 0u);
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 0u);
    CHECK(cmd_select(&s, 99999u, &out) == CMD_SRC_RC);     /* RC timeout 100 ms */
    CHECK(cmd_select(&s, 100000u, &out) == CMD_SRC_GCS);   /* RC stale at exactly its timeout */
    CHECK(cmd_select(&s, 499999u, &out) == CMD_SRC_GCS && out.link_alive == 1);
    CHECK(cmd_select(&s, 500000u, &out) == -1);
    /* none fresh: the last selected command (GCS), with the link flagged dead */
    CHECK(out.throttle == 0.3f && out.link_alive == 0);
}

TEST(lost_flag_makes_a_source_stale_until_it_sends_again)
{
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t rc = cmd_with_throttle(0.2f), link = cmd_with_throttle(0.1f), out;
    cmd_source_put(&s, CMD_SRC_RC, &rc, 0u);
    cmd_source_put(&s, CMD_SRC_LINK, &link, 0u);
    cmd_source_lost(&s, CMD_SRC_RC);
    CHECK(!cmd_source_fresh(&s, CMD_SRC_RC, 10u));
    CHECK(cmd_select(&s, 10u, &out) == CMD_SRC_LINK);
    cmd_source_put(&s, CMD_SRC_RC, &rc, 20u);
    CHECK(cmd_select(&s, 20u, &out) == CMD_SRC_RC);
}

TEST(freshness_survives_the_clock_wrap)
{
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t rc = cmd_with_throttle(0.2f), out;
    cmd_source_put(&s, CMD_SRC_RC, &rc, 0xFFFFFF00u);
    CHECK(cmd_select(&s, 0x00000100u, &out) == CMD_SRC_RC); /* 512 us later, across the wrap */
    CHECK(cmd_select(&s, 0xFFFFFF00u + 100000u, &out) == -1);
}

TEST(bad_source_ids_are_ignored)
{
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t c = cmd_with_throttle(0.5f), out;
    cmd_source_put(&s, (cmd_src_t)CMD_SRC_COUNT, &c, 0u);
    cmd_source_lost(&s, (cmd_src_t)7);
    CHECK(!cmd_source_fresh(&s, (cmd_src_t)9, 0u));
    CHECK(cmd_select(&s, 0u, &out) == -1);
}

static fc_cmd_t armed_cmd(float thr, int arm)
{
    fc_cmd_t c = cmd_with_throttle(thr);
    c.arm = (uint8_t)arm;
    return c;
}

/* one period: select, then the vehicle's state as a flight stack would have
 * it after flying that command (arms on arm = 1 with link alive, disarms on
 * arm = 0; the failsafe keeps it armed: it lands first) */
static int period(cmd_select_t *s, uint32_t now, fc_cmd_t *out, int *armed)
{
    int id = cmd_select(s, now, out);
    if (out->link_alive) *armed = out->arm != 0;
    cmd_select_vehicle(s, *armed);
    return id;
}

TEST(rc_loss_while_armed_is_the_failsafe_not_a_disarm)
{
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t rc = armed_cmd(0.6f, 1), link = armed_cmd(0.0f, 0), out;
    int armed = 0;
    cmd_source_put(&s, CMD_SRC_LINK, &link, 0u); /* a neutral, disarmed link all along */
    cmd_source_put(&s, CMD_SRC_RC, &rc, 0u);
    CHECK(period(&s, 0u, &out, &armed) == CMD_SRC_RC && armed, "the radio arms");
    CHECK(s.owner == CMD_SRC_RC);
    for (uint32_t t = 1000u; t < 400000u; t += 1000u) {
        cmd_source_put(&s, CMD_SRC_LINK, &link, t);
        if (t < 50000u) cmd_source_put(&s, CMD_SRC_RC, &rc, t); /* the radio goes away at 50 ms */
        int id = period(&s, t, &out, &armed);
        if (t < 149000u) { /* last put at 49 ms, RC timeout 100 ms */
            CHECK(id == CMD_SRC_RC && out.link_alive == 1, "t %u", t);
        } else {
            /* RC stale (100 ms): its last command, link dead; the link's arm = 0 never flown */
            CHECK(id == -1 && out.link_alive == 0 && out.arm == 1 && out.throttle == 0.6f, "t %u id %d", t, id);
        }
        CHECK(armed, "t %u: still armed", t);
    }
    CHECK(s.owner == CMD_SRC_RC && s.takeovers == 0);
    /* the radio comes back: it flies again */
    cmd_source_put(&s, CMD_SRC_RC, &rc, 400000u);
    CHECK(period(&s, 400000u, &out, &armed) == CMD_SRC_RC && out.link_alive == 1);
}

TEST(the_owner_disarms_a_bystander_cannot)
{
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t gcs = armed_cmd(0.4f, 1), rc_off = armed_cmd(0.0f, 0), out;
    int armed = 0;
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 0u);
    CHECK(period(&s, 0u, &out, &armed) == CMD_SRC_GCS && armed && s.owner == CMD_SRC_GCS);
    /* a radio switched on with its arm switch off: higher priority, but arm = 0 is no takeover */
    cmd_source_put(&s, CMD_SRC_RC, &rc_off, 1000u);
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 1000u);
    CHECK(period(&s, 1000u, &out, &armed) == CMD_SRC_GCS && armed && out.throttle == 0.4f);
    /* the owner disarms */
    gcs.arm = 0;
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 2000u);
    cmd_source_put(&s, CMD_SRC_RC, &rc_off, 2000u);
    period(&s, 2000u, &out, &armed);
    CHECK(!armed && s.owner == CMD_SRC_COUNT, "disarmed by its owner");
    /* disarmed: plain priority again */
    CHECK(period(&s, 3000u, &out, &armed) == CMD_SRC_RC);
}

TEST(the_radio_takes_over_by_its_arm_switch)
{
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t gcs = armed_cmd(0.4f, 1), rc = armed_cmd(0.7f, 0), out;
    int armed = 0;
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 0u);
    period(&s, 0u, &out, &armed);
    cmd_source_put(&s, CMD_SRC_RC, &rc, 1000u); /* switch off */
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 1000u);
    CHECK(period(&s, 1000u, &out, &armed) == CMD_SRC_GCS);
    rc.arm = 1; /* switch on: a rising edge while armed */
    cmd_source_put(&s, CMD_SRC_RC, &rc, 2000u);
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 2000u);
    CHECK(period(&s, 2000u, &out, &armed) == CMD_SRC_RC && out.throttle == 0.7f && armed);
    CHECK(s.owner == CMD_SRC_RC && s.takeovers == 1);
    /* now the ground station's commands are not flown, nor its disarm */
    gcs.arm = 0;
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 3000u);
    cmd_source_put(&s, CMD_SRC_RC, &rc, 3000u);
    CHECK(period(&s, 3000u, &out, &armed) == CMD_SRC_RC && armed);
}

TEST(a_switch_on_before_the_arming_is_no_takeover)
{
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t rc = armed_cmd(0.7f, 1), gcs = armed_cmd(0.4f, 1), out;
    int armed = 0;
    cmd_source_put(&s, CMD_SRC_RC, &rc, 0u); /* the switch rose while disarmed... */
    cmd_source_lost(&s, CMD_SRC_RC);          /* ... then the receiver said its link is down */
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 0u);
    CHECK(period(&s, 0u, &out, &armed) == CMD_SRC_GCS && armed && s.owner == CMD_SRC_GCS);
    /* the radio back with the switch still on: no new edge, no takeover */
    cmd_source_put(&s, CMD_SRC_RC, &rc, 1000u);
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 1000u);
    CHECK(period(&s, 1000u, &out, &armed) == CMD_SRC_GCS && s.takeovers == 0);
}

TEST(the_gcs_cannot_take_over_a_fresh_radio)
{
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t rc = armed_cmd(0.6f, 1), gcs = armed_cmd(0.4f, 0), out;
    int armed = 0;
    cmd_source_put(&s, CMD_SRC_RC, &rc, 0u);
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 0u);
    period(&s, 0u, &out, &armed);
    CHECK(armed && s.owner == CMD_SRC_RC);
    gcs.arm = 1; /* the ground station's ARM: an edge, but lower priority than a fresh owner */
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 1000u);
    cmd_source_put(&s, CMD_SRC_RC, &rc, 1000u);
    CHECK(period(&s, 1000u, &out, &armed) == CMD_SRC_RC && s.owner == CMD_SRC_RC);
    /* the refused bid is forgotten: the radio going stale later hands nothing over */
    cmd_source_put(&s, CMD_SRC_GCS, &gcs, 200000u);
    CHECK(period(&s, 200000u, &out, &armed) == -1 && out.link_alive == 0 && s.owner == CMD_SRC_RC);
}

TEST(the_gcs_takes_over_a_stale_radio_or_one_in_its_failsafe)
{
    for (int in_fs = 0; in_fs < 2; in_fs++) {
        cmd_select_t s;
        cmd_select_init(&s, TIMEOUTS);
        fc_cmd_t rc = armed_cmd(0.6f, 1), gcs = armed_cmd(0.4f, 0), out;
        int armed = 0;
        cmd_source_put(&s, CMD_SRC_RC, &rc, 0u);
        period(&s, 0u, &out, &armed);
        uint32_t t = 200000u;
        if (in_fs) { /* the receiver flies its own failsafe stages: fresh */
            cmd_source_put(&s, CMD_SRC_RC, &rc, t);
            cmd_source_failsafe(&s, CMD_SRC_RC, 1);
        }
        cmd_source_put(&s, CMD_SRC_GCS, &gcs, t);
        CHECK(period(&s, t, &out, &armed) == (in_fs ? CMD_SRC_RC : -1), "fs %d: still the radio's", in_fs);
        CHECK(armed && out.arm == 1);
        gcs.arm = 1; /* the ground station's ARM */
        cmd_source_put(&s, CMD_SRC_GCS, &gcs, t + 1000u);
        if (in_fs) cmd_source_put(&s, CMD_SRC_RC, &rc, t + 1000u);
        CHECK(period(&s, t + 1000u, &out, &armed) == CMD_SRC_GCS && out.throttle == 0.4f && out.link_alive == 1,
              "fs %d: taken over", in_fs);
        CHECK(s.owner == CMD_SRC_GCS && armed && s.takeovers == 1);
        /* the ground station now owns it: it may disarm */
        gcs.arm = 0;
        cmd_source_put(&s, CMD_SRC_GCS, &gcs, t + 2000u);
        if (in_fs) cmd_source_put(&s, CMD_SRC_RC, &rc, t + 2000u);
        period(&s, t + 2000u, &out, &armed);
        CHECK(!armed, "fs %d: disarmed by the new owner", in_fs);
    }
}

TEST(a_link_armed_vehicle_keeps_its_link_flag)
{
    /* the SITL scenarios: the link owns the vehicle and says link_alive = 0 itself */
    cmd_select_t s;
    cmd_select_init(&s, TIMEOUTS);
    fc_cmd_t link = armed_cmd(0.5f, 1), out;
    int armed = 0;
    cmd_source_put(&s, CMD_SRC_LINK, &link, 0u);
    period(&s, 0u, &out, &armed);
    link.link_alive = 0;
    cmd_source_put(&s, CMD_SRC_LINK, &link, 1000u);
    CHECK(period(&s, 1000u, &out, &armed) == CMD_SRC_LINK && out.link_alive == 0 && armed);
}

int main(void)
{
    RUN(nothing_seen_gives_neutral_not_alive);
    RUN(rc_overrides_gcs_overrides_link);
    RUN(each_source_times_out_on_its_own);
    RUN(lost_flag_makes_a_source_stale_until_it_sends_again);
    RUN(freshness_survives_the_clock_wrap);
    RUN(bad_source_ids_are_ignored);
    RUN(rc_loss_while_armed_is_the_failsafe_not_a_disarm);
    RUN(the_owner_disarms_a_bystander_cannot);
    RUN(the_radio_takes_over_by_its_arm_switch);
    RUN(a_switch_on_before_the_arming_is_no_takeover);
    RUN(the_gcs_cannot_take_over_a_fresh_radio);
    RUN(the_gcs_takes_over_a_stale_radio_or_one_in_its_failsafe);
    RUN(a_link_armed_vehicle_keeps_its_link_flag);
    TEST_MAIN_END();
}
