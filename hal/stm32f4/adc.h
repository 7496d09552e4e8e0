/* hal/stm32f4/adc.h - battery voltage on one regular ADC channel (RM0090 section 13).
 *
 * Non-blocking: each read takes the last finished conversion and starts the
 * next, so the loop never waits on the converter. */
#ifndef HAL_STM32F4_ADC_H
#define HAL_STM32F4_ADC_H

#include <stdint.h>

#include "hal/stm32f4/regs.h"

#define ADC_VREF_MV 3300u   /* VDDA = VREF+ on these boards */
#define ADC_FULL_SCALE 4095u
#define ADC_SCALE_MAX 1000000u  /* divider ratio x 1000 must stay below (a 1000:1 divider) */

typedef struct {
    adc_regs_t *regs;
    uint32_t scale_milli;   /* battery V / pin V, x1000 */
    uint16_t last_raw;
    uint32_t conversions;   /* finished conversions seen */
} stm32_adc_vbat_t;

/* 12-bit, single conversion of channel (0..18), longest sample time (high-impedance divider). */
void stm32_adc_vbat_init(stm32_adc_vbat_t *a, adc_regs_t *regs, adc_common_regs_t *common, uint8_t channel,
                   uint32_t scale_milli);
/* Battery voltage in mV from a raw 12-bit sample. */
uint32_t stm32_adc_vbat_mv(const stm32_adc_vbat_t *a, uint16_t raw);
/* Take the finished conversion if any, start the next; returns the newest battery mV
 * (0 before the first conversion finished: use stm32_adc_vbat_poll to tell). */
uint32_t stm32_adc_vbat_poll_mv(stm32_adc_vbat_t *a);
/* The same, with "no data" told apart: 0 and *mv, or HAL_ERR_NODATA (-5) until a
 * conversion has finished (never 0 V for a battery not yet measured). */
int stm32_adc_vbat_poll(stm32_adc_vbat_t *a, uint32_t *mv);

#endif
