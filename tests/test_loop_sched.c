/* tests/test_loop_sched.c - the board loop's scheduling (firmware/loop_sched.h)
 * on the host HAL's clock: a board main() written here as the target's runs
 * it (poll the IMU, loop_sched_begin, the loop body, loop_sched_end, kick),
 * with the period's cost played by hal_delay_us. Truth: the schedule the test
 * itself laid out (which periods were made slow, when samples came). */
#include <stdlib.h>
#include <string.h>
#include "firmware/loop.h"
#include "firmware/loop_sched.h"
#include "hal/host/hal_host.h"
#include "tests/harness.h"
#include "tests/lib/load_airframe.h"

typedef struct {
    loop_t *lp;
    loop_sched_t sch;
    fc_output_t out;
    uint32_t begun;               /* periods begun (RUN verdicts) */
    uint32_t begun_at[64];        /* hal time of the last begins, a ring */
    int sticky;                   /* the IMU answers every read with its newest sample
                                   * (registers read without a data-ready flag) */
} board_t;

/* The IMU makes a sample at time t (its data-ready); if the clock is past t
 * already (the loop was busy), it waits in the sensor, stamped t. */
static void imu_sample(uint64_t t_us, int k)
{
    if (t_us > hal_host()->time_us) hal_host_set_time_us(t_us);
    hal_imu_sample_t s;
    memset(&s, 0, sizeof s);
    s.gyro_rad_s[0] = 0.001f * (float)(k % 13);
    s.gyro_rad_s[1] = -0.002f * (float)(k % 7);
    s.accel_m_s2[2] = 9.80665f + 0.001f * (float)(k % 5);
    hal_host_set_imu(&s);
    hal_host()->imu.t_us = (uint32_t)t_us;
}

/* One pass of the board's main loop at the current time; work_us: what the
 * period costs if one runs. Returns 1 if a period ran. */
static int board_poll(board_t *b, uint32_t work_us)
{
    hal_imu_sample_t s;
    if (b->sticky && hal_host()->imu.t_us) hal_host()->imu_fresh = true;
    int rc = hal_imu_read(&s);
    if (loop_sched_begin(&b->sch, rc == HAL_OK, s.t_us, hal_time_us()) != LOOP_SCHED_RUN) return 0;
    b->begun_at[b->begun % 64u] = hal_time_us();
    b->begun++;
    loop_sample_t smp;
    memset(&smp, 0, sizeof smp);
    smp.t_us = s.t_us;
    memcpy(smp.gyro_rad_s, s.gyro_rad_s, sizeof smp.gyro_rad_s);
    memcpy(smp.accel_m_s2, s.accel_m_s2, sizeof smp.accel_m_s2);
    smp.vbat_v = 16.0f;
    smp.ibat_a = (float)NAN;
    loop_step(b->lp, &smp, &b->out);
    hal_delay_us(work_us);
    if (loop_sched_end(&b->sch, hal_time_us())) hal_watchdog_kick();
    return 1;
}

static board_t *board_new(void)
{
    static airframe_t af;
    af = test_load_airframe("firmware/airframes/quad_x.af");
    board_t *b = calloc(1, sizeof *b);
    if (!b) return NULL;
    b->lp = malloc(sizeof *b->lp);
    if (!b->lp || loop_init(b->lp, &af, 0.001f, NULL)) {
        free(b->lp);
        free(b);
        return NULL;
    }
    hal_init();
    hal_esc_config(HAL_ESC_DSHOT600, 1000, 4);
    loop_sched_init(&b->sch, 1000);
    hal_watchdog_start(50);
    return b;
}

static void board_free(board_t *b)
{
    if (b) free(b->lp);
    free(b);
}

