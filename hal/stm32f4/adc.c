/* hal/stm32f4/adc.c - battery voltage, one regular channel, software start (RM0090 13.3). */
#include "hal/stm32f4/adc.h"

#include <string.h>

void stm32_adc_vbat_init(stm32_adc_vbat_t *a, adc_regs_t *regs, adc_common_regs_t *common, uint8_t channel,
                   uint32_t scale_milli)
{
    memset(a, 0, sizeof *a);
    a->regs = regs;
    a->scale_milli = scale_milli < ADC_SCALE_MAX ? scale_milli : ADC_SCALE_MAX - 1u;
    if (channel > 18) channel = 18;
    /* ADCCLK = PCLK2 / 4: 21 MHz at 84 MHz (F4 limit 36), 15 MHz at 60 MHz (F2 limit 30) */
    common->CCR = (common->CCR & ~(3u << ADC_CCR_ADCPRE_Pos)) | (1u << ADC_CCR_ADCPRE_Pos);
    regs->CR1 = 0;   /* 12-bit, no scan, no interrupts */
    regs->CR2 = ADC_CR2_ADON;
    if (channel < 10)
        regs->SMPR2 = (regs->SMPR2 & ~(7u << (3u * channel))) | (ADC_SMP_480 << (3u * channel));
    else
        regs->SMPR1 = (regs->SMPR1 & ~(7u << (3u * (channel - 10u)))) | (ADC_SMP_480 << (3u * (channel - 10u)));
    regs->SQR1 = 0;  /* L = 0: one conversion */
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
        a->last_raw = (uint16_t)(r->DR & 0xFFFu);  /* reading DR clears EOC */
        a->conversions++;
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
