/* hal/host/hal_host.c - hal/include/hal.h on the host (SITL, tests); see hal_host.h.
 * The one file-scope instance is the HAL singleton, as on the target. */
#include "hal/host/hal_host.h"

#include <string.h>

static hal_host_t g_host;

hal_host_t *hal_host(void) { return &g_host; }

void hal_host_reset(void)
{
    memset(&g_host, 0, sizeof g_host);
    g_host.board.name = "host";
    g_host.board.mcu = "host";
    g_host.board.cpu_hz = HAL_HOST_CPU_HZ;
    g_host.board.flags = HAL_BOARD_HAS_FPU;
    g_host.board.n_esc = HAL_ESC_MAX;
    g_host.board.uart_wired = (1u << HAL_UART_RC) | (1u << HAL_UART_MAV);
    g_host.board.rc_sbus = 0;
    g_host.board.mav_baud = 57600u;
    g_host.board.imu_rot[0] = g_host.board.imu_rot[4] = g_host.board.imu_rot[8] = 1;
    g_host.battery_a = __builtin_nanf("");  /* no current sensor unless a test sets one */
}

void hal_host_set_time_us(uint64_t t_us) { g_host.time_us = t_us; }

void hal_host_set_imu(const hal_imu_sample_t *s)
{
    g_host.imu = *s;
    g_host.imu.t_us = hal_time_us(); /* its data-ready time, as an EXTI handler would stamp it */
    g_host.imu_fresh = true;
}

static size_t q_put(hal_host_queue_t *q, const uint8_t *p, size_t n)
{
    size_t room = HAL_HOST_LINK_BYTES - (q->head - q->tail);
    if (n > room) n = room;
    for (size_t i = 0; i < n; i++) q->buf[(q->head + i) % HAL_HOST_LINK_BYTES] = p[i];
    q->head += n;
    return n;
}

static size_t q_get(hal_host_queue_t *q, uint8_t *p, size_t max)
{
    size_t have = q->head - q->tail;
    if (max > have) max = have;
    for (size_t i = 0; i < max; i++) p[i] = q->buf[(q->tail + i) % HAL_HOST_LINK_BYTES];
    q->tail += max;
    return max;
}

size_t hal_host_link_inject(const uint8_t *p, size_t n) { return q_put(&g_host.link_rx, p, n); }

size_t hal_host_link_take(uint8_t *p, size_t max) { return q_get(&g_host.link_tx, p, max); }

bool hal_host_watchdog_expired(void)
{
    return g_host.wdg_started && g_host.time_us - g_host.wdg_last_kick_us > 1000ull * g_host.wdg_timeout_ms;
}

bool hal_host_watchdog_poll(void)
{
    if (!hal_host_watchdog_expired()) return false;
    hal_esc_disarm();
    g_host.wdg_started = false;
    g_host.wdg_resets++;
    return true;
}

/* ---- hal.h ---- */

int hal_init(void)
{
    hal_host_reset();
    return HAL_OK;
}

const hal_board_t *hal_board(void) { return &g_host.board; }

uint32_t hal_time_us(void) { return (uint32_t)g_host.time_us; }

uint32_t hal_cycles(void) { return (uint32_t)(g_host.time_us * (HAL_HOST_CPU_HZ / 1000000u)); }

void hal_spin(uint32_t iterations) { (void)iterations; }

void hal_delay_us(uint32_t us) { g_host.time_us += us; }

int hal_esc_config_flags(hal_esc_protocol_t proto, uint32_t rate_hz, unsigned n, uint32_t flags)
{
    if ((unsigned)proto >= (unsigned)HAL_ESC_PROTOCOL_COUNT || n > HAL_ESC_MAX || rate_hz == 0) return HAL_ERR_ARG;
    if ((flags & ~HAL_ESC_F_BIDIR) || ((flags & HAL_ESC_F_BIDIR) && proto < HAL_ESC_DSHOT150)) return HAL_ERR_ARG;
    g_host.esc_proto = proto;
    g_host.esc_rate_hz = rate_hz;
    g_host.esc_n = n;
    g_host.esc_flags = flags;
    memset(g_host.dshot_reply_fresh, 0, sizeof g_host.dshot_reply_fresh);
    hal_esc_disarm();
    return HAL_OK;
}