TEST(overruns_are_counted_and_the_worst_period_reported)
{
    board_t *b = board_new();
    CHECK(b != NULL);
    if (!b) return;
    /* 1 kHz samples; the main loop polls every 50 us between them. Every 100th
     * period costs 1.6 ms (background work landed in it), the rest 300 us. */
    const int N = 2000;
    int slow = 0;
    for (int k = 0; k < N; k++) {
        uint64_t t = 1000ull * (uint64_t)k;
        imu_sample(t, k); /* after a slow period: read late */
        for (int p = 0; p < 20 && hal_host()->time_us < t + 1000; p++) {
            uint32_t cost = (k % 100 == 50) ? 1600u : 300u;
            if (board_poll(b, cost) && cost > 1000u) slow++;
            if (hal_host()->time_us < t + 1000) hal_delay_us(50);
        }
        CHECK(!hal_host_watchdog_poll(), "no reset at k %d", k);
    }
    CHECK(slow == N / 100, "slow periods %d", slow);
    CHECK(b->sch.overruns == (uint32_t)slow, "overruns %u vs %d", b->sch.overruns, slow);
    CHECK(b->sch.worst_us == 1600u, "worst %u", b->sch.worst_us);
    CHECK(b->sch.periods == b->begun && b->lp->cnt.periods == b->begun);
    /* each slow period pushes the next sample late (read 600 us after its time): late, not missed */
    CHECK(b->sch.late == (uint32_t)slow, "late %u", b->sch.late);
    CHECK(b->sch.missed == 0u, "missed %u", b->sch.missed);
    CHECK(hal_host()->wdg_resets == 0u && hal_host()->wdg_kicks == b->sch.periods);
    board_free(b);
}

TEST(a_sample_lost_under_a_long_period_is_counted_missed)
{
    board_t *b = board_new();
    CHECK(b != NULL);
    if (!b) return;
    for (int k = 0; k < 10; k++) {
        imu_sample(1000ull * (uint64_t)k, k);
        board_poll(b, k == 5 ? 2300u : 200u); /* period 5 ends at 7.3 ms: samples 6 and 7 overwritten */
        if (k == 5) k = 7;
    }
    CHECK(b->sch.missed == 2u, "missed %u", b->sch.missed);
    CHECK(b->sch.overruns == 1u, "overruns %u", b->sch.overruns);
    board_free(b);
}

TEST(a_late_imu_sample_never_runs_two_periods_at_once)
{
    board_t *b = board_new();
    CHECK(b != NULL);
    if (!b) return;
    /* samples at k ms, but sample 20 comes 800 us late and sample 40 3.5 ms
     * late (sensor hiccup: 41-43 never come). The main loop polls every 25 us
     * and the IMU answers every read with its newest sample: only the
     * data-ready stamps tell a new sample from an old one. */
    b->sticky = 1;
    uint64_t next = 0;
    int k = 0;
    uint32_t runs_since_sample = 0, worst_runs = 0;
    for (uint64_t t = 0; t < 80000; t += 25) {
        hal_host_set_time_us(t);
        if (t >= next) {
            if (runs_since_sample > worst_runs) worst_runs = runs_since_sample;
            runs_since_sample = 0;
            imu_sample(t, k);
            k++;
            next = 1000ull * (uint64_t)k + (k == 20 ? 800u : 0u) + (k == 40 ? 3500u : 0u);
            if (k == 41) k = 44, next = 44000u;
        }
        runs_since_sample += (uint32_t)board_poll(b, 150u);
        hal_host_set_time_us(t); /* the poll cadence is the test's, not the work's */
    }
    CHECK(worst_runs == 1u, "a sample ran %u periods", worst_runs);
    CHECK(b->begun == (uint32_t)(k - 3), "periods %u, samples %d", b->begun, k - 3);
    /* and the periods around the late ones are one sample apart, never back to back */
    CHECK(b->sch.missed == 3u, "missed %u", b->sch.missed);
    CHECK(b->sch.overruns == 0u);
    board_free(b);
}

