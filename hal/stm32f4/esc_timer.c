/* hal/stm32f4/esc_timer.c - ESC pulse outputs on timer compare channels (RM0090 18.3.9 PWM mode). */
#include "hal/stm32f4/esc_timer.h"
#include "hal/stm32f4/udiv64.h"

#include <string.h>

/* Pulse ranges of the analog ESC protocols (their common published definitions). */
static const stm32_esc_limits_t kProtocols[] = {
    [HAL_ESC_PWM] = {1000000u, 2000000u, 490u},
    [HAL_ESC_ONESHOT125] = {125000u, 250000u, 3900u},
    [HAL_ESC_ONESHOT42] = {41667u, 83333u, 11000u},
    [HAL_ESC_MULTISHOT] = {5000u, 25000u, 32000u},
};
#define ESC_MIN_RATE_HZ 50u

const stm32_esc_limits_t *stm32_esc_limits(hal_esc_protocol_t proto)
{
    if ((unsigned)proto > (unsigned)HAL_ESC_MULTISHOT) return NULL;
    return &kProtocols[proto];
}

void stm32_esc_divider(uint32_t tim_clk_hz, uint32_t rate_hz, uint32_t *psc, uint32_t *arr)
{
    uint64_t per_period = stm32_udiv64(tim_clk_hz, rate_hz);       /* kernel ticks per period */
    uint64_t div = (per_period + 65535u) >> 16;                    /* smallest prescale with <= 65536 ticks */
    if (div == 0) div = 1;
    if (div > 65536u) div = 65536u;
    uint64_t tick_hz = stm32_udiv64(tim_clk_hz, div);
    uint64_t ticks = stm32_udiv64(tick_hz + rate_hz / 2u, rate_hz);
    if (ticks > 65536u) ticks = 65536u;
    if (ticks < 2u) ticks = 2u;
    *psc = (uint32_t)(div - 1u);
    *arr = (uint32_t)(ticks - 1u);
}

uint32_t stm32_esc_ccr_for_ns(const stm32_esc_channel_t *c, uint32_t pulse_ns)
{
    uint64_t ccr = ((uint64_t)pulse_ns * c->ticks_per_ns_q32 + (1ull << 31)) >> 32;
    return ccr > c->arr ? c->arr : (uint32_t)ccr;
}

static void channel_pwm_mode(tim_regs_t *tim, uint8_t ch)
{
    uint32_t byte = (TIM_CCMR_OC_PWM1 << 4) | TIM_CCMR_OCPE;   /* CCxS = 00: output */
    uint32_t sh = 8u * (ch & 1u);
    volatile uint32_t *ccmr = ch < 2 ? &tim->CCMR1 : &tim->CCMR2;
    *ccmr = (*ccmr & ~(0xFFu << sh)) | (byte << sh);
    tim->CCER |= TIM_CCER_CCE(ch);
}

int stm32_esc_config(stm32_esc_t *e, const stm32_esc_hw_t *hw, unsigned n, hal_esc_protocol_t proto, uint32_t rate_hz)
{
    if (!e || (!hw && n) || n > HAL_ESC_MAX) return HAL_ERR_ARG;
    if ((unsigned)proto >= (unsigned)HAL_ESC_PROTOCOL_COUNT) return HAL_ERR_ARG;
    const stm32_esc_limits_t *info = stm32_esc_limits(proto);
    if (!info) return HAL_ERR_UNSUPPORTED;   /* DShot: dshot_timer.c */
    if (rate_hz < ESC_MIN_RATE_HZ || rate_hz > info->max_rate_hz) return HAL_ERR_ARG;
    for (unsigned i = 0; i < n; i++)
        if (!hw[i].tim || hw[i].channel > 3 || hw[i].tim_clk_hz / rate_hz < 100u) return HAL_ERR_ARG;

    memset(e, 0, sizeof *e);
    for (unsigned i = 0; i < n; i++) {
        tim_regs_t *tim = hw[i].tim;
        uint32_t psc, arr;
        stm32_esc_divider(hw[i].tim_clk_hz, rate_hz, &psc, &arr);
        stm32_esc_channel_t *c = &e->ch[i];
        c->tim = tim;
        c->channel = hw[i].channel;
        c->arr = arr;
        uint64_t tick_hz_q32 = stm32_udiv64((uint64_t)hw[i].tim_clk_hz << 32, psc + 1u);
        c->ticks_per_ns_q32 = (uint32_t)stm32_udiv64(tick_hz_q32, 1000000000u);
        c->disarm_ccr = stm32_esc_ccr_for_ns(c, info->min_ns);

        tim->CR1 &= ~TIM_CR1_CEN;
        tim->PSC = psc;
        tim->ARR = arr;
        channel_pwm_mode(tim, c->channel);
        tim->CCR[c->channel] = c->disarm_ccr;
        if (hw[i].advanced) tim->BDTR |= TIM_BDTR_MOE;
        tim->EGR = TIM_EGR_UG;               /* load PSC, ARR and the preloaded CCR now */
        tim->CR1 = TIM_CR1_ARPE | TIM_CR1_CEN;
    }
    e->proto = proto;
    e->rate_hz = rate_hz;
    e->n = (uint8_t)n;
    e->magic = ESC_MAGIC;
    return HAL_OK;
}

int stm32_esc_write_ns(stm32_esc_t *e, const uint32_t *pulse_ns, unsigned n)
{
    if (!e || e->magic != ESC_MAGIC || !pulse_ns || n > e->n) return HAL_ERR_ARG;
    const stm32_esc_limits_t *info = stm32_esc_limits(e->proto);
    if (!info) return HAL_ERR_UNSUPPORTED;
    for (unsigned i = 0; i < n; i++) {
        uint32_t p = pulse_ns[i];
        if (p < info->min_ns) p = info->min_ns;
        if (p > info->max_ns) p = info->max_ns;
        e->ch[i].tim->CCR[e->ch[i].channel] = stm32_esc_ccr_for_ns(&e->ch[i], p);
    }
    return HAL_OK;
}

void stm32_esc_disarm(stm32_esc_t *e)
{
    if (!e || e->magic != ESC_MAGIC || e->n > HAL_ESC_MAX) return;
    for (unsigned i = 0; i < e->n; i++) e->ch[i].tim->CCR[e->ch[i].channel] = e->ch[i].disarm_ccr;
}

uint32_t stm32_esc_disarm_ccr_checked(const stm32_esc_t *e, unsigned i, uint32_t arr_now)
{
    if (!e || e->magic != ESC_MAGIC || e->n > HAL_ESC_MAX || i >= e->n) return 0;
    const stm32_esc_channel_t *c = &e->ch[i];
    if (c->arr != arr_now || c->disarm_ccr > arr_now) return 0;
    return c->disarm_ccr;
}
