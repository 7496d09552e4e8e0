/* hal/stm32f4/adc.h - battery voltage, and current where the board has a
 * sensor, on regular ADC channels (RM0090 section 13).
 *
 * Non-blocking: each read takes the last finished conversion and starts the
 * next, so the loop never waits on the converter. With a current sensor the
 * one-conversion regular sequence (SQR1.L = 0) alternates between the two
 * channels: SQR3.SQ1 is rewritten only after a conversion has finished (EOC),
 * so each result belongs to the channel it was started on. */
#ifndef HAL_STM32F4_ADC_H
#define HAL_STM32F4_ADC_H

#include <stdint.h>

#include "hal/stm32f4/regs.h"

#define ADC_VREF_MV 3300u   /* VDDA = VREF+ on these boards */
#define ADC_FULL_SCALE 4095u
#define ADC_SCALE_MAX 1000000u  /* divider ratio x 1000 must stay below (a 1000:1 divider) */
#define ADC_NO_CHANNEL 0xFFu    /* no current sensor */

typedef struct {
    adc_regs_t *regs;
    uint32_t scale_milli;   /* battery V / pin V, x1000 */
    uint16_t last_raw;
    uint32_t conversions;   /* finished voltage conversions seen */
    uint8_t v_channel;
    uint8_t i_channel;      /* ADC_NO_CHANNEL = no current sensor */
    uint8_t converting;     /* 0: the conversion in flight is the voltage's, 1: the current's */
    uint16_t i_raw;
    uint32_t i_conversions; /* finished current conversions seen */
    int32_t i_offset_mv;    /* pin mV at 0 A */
    uint32_t i_scale;       /* pin mV per A x 10 (Betaflight's ibata_scale, 0.1 mV/A) */
} stm32_adc_vbat_t;

/* 12-bit, single conversion of channel (0..18), longest sample time (high-impedance divider). */
void stm32_adc_vbat_init(stm32_adc_vbat_t *a, adc_regs_t *regs, adc_common_regs_t *common, uint8_t channel,
                   uint32_t scale_milli);
/* The same with a current sensor on i_channel (0..18, ADC_NO_CHANNEL = none):
 * current A = (pin mV - offset_mv) / (scale_01mv_per_a / 10); a scale of 0 means none. */
void stm32_adc_batt_init(stm32_adc_vbat_t *a, adc_regs_t *regs, adc_common_regs_t *common, uint8_t v_channel,
                         uint32_t scale_milli, uint8_t i_channel, int32_t offset_mv, uint32_t scale_01mv_per_a);
/* Battery voltage in mV from a raw 12-bit sample. */
uint32_t stm32_adc_vbat_mv(const stm32_adc_vbat_t *a, uint16_t raw);
/* Take the finished conversion if any, start the next; returns the newest battery mV
 * (0 before the first conversion finished: use stm32_adc_vbat_poll to tell). */
uint32_t stm32_adc_vbat_poll_mv(stm32_adc_vbat_t *a);
/* The same, with "no data" told apart: 0 and *mv, or HAL_ERR_NODATA (-5) until a
 * conversion has finished (never 0 V for a battery not yet measured). */
int stm32_adc_vbat_poll(stm32_adc_vbat_t *a, uint32_t *mv);

/* Battery current in A from a raw 12-bit sample of the current channel. */
float stm32_adc_cur_a(const stm32_adc_vbat_t *a, uint16_t raw);
/* Take the finished conversion if any, start the next: 0 and *amps, or
 * HAL_ERR_NODATA (-5) with no sensor or until a current conversion has finished. */
int stm32_adc_cur_poll(stm32_adc_vbat_t *a, float *amps);

#endif