TEST(the_watchdog_fires_on_a_hung_period_into_disarmed_outputs)
{
    board_t *b = board_new();
    CHECK(b != NULL);
    if (!b) return;
    /* spin the motors as a flying board would (outputs written each period) */
    uint16_t frames[4] = {0x1234, 0x2345, 0x3456, 0x4567};
    for (int k = 0; k < 200; k++) {
        imu_sample(1000ull * (uint64_t)k, k);
        board_poll(b, 300u);
        hal_esc_write_dshot(frames, 4);
        CHECK(!hal_host_watchdog_poll());
    }
    CHECK(!hal_host()->esc_disarmed && hal_host()->esc_dshot[0] == 0x1234);
    /* period 200 hangs: it begins and never ends; time runs on, samples keep coming */
    hal_imu_sample_t s;
    imu_sample(200000u, 200);
    CHECK(hal_imu_read(&s) == HAL_OK);
    CHECK(loop_sched_begin(&b->sch, 1, s.t_us, hal_time_us()) == LOOP_SCHED_RUN);
    int fired_at_ms = -1;
    for (int ms = 1; ms <= 100 && fired_at_ms < 0; ms++) {
        imu_sample(200000u + 1000u * (uint32_t)ms, 200 + ms);
        /* the hung loop polls nothing; a second begin meanwhile would be refused */
        CHECK(loop_sched_begin(&b->sch, 1, 200000u + 1000u * (uint32_t)ms, hal_time_us()) == LOOP_SCHED_IDLE);
        if (hal_host_watchdog_poll()) fired_at_ms = ms;
    }
    CHECK(fired_at_ms >= 50 && fired_at_ms <= 51, "fired %d ms into the hang (timeout 50 ms)", fired_at_ms);
    CHECK(hal_host()->wdg_resets == 1u);
    CHECK(hal_host()->esc_disarmed && hal_host()->esc_dshot[0] == 0 && hal_host()->esc_dshot[3] == 0, "outputs disarmed");
    board_free(b);
}

TEST(an_imu_that_stops_lets_the_watchdog_fire_too)
{
    board_t *b = board_new();
    CHECK(b != NULL);
    if (!b) return;
    for (int k = 0; k < 100; k++) {
        imu_sample(1000ull * (uint64_t)k, k);
        board_poll(b, 300u);
    }
    /* no more samples: the loop keeps polling, no period completes, no kick */
    int fired = 0;
    for (uint64_t t = 100000; t < 200000 && !fired; t += 100) {
        hal_host_set_time_us(t);
        CHECK(board_poll(b, 300u) == 0);
        fired = hal_host_watchdog_poll();
    }
    CHECK(fired, "a loop without samples is a hung loop");
    board_free(b);
}

TEST(the_counters_survive_the_clock_wrap)
{
    loop_sched_t s;
    loop_sched_init(&s, 125); /* 8 kHz */
    uint32_t t = 0xFFFFFF00u;
    for (int k = 0; k < 10; k++, t += 125u) {
        CHECK(loop_sched_begin(&s, 1, t, t + 5u) == LOOP_SCHED_RUN);
        CHECK(loop_sched_end(&s, t + 85u) == 1);
    }
    CHECK(s.periods == 10u && s.overruns == 0u && s.missed == 0u && s.late == 0u);
    CHECK(s.worst_us == 80u && s.latency_worst_us == 5u);
    CHECK(loop_sched_begin(&s, 1, t - 250u, t) == LOOP_SCHED_IDLE, "an older sample does not run");
    CHECK(loop_sched_end(&s, t) == 0, "no kick without a period");
}

int main(void)
{
    RUN(overruns_are_counted_and_the_worst_period_reported);
    RUN(a_sample_lost_under_a_long_period_is_counted_missed);
    RUN(a_late_imu_sample_never_runs_two_periods_at_once);
    RUN(the_watchdog_fires_on_a_hung_period_into_disarmed_outputs);
    RUN(an_imu_that_stops_lets_the_watchdog_fire_too);
    RUN(the_counters_survive_the_clock_wrap);
    TEST_MAIN_END();
}
