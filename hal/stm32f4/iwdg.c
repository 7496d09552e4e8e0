/* hal/stm32f4/iwdg.c - independent watchdog start and reload (RM0090 19.3). */
#include "hal/stm32f4/iwdg.h"
#include "hal/stm32f4/udiv64.h"

#include "hal/include/hal.h"

void stm32_iwdg_divider(uint32_t timeout_ms, uint32_t *pr, uint32_t *rlr)
{
    if (timeout_ms == 0) timeout_ms = 1;
    for (uint32_t p = 0; p <= 6; p++) {
        uint32_t tick_hz = IWDG_LSI_HZ / (4u << p);   /* 8000, 4000, .. 125 Hz */
        uint64_t ticks = stm32_udiv64((uint64_t)timeout_ms * tick_hz, 1000u);
        if (ticks == 0) ticks = 1;
        if (ticks <= 4096u) {
            *pr = p;
            *rlr = (uint32_t)ticks - 1u;
            return;
        }
    }
    *pr = 6;
    *rlr = 0xFFFu;
}

int stm32_iwdg_start(iwdg_regs_t *iwdg, uint32_t timeout_ms)
{
    uint32_t pr, rlr;
    stm32_iwdg_divider(timeout_ms, &pr, &rlr);
    iwdg->KR = IWDG_KEY_START;    /* starts the LSI and the counter */
    iwdg->KR = IWDG_KEY_ENABLE;   /* unlock PR and RLR */
    iwdg->PR = pr;
    iwdg->RLR = rlr;
    int rc = HAL_ERR_TIMEOUT;
    for (uint32_t i = 0; i < IWDG_WAIT_LOOPS; i++) {
        if ((iwdg->SR & (IWDG_SR_PVU | IWDG_SR_RVU)) == 0) {
            rc = HAL_OK;
            break;
        }
    }
    iwdg->KR = IWDG_KEY_RELOAD;   /* load the new reload value, re-locks */
    return rc;
}

void stm32_iwdg_kick(iwdg_regs_t *iwdg)
{
    iwdg->KR = IWDG_KEY_RELOAD;
}
