/* tests/test_hal_host.c - the host HAL (hal/host/hal_host.c): the seam SITL drives.
 *
 * Checks the contract of hal/include/hal.h as the host keeps it: time only
 * moves when the caller (or hal_delay_us) moves it; a sample is read once;
 * ESC writes beyond the configured outputs are refused and disarm puts the
 * protocol's minimum pulse (PWM 1000 us, OneShot125 125 us); link bytes pass
 * in order both ways; the watchdog expires on simulation time. */
#include <math.h>

#include "hal/host/hal_host.h"
#include "tests/harness.h"

TEST(time_is_the_callers)
{
    CHECK(hal_init() == HAL_OK, "init");
    CHECK(hal_time_us() == 0, "starts at 0");
    hal_host_set_time_us(1234567);
    CHECK(hal_time_us() == 1234567 && hal_time_us() == 1234567, "stays put");
    hal_delay_us(33);
    CHECK(hal_time_us() == 1234600, "delay advances it");
    CHECK(hal_cycles() == 1234600u * 168u, "cycles at the nominal 168 MHz");
    CHECK(strcmp(hal_board()->name, "host") == 0 && hal_board()->n_esc == HAL_ESC_MAX, "board");
}

TEST(imu_sample_read_once)
{
    hal_init();
    hal_imu_sample_t s, r;
    CHECK(hal_imu_read(&r) == HAL_ERR_NODATA, "nothing yet");
    memset(&s, 0, sizeof s);
    s.gyro_rad_s[1] = 0.5f;
    s.accel_m_s2[2] = 9.80665f;
    hal_host_set_time_us(500);
    hal_host_set_imu(&s);
    CHECK(hal_imu_read(&r) == HAL_OK && r.gyro_rad_s[1] == 0.5f && r.t_us == 500, "sample");
    CHECK(hal_imu_read(&r) == HAL_ERR_NODATA, "once");
    hal_host()->imu_error = HAL_ERR_NODEV;
    CHECK(hal_imu_read(&r) == HAL_ERR_NODEV, "injected error");
}

/* the host board has no current sensor until the caller gives it one */
TEST(battery_current_nan_until_set)
{
    hal_init();
    CHECK(isnan(hal_battery_a()), "no sensor: NaN, not 0 A");
    hal_host()->battery_a = 12.5f;
    CHECK(hal_battery_a() == 12.5f && hal_battery_a() == 12.5f, "what the caller put");
    hal_init();
    CHECK(isnan(hal_battery_a()), "reset: NaN again");
}

TEST(esc_outputs)
{
    hal_init();
    uint32_t p[4] = {1500000, 1600000, 1700000, 1800000};
    CHECK(hal_esc_write_pulse_ns(p, 4) == HAL_ERR_ARG, "before config");
    CHECK(hal_esc_config(HAL_ESC_PWM, 400, 4) == HAL_OK, "config");
    CHECK(hal_host()->esc_pulse_ns[3] == 1000000u && hal_host()->esc_disarmed, "configured disarmed");
    CHECK(hal_esc_write_pulse_ns(p, 4) == HAL_OK && hal_host()->esc_pulse_ns[2] == 1700000u, "write");
    CHECK(hal_esc_write_pulse_ns(p, 5) == HAL_ERR_ARG, "beyond the configured 4");
    uint16_t d[1] = {0x1234};
    CHECK(hal_esc_write_dshot(d, 1) == HAL_ERR_ARG, "DShot frame while in PWM");
    hal_esc_disarm();
    CHECK(hal_host()->esc_pulse_ns[0] == 1000000u && hal_host()->esc_disarmed, "disarm");
    CHECK(hal_esc_config(HAL_ESC_ONESHOT125, 2000, 4) == HAL_OK && hal_host()->esc_pulse_ns[0] == 125000u,
          "OneShot125 disarmed at 125 us");
    CHECK(hal_esc_config(HAL_ESC_DSHOT600, 8000, 4) == HAL_OK && hal_esc_write_dshot(d, 1) == HAL_OK &&
          hal_host()->esc_dshot[0] == 0x1234, "DShot frames recorded");
    hal_dshot_edges_t e = {{1, 2, 3}, 3, 112, 7}, got;
    CHECK(hal_esc_read_dshot_edges(0, &got) == HAL_ERR_UNSUPPORTED, "no replies from plain DShot");
    CHECK(hal_esc_config_flags(HAL_ESC_PWM, 400, 4, HAL_ESC_F_BIDIR) == HAL_ERR_ARG, "bidirectional PWM refused");
    CHECK(hal_esc_config_flags(HAL_ESC_DSHOT600, 8000, 4, 0x80) == HAL_ERR_ARG, "unknown flag refused");
    CHECK(hal_esc_config_flags(HAL_ESC_DSHOT600, 8000, 4, HAL_ESC_F_BIDIR) == HAL_OK, "bidirectional DShot");
    CHECK(hal_esc_read_dshot_edges(1, &got) == HAL_ERR_NODATA, "nothing answered yet");
    hal_host_set_dshot_reply(1, &e);
    CHECK(hal_esc_read_dshot_edges(1, &got) == HAL_OK && got.n_edges == 3 && got.edge_ticks[2] == 3 &&
          got.bit_ticks == 112 && got.seq == 7, "the injected reply, once");
    CHECK(hal_esc_read_dshot_edges(1, &got) == HAL_ERR_NODATA && hal_esc_read_dshot_edges(4, &got) == HAL_ERR_ARG,
          "then no data; output 4 not configured");
}

TEST(link_bytes_in_order)
{
    hal_init();
    uint8_t in[100], out[200];
    for (int i = 0; i < 100; i++) in[i] = (uint8_t)i;
    CHECK(hal_host_link_inject(in, 100) == 100, "inject");
    CHECK(hal_link_read(out, 60) == 60 && hal_link_read(out + 60, 60) == 40 && memcmp(in, out, 100) == 0, "read");
    CHECK(hal_link_write(in, 100) == 100 && hal_host_link_take(out, sizeof out) == 100 && memcmp(in, out, 100) == 0,
          "write");
    static uint8_t big[HAL_HOST_LINK_BYTES + 10];
    CHECK(hal_link_write(big, sizeof big) == HAL_HOST_LINK_BYTES, "a full queue takes what fits");
}

TEST(params_and_watchdog)
{
    hal_init();
    uint8_t b[8] = {1, 2, 3, 4, 5, 6, 7, 8}, r[8];
    size_t n = 0;
    CHECK(hal_param_load(r, sizeof r, &n) == HAL_ERR_NODATA, "empty");
    CHECK(hal_param_save(b, 8) == HAL_OK && hal_param_load(r, sizeof r, &n) == HAL_OK && n == 8 &&
          memcmp(b, r, 8) == 0, "round trip");
    CHECK(hal_param_save(b, HAL_PARAM_MAX_BYTES + 1) == HAL_ERR_ARG, "too big");
    hal_watchdog_start(100);
    hal_host_set_time_us(100000);
    CHECK(!hal_host_watchdog_expired(), "not yet at 100 ms");
    hal_host_set_time_us(100001);
    CHECK(hal_host_watchdog_expired(), "expired after 100 ms without a kick");
    hal_watchdog_kick();
    CHECK(!hal_host_watchdog_expired(), "kicked");
}

int main(void)
{
    RUN(time_is_the_callers);
    RUN(imu_sample_read_once);
    RUN(battery_current_nan_until_set);
    RUN(esc_outputs);
    RUN(link_bytes_in_order);
    RUN(params_and_watchdog);
    TEST_MAIN_END();
}
