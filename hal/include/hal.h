/* hal/include/hal.h - the one seam between the flight stack and a target.
 *
 * Everything the firmware's main loop needs from a board, and nothing else:
 * a microsecond clock, ESC outputs, an IMU sample, the battery voltage, the
 * link (UART) byte stream, a parameter store, the watchdog and a LED. The
 * target is picked at link time: hal/stm32f4/ (Cortex-M boards, pin maps in
 * hal/boards/) or hal/host/ (SITL and tests, time from a simulation clock).
 * The HAL is a singleton per image (interrupt handlers take no argument), so
 * these functions take no context. Functions that can fail return 0 or a
 * negative hal_err_t ("verify" failures: expected, handled by the caller). */
#ifndef HAL_INCLUDE_HAL_H
#define HAL_INCLUDE_HAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifndef HAL_ESC_MAX
#define HAL_ESC_MAX 12          /* ESC outputs a board may have (<= AR_MAX_ROTORS); the cross
                                 * builds set their boards' largest, 8 (firmware.mk) */
#endif
#define HAL_PARAM_MAX_BYTES 4608 /* largest parameter blob hal_param_save() takes: 4 KB of airframe
                                 * text, its header and room for settings (firmware/link_service.h) */

typedef enum {
    HAL_OK = 0,
    HAL_ERR_ARG = -1,         /* bad argument (NULL, length, channel count) */
    HAL_ERR_NODEV = -2,       /* device absent or not answering (e.g. wrong WHO_AM_I) */
    HAL_ERR_TIMEOUT = -3,     /* a bounded wait ran out */
    HAL_ERR_UNSUPPORTED = -4, /* not on this board / not implemented yet */
    HAL_ERR_NODATA = -5,      /* nothing stored / no new sample */
    HAL_ERR_IO = -6,          /* write or verify failed (flash, bus) */
    HAL_ERR_BUSY = -7         /* the previous operation is still running (DShot frame or reply window) */
} hal_err_t;

/* ESC signal protocols (same order as model/airframe.h af_esc_protocol_t). */
typedef enum {
    HAL_ESC_PWM = 0,      /* 1000-2000 us pulses at 50-490 Hz */
    HAL_ESC_ONESHOT125,   /* 125-250 us pulses */
    HAL_ESC_ONESHOT42,    /* 41.67-83.33 us pulses */
    HAL_ESC_MULTISHOT,    /* 5-25 us pulses */
    HAL_ESC_DSHOT150,     /* digital frames, timer + DMA burst */
    HAL_ESC_DSHOT300,
    HAL_ESC_DSHOT600,
    HAL_ESC_PROTOCOL_COUNT
} hal_esc_protocol_t;

#define HAL_ESC_F_BIDIR 0x1u  /* DShot: bidirectional (inverted line, the ESC answers with eRPM) */
#define HAL_DSHOT_MAX_EDGES 22 /* a 21-bit reply has at most 21 edges, +1 to see a surplus */

/* Edge times of one bidirectional-DShot reply, for mixer/dshot_reply.h
 * dshot_reply_decode_edges(edge_ticks, n_edges, bit_ticks, ...). */
typedef struct {
    uint16_t edge_ticks[HAL_DSHOT_MAX_EDGES]; /* capture-timer counts, first = start bit's falling edge */
    uint8_t n_edges;          /* 0: the ESC did not answer */
    uint16_t bit_ticks;       /* reply bit period in the same ticks */
    uint32_t seq;             /* counts captures: a gap means replies were not read */
} hal_dshot_edges_t;

/* What the board is and where its sensors come from. */
#define HAL_BOARD_SENSORS_FROM_LINK 0x1u /* IMU/battery/rotor data arrive as link frames (PIL) */
#define HAL_BOARD_EMULATED          0x2u /* running in QEMU: no RCC, flash, IWDG */
#define HAL_BOARD_HAS_FPU           0x4u /* float in hardware (Cortex-M4F) */
#define HAL_BOARD_LINK_SEMIHOST     0x8u /* the link is semihosting file I/O (QEMU PIL), not the USART */

typedef struct {
    const char *name;     /* "omnibusf4", "netduinoplus2", "netduino2", "host" */
    const char *mcu;      /* "STM32F405", "STM32F205", "host" */
    uint32_t cpu_hz;      /* core clock actually running (or assumed, see clock.c) */
    uint32_t flags;       /* HAL_BOARD_* */
    uint8_t n_esc;        /* ESC outputs wired on this board */
    int8_t imu_rot[9];    /* IMU mounting: body = R * sensor, row-major, entries -1/0/1
                           * (hal_imu_read applies it; HITL samples arrive unrotated) */
    uint8_t uart_wired;   /* bit p: extra UART p (hal_uart_port_t) is wired on this board */
    uint8_t rc_sbus;      /* the RC port's default protocol: 0 CRSF (420000 8N1), 1 SBUS (100000 8E2 inverted) */
    uint32_t mav_baud;    /* the MAVLink port's default baud (the telemetry radio's) */
} hal_board_t;

#define HAL_CRSF_BAUD 420000u
#define HAL_SBUS_BAUD 100000u

/* One IMU sample in the body frame (x forward, y left, z up), SI units. */
typedef struct {
    float gyro_rad_s[3];  /* angular rate omega^b */
    float accel_m_s2[3];  /* specific force (reads +9.81 on z when level at rest) */
    float temp_c;         /* die temperature */
    uint32_t t_us;        /* hal_time_us() when the sample was read */
} hal_imu_sample_t;

int hal_init(void);                          /* clocks, time base, pins and drivers of the board */
const hal_board_t *hal_board(void);          /* what this board is (valid after hal_init) */

