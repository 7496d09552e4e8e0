/* hal/stm32f4/esc_timer.h - ESC outputs as timer PWM channels (RM0090 sections 14, 17, 18).
 *
 * Analog protocols (PWM 50-490 Hz, OneShot125, OneShot42, Multishot): one
 * compare channel per motor in PWM mode 1, preloaded so a new width takes
 * effect at the next period. Each timer's prescaler is the smallest that fits
 * the period into 16 bits (finest resolution). DShot (timer + DMA bursts) is
 * hal/stm32f4/dshot_timer.c; stm32_esc_config() refuses it with HAL_ERR_UNSUPPORTED. */
#ifndef HAL_STM32F4_ESC_TIMER_H
#define HAL_STM32F4_ESC_TIMER_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/include/hal.h"
#include "hal/stm32f4/regs.h"

#define ESC_MAGIC 0xE5C0A11Fu  /* marks a configured stm32_esc_t (checked by the fault path) */

typedef struct {
    tim_regs_t *tim;
    uint8_t channel;      /* 0..3 */
    bool advanced;        /* TIM1/TIM8: main output enable (BDTR.MOE) needed */
    uint32_t tim_clk_hz;  /* timer kernel clock */
} stm32_esc_hw_t;

typedef struct {
    uint32_t min_ns, max_ns;   /* pulse range; min is also the disarmed value */
    uint32_t max_rate_hz;
} stm32_esc_limits_t;

typedef struct {
    tim_regs_t *tim;
    uint8_t channel;
    uint32_t arr;
    uint32_t ticks_per_ns_q32;  /* timer ticks per ns, 32 fractional bits */
    uint32_t disarm_ccr;
} stm32_esc_channel_t;

typedef struct {
    uint32_t magic;
    hal_esc_protocol_t proto;
    uint32_t rate_hz;
    uint8_t n;
    stm32_esc_channel_t ch[HAL_ESC_MAX];
} stm32_esc_t;

/* Pulse range and top rate of proto, NULL for the digital ones. */
const stm32_esc_limits_t *stm32_esc_limits(hal_esc_protocol_t proto);
/* Prescaler and auto-reload for rate_hz from tim_clk_hz with a 16-bit period. */
void stm32_esc_divider(uint32_t tim_clk_hz, uint32_t rate_hz, uint32_t *psc, uint32_t *arr);
/* Configure n outputs (all at once: timers shared by channels get the same rate)
 * and put them at the disarmed value. */
int stm32_esc_config(stm32_esc_t *e, const stm32_esc_hw_t *hw, unsigned n, hal_esc_protocol_t proto, uint32_t rate_hz);
/* Set pulse widths, clamped to the protocol's range. */
int stm32_esc_write_ns(stm32_esc_t *e, const uint32_t *pulse_ns, unsigned n);
/* Compare value for pulse_ns on channel c. */
uint32_t stm32_esc_ccr_for_ns(const stm32_esc_channel_t *c, uint32_t pulse_ns);
/* Every configured output to its disarmed value. */
void stm32_esc_disarm(stm32_esc_t *e);
/* Disarm value for output i if e looks intact and the value fits arr_now, else 0
 * (no pulse: ESCs stop on a lost signal). For the fault handler. */
uint32_t stm32_esc_disarm_ccr_checked(const stm32_esc_t *e, unsigned i, uint32_t arr_now);

#endif
