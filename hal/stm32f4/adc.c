/* hal/stm32f4/adc.c - battery voltage and current, one regular conversion at a
 * time, software start (RM0090 13.3), the channel alternating between them. */
#include "hal/stm32f4/adc.h"

#include <string.h>

/* the longest sample time for channel ch (0..18): SMPR2 holds 0..9, SMPR1 10..18, 3 bits each */
static void adc_sample_time(adc_regs_t *regs, uint8_t ch)
{
    if (ch < 10)
        regs->SMPR2 = (regs->SMPR2 & ~(7u << (3u * ch))) | (ADC_SMP_480 << (3u * ch));
    else
        regs->SMPR1 = (regs->SMPR1 & ~(7u << (3u * (ch - 10u)))) | (ADC_SMP_480 << (3u * (ch - 10u)));
}

void stm32_adc_vbat_init(stm32_adc_vbat_t *a, adc_regs_t *regs, adc_common_regs_t *common, uint8_t channel,
                   uint32_t scale_milli)
{
    stm32_adc_batt_init(a, regs, common, channel, scale_milli, ADC_NO_CHANNEL, 0, 0);
}

void stm32_adc_batt_init(stm32_adc_vbat_t *a, adc_regs_t *regs, adc_common_regs_t *common, uint8_t channel,
                         uint32_t scale_milli, uint8_t i_channel, int32_t offset_mv, uint32_t scale_01mv_per_a)
{
    memset(a, 0, sizeof *a);
    a->regs = regs;
    a->scale_milli = scale_milli < ADC_SCALE_MAX ? scale_milli : ADC_SCALE_MAX - 1u;
    if (channel > 18) channel = 18;
    a->v_channel = channel;
    a->i_channel = i_channel <= 18 && scale_01mv_per_a ? i_channel : ADC_NO_CHANNEL;
    a->i_offset_mv = offset_mv;
    a->i_scale = scale_01mv_per_a;
    /* ADCCLK = PCLK2 / 4: 21 MHz at 84 MHz (F4 limit 36), 15 MHz at 60 MHz (F2 limit 30) */
    common->CCR = (common->CCR & ~(3u << ADC_CCR_ADCPRE_Pos)) | (1u << ADC_CCR_ADCPRE_Pos);
    regs->CR1 = 0;   /* 12-bit, no scan, no interrupts */
    regs->CR2 = ADC_CR2_ADON;
    adc_sample_time(regs, channel);
    if (a->i_channel != ADC_NO_CHANNEL) adc_sample_time(regs, a->i_channel);
    regs->SQR1 = 0;  /* L = 0: one conversion, SQ1 = the voltage first */
    regs->SQR3 = channel;
    regs->CR2 = ADC_CR2_ADON | ADC_CR2_SWSTART;
}

/* mV = round(raw VREF scale / (FULL 1000)), in 32 bits (a 64-bit division
 * would link libgcc's __udivmoddi4, 700 B of flash). With x = raw VREF =
 * q FULL + r and q s = a1 1000 + a0:  x s = a1 (FULL 1000) + a0 FULL + r s,
 * so the quotient is a1 + (a0 FULL + r s + FULL 500) / (FULL 1000), exactly;
 * every term stays below 2^32 for scale_milli < ADC_SCALE_MAX (init clamps). */
uint32_t stm32_adc_vbat_mv(const stm32_adc_vbat_t *a, uint16_t raw)
{
    uint32_t x = (uint32_t)(raw & 0xFFFu) * ADC_VREF_MV, s = a->scale_milli;
    uint32_t q = x / ADC_FULL_SCALE, r = x % ADC_FULL_SCALE;
    uint32_t qs = q * s, a1 = qs / 1000u, a0 = qs % 1000u;
    return a1 + (a0 * ADC_FULL_SCALE + r * s + ADC_FULL_SCALE * 500u) / (ADC_FULL_SCALE * 1000u);
}

uint32_t stm32_adc_vbat_poll_mv(stm32_adc_vbat_t *a)
{
    adc_regs_t *r = a->regs;
    if (r->SR & ADC_SR_EOC) {
        uint16_t raw = (uint16_t)(r->DR & 0xFFFu);  /* reading DR clears EOC */
        if (a->converting) {
            a->i_raw = raw;
            a->i_conversions++;
        } else {
            a->last_raw = raw;
            a->conversions++;
        }
        if (a->i_channel != ADC_NO_CHANNEL) {
            /* the converter is idle now: the other channel next (a sequence
             * register written mid-conversion would abort it) */
            a->converting ^= 1u;
            r->SQR3 = a->converting ? a->i_channel : a->v_channel;
        }
    }
    if (r->SR & ADC_SR_OVR) r->SR = ~ADC_SR_OVR;   /* rc_w0 */
    r->CR2 = ADC_CR2_ADON | ADC_CR2_SWSTART;
    return stm32_adc_vbat_mv(a, a->last_raw);
}

int stm32_adc_vbat_poll(stm32_adc_vbat_t *a, uint32_t *mv)
{
    uint32_t v = stm32_adc_vbat_poll_mv(a);
    if (a->conversions == 0) return -5;  /* HAL_ERR_NODATA */
    *mv = v;
    return 0;
}

float stm32_adc_cur_a(const stm32_adc_vbat_t *a, uint16_t raw)
{
    if (!a->i_scale) return __builtin_nanf("");
    float pin_mv = (float)(raw & 0xFFFu) * ((float)ADC_VREF_MV / (float)ADC_FULL_SCALE);
    return (pin_mv - (float)a->i_offset_mv) * 10.0f / (float)a->i_scale;
}

int stm32_adc_cur_poll(stm32_adc_vbat_t *a, float *amps)
{
    (void)stm32_adc_vbat_poll_mv(a);
    if (a->i_channel == ADC_NO_CHANNEL || a->i_conversions == 0) return -5;  /* HAL_ERR_NODATA */
    *amps = stm32_adc_cur_a(a, a->i_raw);
    return 0;
}
