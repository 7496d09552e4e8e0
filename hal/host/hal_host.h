/* hal/host/hal_host.h - the host HAL's controls: the caller (SITL, tests) plays the world.
 *
 * hal/host/hal_host.c implements hal/include/hal.h on a PC. Time is a
 * simulation clock the caller sets (or hal_delay_us advances); the IMU sample
 * and battery voltage and current are what the caller last put; ESC writes, LED and
 * watchdog kicks are recorded for the caller to read; the link is two byte
 * queues, as are the extra UARTs (RC, MAVLink; received bytes with their
 * arrival times); the parameter store is a RAM blob. One instance (the HAL is a
 * singleton), reached through hal_host(). */
#ifndef HAL_HOST_HAL_HOST_H
#define HAL_HOST_HAL_HOST_H

#include "hal/include/hal.h"

#define HAL_HOST_LINK_BYTES 8192u   /* per direction */
#define HAL_HOST_CPU_HZ 168000000u  /* hal_cycles() pretends to be a 168 MHz core */

typedef struct {
    uint8_t buf[HAL_HOST_LINK_BYTES];
    size_t head, tail;              /* bytes in [tail, head) modulo the size; head - tail <= size */
} hal_host_queue_t;

#define HAL_HOST_UART_BYTES 2048u   /* per extra UART and direction */

/* an extra UART: bytes to the firmware with their arrival times, bytes from it */
typedef struct {
    uint32_t baud, flags;           /* hal_uart_config's; baud 0: not open */
    uint8_t rx[HAL_HOST_UART_BYTES];
    uint32_t rx_t_us[HAL_HOST_UART_BYTES];
    size_t rx_head, rx_tail;        /* as hal_host_queue_t */
    hal_host_queue_t tx;
    uint32_t rx_dropped;            /* injected bytes that found the queue full */
} hal_host_uart_t;

typedef struct {
    uint64_t time_us;               /* the simulation clock */
    hal_board_t board;

    hal_imu_sample_t imu;
    bool imu_fresh;                 /* set by the caller, cleared by hal_imu_read */
    int imu_error;                  /* returned by hal_imu_read when nonzero */
    float battery_v;
    float battery_a;                /* NaN after hal_host_reset: set it to give the board a current sensor */

    hal_esc_protocol_t esc_proto;
    uint32_t esc_rate_hz;
    uint32_t esc_flags;             /* HAL_ESC_F_* */
    unsigned esc_n;                 /* configured outputs, 0 = not configured */
    uint32_t esc_pulse_ns[HAL_ESC_MAX];
    uint16_t esc_dshot[HAL_ESC_MAX];
    uint32_t esc_writes;
    bool esc_disarmed;              /* last action was hal_esc_disarm */
    hal_dshot_edges_t dshot_reply[HAL_ESC_MAX]; /* bidirectional DShot: what the caller's ESCs answered */
    bool dshot_reply_fresh[HAL_ESC_MAX];

    hal_host_queue_t link_rx;       /* to the firmware */
    hal_host_queue_t link_tx;       /* from the firmware */
    hal_host_uart_t uart[HAL_UART_PORTS]; /* the RC and MAVLink ports */

    uint8_t param[HAL_PARAM_MAX_BYTES];
    size_t param_len;
    bool param_valid;

    bool wdg_started;
    uint32_t wdg_timeout_ms;
    uint64_t wdg_last_kick_us;
    uint32_t wdg_kicks;
    uint32_t wdg_resets;            /* resets hal_host_watchdog_poll played out */

    bool led[4];
} hal_host_t;

hal_host_t *hal_host(void);                              /* the instance */
void hal_host_reset(void);                               /* back to power-on: time 0, nothing configured */
void hal_host_set_time_us(uint64_t t_us);                /* move the simulation clock */
void hal_host_set_imu(const hal_imu_sample_t *s);        /* next hal_imu_read() returns this, stamped
                                                          * with the clock now (its data-ready time) */
size_t hal_host_link_inject(const uint8_t *p, size_t n); /* bytes the firmware will receive */
size_t hal_host_link_take(uint8_t *p, size_t max);       /* bytes the firmware sent */
/* bytes the firmware will receive on an extra UART: the first complete at
 * t_us_first, each next one us_per_byte later (hal_uart_rx hands out those
 * that have arrived by the clock); returns how many fitted */
size_t hal_host_uart_inject(unsigned port, const uint8_t *p, size_t n, uint32_t t_us_first, uint32_t us_per_byte);
size_t hal_host_uart_take(unsigned port, uint8_t *p, size_t max); /* bytes the firmware sent there */
bool hal_host_watchdog_expired(void);                   /* started and not kicked within its timeout */
/* The watchdog as hardware acts: if it expired, the board resets - here every
 * ESC output goes to its disarmed value, the watchdog stops (until the next
 * hal_watchdog_start, as after a reboot) and wdg_resets counts it. Returns
 * whether it fired. Call it wherever time has moved. */
bool hal_host_watchdog_poll(void);
void hal_host_set_dshot_reply(unsigned i, const hal_dshot_edges_t *e); /* next hal_esc_read_dshot_edges(i) */

#endif