int hal_esc_config(hal_esc_protocol_t proto, uint32_t rate_hz, unsigned n)
{
    return hal_esc_config_flags(proto, rate_hz, n, 0);
}

void hal_host_set_dshot_reply(unsigned i, const hal_dshot_edges_t *e)
{
    if (i >= HAL_ESC_MAX || !e) return;
    g_host.dshot_reply[i] = *e;
    g_host.dshot_reply_fresh[i] = true;
}

int hal_esc_read_dshot_edges(unsigned i, hal_dshot_edges_t *e)
{
    if (!e || i >= g_host.esc_n || g_host.esc_proto < HAL_ESC_DSHOT150) return HAL_ERR_ARG;
    if (!(g_host.esc_flags & HAL_ESC_F_BIDIR)) return HAL_ERR_UNSUPPORTED;
    if (!g_host.dshot_reply_fresh[i]) return HAL_ERR_NODATA;
    *e = g_host.dshot_reply[i];
    g_host.dshot_reply_fresh[i] = false;
    return HAL_OK;
}

int hal_esc_write_pulse_ns(const uint32_t *pulse_ns, unsigned n)
{
    if (!pulse_ns || n > g_host.esc_n || g_host.esc_proto >= HAL_ESC_DSHOT150) return HAL_ERR_ARG;
    memcpy(g_host.esc_pulse_ns, pulse_ns, n * sizeof *pulse_ns);
    g_host.esc_writes++;
    g_host.esc_disarmed = false;
    return HAL_OK;
}

int hal_esc_write_dshot(const uint16_t *frame, unsigned n)
{
    if (!frame || n > g_host.esc_n || g_host.esc_proto < HAL_ESC_DSHOT150) return HAL_ERR_ARG;
    memcpy(g_host.esc_dshot, frame, n * sizeof *frame);
    g_host.esc_writes++;
    g_host.esc_disarmed = false;
    return HAL_OK;
}

void hal_esc_disarm(void)
{
    /* analog protocols: their minimum pulse; DShot: frame 0 (disarmed command) */
    static const uint32_t kMinNs[] = {1000000u, 125000u, 41667u, 5000u};
    for (unsigned i = 0; i < HAL_ESC_MAX; i++) {
        g_host.esc_pulse_ns[i] = g_host.esc_proto < HAL_ESC_DSHOT150 ? kMinNs[g_host.esc_proto] : 0u;
        g_host.esc_dshot[i] = 0;
    }
    g_host.esc_disarmed = true;
}

int hal_imu_read(hal_imu_sample_t *s)
{
    if (!s) return HAL_ERR_ARG;
    if (g_host.imu_error) return g_host.imu_error;
    if (!g_host.imu_fresh) return HAL_ERR_NODATA;
    *s = g_host.imu;
    g_host.imu_fresh = false;
    return HAL_OK;
}

float hal_battery_v(void) { return g_host.battery_v; }

float hal_battery_a(void) { return g_host.battery_a; }

size_t hal_link_write(const uint8_t *buf, size_t n) { return buf ? q_put(&g_host.link_tx, buf, n) : 0; }

size_t hal_link_read(uint8_t *buf, size_t max) { return buf ? q_get(&g_host.link_rx, buf, max) : 0; }

size_t hal_link_write_polled(const uint8_t *buf, size_t n) { return hal_link_write(buf, n); }

/* ---- the extra UARTs ---- */

int hal_uart_config(unsigned port, uint32_t baud, uint32_t flags)
{
    if (port >= HAL_UART_PORTS || baud == 0 || (flags & ~(HAL_UART_F_8E2 | HAL_UART_F_INVERTED))) return HAL_ERR_ARG;
    g_host.uart[port].baud = baud;
    g_host.uart[port].flags = flags;
    return HAL_OK;
}

