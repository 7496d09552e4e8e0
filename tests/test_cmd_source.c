/* tests/test_cmd_source.c - the command selector: priority order, each
 * source's own timeout, the lost flag, clock wrap, and the fallback to the
 * failsafe (link_alive = 0) when no source is fresh. */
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

int main(void)
{
    RUN(nothing_seen_gives_neutral_not_alive);
    RUN(rc_overrides_gcs_overrides_link);
    RUN(each_source_times_out_on_its_own);
    RUN(lost_flag_makes_a_source_stale_until_it_sends_again);
    RUN(freshness_survives_the_clock_wrap);
    RUN(bad_source_ids_are_ignored);
    TEST_MAIN_END();
}