uint32_t hal_time_us(void);                  /* microseconds since hal_init, wraps after 2^32 */
uint32_t hal_cycles(void);                   /* free-running core-clock cycle count (cost measurement) */
void hal_spin(uint32_t iterations);          /* exactly 2 instructions per iteration: known count to calibrate against */
void hal_delay_us(uint32_t us);              /* busy-wait at least us microseconds */

int hal_esc_config(hal_esc_protocol_t proto, uint32_t rate_hz, unsigned n); /* set protocol/rate of outputs 0..n-1 */
int hal_esc_config_flags(hal_esc_protocol_t proto, uint32_t rate_hz, unsigned n, uint32_t flags); /* same, HAL_ESC_F_* */
int hal_esc_write_pulse_ns(const uint32_t *pulse_ns, unsigned n);  /* PWM/OneShot/Multishot pulse widths, ns */
int hal_esc_write_dshot(const uint16_t *frame, unsigned n);        /* DShot 16-bit frames (value, telemetry bit, CRC) */
void hal_esc_disarm(void);                   /* every output to its protocol's disarmed value, now */
int hal_esc_read_dshot_edges(unsigned i, hal_dshot_edges_t *e); /* bidirectional DShot: output i's last reply; HAL_ERR_NODATA if none new */

int hal_imu_read(hal_imu_sample_t *s);       /* newest sample: 0, HAL_ERR_NODATA if none new, <0 on error */
float hal_battery_v(void);                   /* latest battery voltage, V (starts the next conversion);
                                              * NaN = no data: no conversion finished yet, or no divider */
float hal_battery_a(void);                   /* latest battery current, A; NaN = no data or no current sensor on this board */

size_t hal_link_write(const uint8_t *buf, size_t n); /* queue bytes for the link; returns how many fitted */
size_t hal_link_read(uint8_t *buf, size_t max);      /* take up to max received bytes; returns the count
                                                      * (a semihosting link waits for at least one) */

/* The extra UARTs: the RC receiver's and a MAVLink ground station's ports
 * (the anyrotor link above is the third). Received bytes come with their
 * arrival times, for the loop body's decoders (firmware/loop.h loop_rx_rc
 * takes a run of bytes, its first one's time and the byte time). A board
 * without the port answers HAL_ERR_UNSUPPORTED / 0 bytes. hal/host: queues
 * the caller fills; hal/stm32f4: RXNE-interrupt stamps (uart.h), the board
 * file's UARTs and SBUS inverter. */
typedef enum { HAL_UART_RC = 0, HAL_UART_MAV, HAL_UART_PORTS } hal_uart_port_t;
#define HAL_UART_F_8E2      0x1u  /* 8 data bits, even parity, 2 stop bits (SBUS); default 8N1 */
#define HAL_UART_F_INVERTED 0x2u  /* the line idles low (SBUS) */
int hal_uart_config(unsigned port, uint32_t baud, uint32_t flags); /* open the port (HAL_UART_F_*) */
/* Up to max received bytes that arrived back to back: *t_us = hal_time_us
 * when buf[0] was complete, each next one a byte time later (10 bits a byte,
 * 12 with HAL_UART_F_8E2, at the baud rate: hal_uart_byte_ns). A pause on the
 * line ends the run; the next call starts the next one. Returns the count. */
size_t hal_uart_rx(unsigned port, uint8_t *buf, size_t max, uint32_t *t_us);
size_t hal_uart_tx(unsigned port, const uint8_t *buf, size_t n); /* queue bytes; returns how many fitted */
uint32_t hal_uart_byte_ns(unsigned port);    /* one byte's time on the line; 0 when not configured */

int hal_param_load(void *buf, size_t len, size_t *len_out); /* newest valid blob (CRC-checked) into buf */
int hal_param_save(const void *buf, size_t len);            /* store a blob; survives power loss at any point.
                                                              * Disarmed only: on the F405 a sector erase keeps
                                                              * interrupts off for 1-2 s (outputs put to their
                                                              * disarmed values first, time base caught up after) */

void hal_watchdog_start(uint32_t timeout_ms); /* start the independent watchdog (cannot be stopped) */
void hal_watchdog_kick(void);                 /* reload it */

/* RAM in use: static data (.data/.bss/.noinit) and the deepest the stack has
 * been since hal_init (painted there; 0 on the host). An emulated board's RAM
 * parameter store (it stands in for the flash sectors of a real one) is not counted. */
void hal_ram_usage(uint32_t *static_bytes, uint32_t *stack_peak_bytes);

void hal_led_set(unsigned led, bool on);      /* board LED led (0 = status) on or off */
void hal_idle(void);                          /* sleep until the next interrupt (WFI); returns at once on the host */

/* What the HardFault handler saw, after it put every ESC output to its disarmed value. */
typedef struct {
    uint32_t pc, lr;      /* stacked at the fault */
    uint32_t cfsr, hfsr;  /* SCB fault status registers */
    uint8_t n_esc;
    uint32_t esc_ccr[HAL_ESC_MAX]; /* compare registers read back after the disarm */
} hal_fault_t;

void hal_fault_hook(const hal_fault_t *f);   /* weak, firmware may define: runs in the fault handler (use *_polled only) */
size_t hal_link_write_polled(const uint8_t *buf, size_t n); /* send now, bypassing the queue and interrupts */
uint32_t hal_last_fault_pc(void);            /* PC of the HardFault before the last reset, 0 if none */
int hal_fault_test(void);                     /* test hook: raise a HardFault now (target); HAL_ERR_UNSUPPORTED on the host */

#endif