uint32_t hal_uart_byte_ns(unsigned port)
{
    if (port >= HAL_UART_PORTS || !g_host.uart[port].baud) return 0;
    const hal_host_uart_t *u = &g_host.uart[port];
    const uint64_t bits = (u->flags & HAL_UART_F_8E2) ? 12u : 10u;
    return (uint32_t)(bits * 1000000000u / u->baud);
}

size_t hal_host_uart_inject(unsigned port, const uint8_t *p, size_t n, uint32_t t_us_first, uint32_t us_per_byte)
{
    if (port >= HAL_UART_PORTS || !p) return 0;
    hal_host_uart_t *u = &g_host.uart[port];
    size_t room = HAL_HOST_UART_BYTES - (u->rx_head - u->rx_tail);
    if (n > room) {
        u->rx_dropped += (uint32_t)(n - room);
        n = room;
    }
    for (size_t i = 0; i < n; i++) {
        size_t k = (u->rx_head + i) % HAL_HOST_UART_BYTES;
        u->rx[k] = p[i];
        u->rx_t_us[k] = t_us_first + (uint32_t)i * us_per_byte;
    }
    u->rx_head += n;
    return n;
}

size_t hal_uart_rx(unsigned port, uint8_t *buf, size_t max, uint32_t *t_us)
{
    if (port >= HAL_UART_PORTS || !buf || !t_us || !g_host.uart[port].baud) return 0;
    hal_host_uart_t *u = &g_host.uart[port];
    const uint32_t now = (uint32_t)g_host.time_us;
    /* back to back: within a byte time and 2 us of the one before */
    const uint32_t gap_us = (hal_uart_byte_ns(port) + 999u) / 1000u + 2u;
    size_t n = 0;
    uint32_t prev = 0;
    while (n < max && u->rx_tail < u->rx_head) {
        const size_t k = u->rx_tail % HAL_HOST_UART_BYTES;
        const uint32_t t = u->rx_t_us[k];
        if ((int32_t)(t - now) > 0) break;        /* not complete yet */
        if (n > 0 && t - prev > gap_us) break;    /* a pause: the next run */
        if (n == 0) *t_us = t;
        buf[n++] = u->rx[k];
        prev = t;
        u->rx_tail++;
    }
    return n;
}

size_t hal_uart_tx(unsigned port, const uint8_t *buf, size_t n)
{
    if (port >= HAL_UART_PORTS || !buf || !g_host.uart[port].baud) return 0;
    return q_put(&g_host.uart[port].tx, buf, n);
}

size_t hal_host_uart_take(unsigned port, uint8_t *p, size_t max)
{
    if (port >= HAL_UART_PORTS || !p) return 0;
    return q_get(&g_host.uart[port].tx, p, max);
}

int hal_param_load(void *buf, size_t len, size_t *len_out)
{
    if (!g_host.param_valid) return HAL_ERR_NODATA;
    if (!buf || len < g_host.param_len) return HAL_ERR_ARG;
    memcpy(buf, g_host.param, g_host.param_len);
    if (len_out) *len_out = g_host.param_len;
    return HAL_OK;
}

int hal_param_save(const void *buf, size_t len)
{
    if ((!buf && len) || len > HAL_PARAM_MAX_BYTES) return HAL_ERR_ARG;
    if (len) memcpy(g_host.param, buf, len);
    g_host.param_len = len;
    g_host.param_valid = true;
    return HAL_OK;
}

void hal_watchdog_start(uint32_t timeout_ms)
{
    g_host.wdg_started = true;
    g_host.wdg_timeout_ms = timeout_ms;
    g_host.wdg_last_kick_us = g_host.time_us;
}

void hal_watchdog_kick(void)
{
    g_host.wdg_last_kick_us = g_host.time_us;
    g_host.wdg_kicks++;
}

void hal_led_set(unsigned led, bool on)
{
    if (led < 4) g_host.led[led] = on;
}

void hal_idle(void) {}

uint32_t hal_last_fault_pc(void) { return 0; }

int hal_fault_test(void) { return HAL_ERR_UNSUPPORTED; }

void hal_ram_usage(uint32_t *static_bytes, uint32_t *stack_peak_bytes)
{
    if (static_bytes) *static_bytes = 0;
    if (stack_peak_bytes) *stack_peak_bytes = 0;
}
