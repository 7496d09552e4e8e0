/* tests/test_hal_host_uart.c - the extra UARTs of the HAL (hal/include/hal.h
 * hal_uart_*) on the host: byte times from the line settings (10 bits a byte
 * 8N1, 12 bits 8E2: CRSF 420 kbaud 23.81 us, SBUS 100 kbaud 120 us), bytes
 * handed out only once complete by the clock, a pause ending a run, the
 * transmit queue, bad arguments; and a CRSF frame (built bit by bit here from
 * the protocol notes' layout) going HAL -> loop_rx_rc -> the attached
 * receiver, which counts it as a valid channel frame. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "firmware/loop.h"
#include "hal/host/hal_host.h"
#include "tests/harness.h"
#include "tests/lib/load_airframe.h"

TEST(byte_times_from_the_line_settings)
{
    hal_init();
    CHECK(hal_uart_byte_ns(HAL_UART_RC) == 0, "not open");
    CHECK(hal_uart_config(HAL_UART_RC, 420000u, 0) == HAL_OK);
    CHECK(hal_uart_byte_ns(HAL_UART_RC) == 23809u, "%u", hal_uart_byte_ns(HAL_UART_RC)); /* 10 / 420000 s */
    CHECK(hal_uart_config(HAL_UART_RC, 100000u, HAL_UART_F_8E2 | HAL_UART_F_INVERTED) == HAL_OK);
    CHECK(hal_uart_byte_ns(HAL_UART_RC) == 120000u);
    CHECK(hal_uart_config(HAL_UART_PORTS, 115200u, 0) == HAL_ERR_ARG);
    CHECK(hal_uart_config(HAL_UART_MAV, 0, 0) == HAL_ERR_ARG);
    CHECK(hal_uart_config(HAL_UART_MAV, 115200u, 0x80u) == HAL_ERR_ARG);
}

TEST(bytes_arrive_by_the_clock_and_a_pause_ends_a_run)
{
    hal_init();
    CHECK(hal_uart_config(HAL_UART_RC, 420000u, 0) == HAL_OK);
    const uint8_t a[4] = {1, 2, 3, 4}, b[2] = {5, 6};
    CHECK(hal_host_uart_inject(HAL_UART_RC, a, 4, 1000u, 24u) == 4);
    CHECK(hal_host_uart_inject(HAL_UART_RC, b, 2, 2000u, 24u) == 2); /* 1 ms later */
    uint8_t buf[16];
    uint32_t t = 0;
    hal_host_set_time_us(999u);
    CHECK(hal_uart_rx(HAL_UART_RC, buf, sizeof buf, &t) == 0, "nothing complete yet");
    hal_host_set_time_us(1050u);
    CHECK(hal_uart_rx(HAL_UART_RC, buf, sizeof buf, &t) == 3 && t == 1000u, "three complete by 1050 us");
    CHECK(buf[0] == 1 && buf[2] == 3);
    hal_host_set_time_us(5000u);
    size_t n = hal_uart_rx(HAL_UART_RC, buf, sizeof buf, &t);
    CHECK(n == 1 && buf[0] == 4 && t == 1072u, "the rest of the run: n %zu t %u", n, t);
    n = hal_uart_rx(HAL_UART_RC, buf, sizeof buf, &t);
    CHECK(n == 2 && buf[0] == 5 && t == 2000u, "after the pause, a new run: n %zu t %u", n, t);
    CHECK(hal_uart_rx(HAL_UART_RC, buf, sizeof buf, &t) == 0);
    CHECK(hal_uart_rx(HAL_UART_MAV, buf, sizeof buf, &t) == 0, "a port not open gives nothing");
    CHECK(hal_uart_rx(HAL_UART_RC, buf, sizeof buf, NULL) == 0);
}

TEST(transmit_queue)
{
    hal_init();
    const uint8_t m[3] = {0xFD, 0x09, 0x00};
    CHECK(hal_uart_tx(HAL_UART_MAV, m, 3) == 0, "not open");
    CHECK(hal_uart_config(HAL_UART_MAV, 115200u, 0) == HAL_OK);
    CHECK(hal_uart_tx(HAL_UART_MAV, m, 3) == 3);
    uint8_t got[8];
    CHECK(hal_host_uart_take(HAL_UART_MAV, got, sizeof got) == 3 && memcmp(got, m, 3) == 0);
    CHECK(hal_host_uart_take(HAL_UART_RC, got, sizeof got) == 0);
}

static uint8_t crc8_d5(const uint8_t *p, size_t n)
{
    uint8_t c = 0;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = (uint8_t)((c & 0x80u) ? (unsigned)(c << 1) ^ 0xD5u : (unsigned)(c << 1));
    }
    return c;
}

TEST(a_crsf_frame_through_the_hal_into_the_loop_body)
{
    hal_init();
    CHECK(hal_uart_config(HAL_UART_RC, 420000u, 0) == HAL_OK);
    /* RC_CHANNELS_PACKED: all channels 1500 us = 992, throttle and AUX1 1000 us */
    uint8_t f[26];
    memset(f, 0, sizeof f);
    f[0] = 0xC8;
    f[1] = 24;
    f[2] = 0x16;
    for (int i = 0; i < 16; i++) {
        long us = (i == 2 || i == 4) ? 1000 : 1500;
        long v = lround(172.0 + (double)(us - 988) * 1639.0 / 1024.0);
        for (int k = 0; k < 11; k++)
            if ((v >> k) & 1) f[3 + (i * 11 + k) / 8] |= (uint8_t)(1u << ((i * 11 + k) % 8));
    }
    f[25] = crc8_d5(f + 2, 23);
    CHECK(hal_host_uart_inject(HAL_UART_RC, f, sizeof f, 10000u, 24u) == sizeof f);

    airframe_t af = test_load_airframe("firmware/airframes/quad_x.af");
    loop_t *lp = malloc(sizeof *lp);
    static rc_rx_t rx;
    CHECK(lp && loop_init(lp, &af, 0.001f, NULL) == 0);
    if (!lp) return;
    CHECK(rc_rx_init(&rx, RC_PROTO_CRSF, NULL, 0.001f) == 0);
    loop_attach_rc(lp, &rx, NULL);
    hal_host_set_time_us(11000u);
    uint8_t buf[64];
    uint32_t t;
    size_t n;
    const uint32_t us_per_byte = (hal_uart_byte_ns(HAL_UART_RC) + 500u) / 1000u;
    while ((n = hal_uart_rx(HAL_UART_RC, buf, sizeof buf, &t)) > 0) loop_rx_rc(lp, buf, n, t, us_per_byte);
    CHECK(rc_rx_counters(&rx)->channel_frames == 1 && rc_rx_counters(&rx)->crc_errors == 0, "frames %u",
          rc_rx_counters(&rx)->channel_frames);
    CHECK(rx.frame.us[0] == 1500 && rx.frame.us[2] == 1000, "ch1 %u ch3 %u", rx.frame.us[0], rx.frame.us[2]);
    CHECK(rx.frame.t_us == 10000u + 25u * 24u, "the last byte's arrival: %u", rx.frame.t_us);
    CHECK(lp->cnt.rc_bytes == sizeof f);
    free(lp);
}

int main(void)
{
    RUN(byte_times_from_the_line_settings);
    RUN(bytes_arrive_by_the_clock_and_a_pause_ends_a_run);
    RUN(transmit_queue);
    RUN(a_crsf_frame_through_the_hal_into_the_loop_body);
    TEST_MAIN_END();
}
