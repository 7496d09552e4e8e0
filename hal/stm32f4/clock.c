/* hal/stm32f4/clock.c - clock start-up with bounded waits (RM0090 section 6.3, 7.3).
 *
 * Order (RM0090 6.3.2 and 3.5.1): enable PWR and set VOS scale 1, start HSE,
 * configure and start the PLL, raise the flash wait states, set the APB
 * prescalers, switch SYSCLK to the PLL, confirm with SWS. If HSE or the PLL
 * never reports ready, the code leaves SYSCLK on the HSI (16 MHz) it was
 * reset on and says so; it never hangs. QEMU does not model the RCC (every
 * read is 0): on real silicon RCC_CR.HSIRDY is always 1 at reset, since the
 * HSI is the reset clock, so reading 0 there means "no RCC" and the code
 * assumes the emulator's nominal clock. */
#include "hal/stm32f4/clock.h"
#include "hal/stm32f4/udiv64.h"

static int wait_bits_set(volatile uint32_t *reg, uint32_t mask, uint32_t want)
{
    for (uint32_t i = 0; i < CLOCK_WAIT_LOOPS; i++)
        if ((*reg & mask) == want) return 1;
    return 0;
}

/* APB divider 1..16 -> PPRE field: 0 for /1, 4 + log2(div) - 1 otherwise. */
static uint32_t ppre_bits(uint8_t div)
{
    switch (div) {
    case 2: return 4u;
    case 4: return 5u;
    case 8: return 6u;
    case 16: return 7u;
    default: return 0u;
    }
}

static bool apb_div_ok(uint8_t d)
{
    return d == 1 || d == 2 || d == 4 || d == 8 || d == 16;
}

bool stm32_clock_cfg_valid(const stm32_clock_cfg_t *cfg)
{
    if (cfg->pll_m < 2 || cfg->pll_m > 63 || cfg->pll_n < 50 || cfg->pll_n > 432) return false;
    if (cfg->pll_p != 2 && cfg->pll_p != 4 && cfg->pll_p != 6 && cfg->pll_p != 8) return false;
    if (cfg->pll_q < 2 || cfg->pll_q > 15 || cfg->flash_ws > 7) return false;
    if (!apb_div_ok(cfg->apb1_div) || !apb_div_ok(cfg->apb2_div)) return false;
    uint32_t vco_in = cfg->hse_hz / cfg->pll_m;
    uint64_t vco = (uint64_t)vco_in * cfg->pll_n;
    if (vco_in < 950000u || vco_in > 2100000u || vco < 100000000u || vco > 432000000u) return false;
    uint32_t sys = (uint32_t)stm32_udiv64(vco, cfg->pll_p);
    return sys <= 168000000u && sys / cfg->apb1_div <= 42000000u && sys / cfg->apb2_div <= 84000000u;
}

uint32_t stm32_clock_pllcfgr(const stm32_clock_cfg_t *cfg)
{
    uint32_t pllp = (uint32_t)(cfg->pll_p / 2u - 1u) & 3u;  /* 2,4,6,8 -> 0..3 */
    return ((uint32_t)cfg->pll_m << RCC_PLLCFGR_PLLM_Pos) | ((uint32_t)cfg->pll_n << RCC_PLLCFGR_PLLN_Pos) |
           (pllp << RCC_PLLCFGR_PLLP_Pos) | RCC_PLLCFGR_PLLSRC_HSE |
           ((uint32_t)cfg->pll_q << RCC_PLLCFGR_PLLQ_Pos);
}

uint32_t stm32_clock_pll_sysclk_hz(const stm32_clock_cfg_t *cfg)
{
    if (cfg->pll_m == 0 || cfg->pll_p == 0) return 0;
    return (uint32_t)stm32_udiv64(stm32_udiv64(cfg->hse_hz, cfg->pll_m) * cfg->pll_n, cfg->pll_p);
}

static void fill_buses(stm32_clock_result_t *r, uint32_t sysclk, uint8_t apb1_div, uint8_t apb2_div)
{
    r->sysclk_hz = sysclk;
    r->pclk1_hz = sysclk / apb1_div;
    r->pclk2_hz = sysclk / apb2_div;
    r->tim_apb1_hz = apb1_div == 1 ? r->pclk1_hz : 2u * r->pclk1_hz;
    r->tim_apb2_hz = apb2_div == 1 ? r->pclk2_hz : 2u * r->pclk2_hz;
}

stm32_clock_result_t stm32_clock_init(rcc_regs_t *rcc, flash_regs_t *flash, pwr_regs_t *pwr, const stm32_clock_cfg_t *cfg)
{
    stm32_clock_result_t r;
    bool rcc_present = (rcc->CR & RCC_CR_HSIRDY) != 0;

    if (rcc_present && stm32_clock_cfg_valid(cfg)) {
        rcc->APB1ENR |= RCC_APB1ENR_PWREN;
        if (cfg->vos_scale1) pwr->CR |= PWR_CR_VOS;
        rcc->CR |= RCC_CR_HSEON;
        if (wait_bits_set(&rcc->CR, RCC_CR_HSERDY, RCC_CR_HSERDY)) {
            rcc->CR &= ~RCC_CR_PLLON;  /* PLLCFGR may only change with the PLL off */
            rcc->PLLCFGR = stm32_clock_pllcfgr(cfg);
            rcc->CR |= RCC_CR_PLLON;
            if (wait_bits_set(&rcc->CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY)) {
                /* more wait states first, then the faster clock */
                flash->ACR = FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN | (cfg->flash_ws & FLASH_ACR_LATENCY_Msk);
                uint32_t cfgr = rcc->CFGR;
                cfgr &= ~(RCC_CFGR_HPRE_Msk | RCC_CFGR_PPRE1_Msk | RCC_CFGR_PPRE2_Msk | RCC_CFGR_SW_Msk);
                cfgr |= (ppre_bits(cfg->apb1_div) << RCC_CFGR_PPRE1_Pos) |
                        (ppre_bits(cfg->apb2_div) << RCC_CFGR_PPRE2_Pos) | RCC_CFGR_SW_PLL;
                rcc->CFGR = cfgr;
                if (wait_bits_set(&rcc->CFGR, RCC_CFGR_SWS_Msk, RCC_CFGR_SWS_PLL)) {
                    r.source = CLOCK_SRC_PLL_HSE;
                    fill_buses(&r, stm32_clock_pll_sysclk_hz(cfg), cfg->apb1_div, cfg->apb2_div);
                    return r;
                }
                /* the switch did not happen: back to HSI, /1 buses, keep the wait states (safe) */
                rcc->CFGR &= ~(RCC_CFGR_SW_Msk | RCC_CFGR_PPRE1_Msk | RCC_CFGR_PPRE2_Msk);
            }
            rcc->CR &= ~RCC_CR_PLLON;
        }
        rcc->CR &= ~RCC_CR_HSEON;
    }
    if (rcc_present) {  /* on silicon: HSE, PLL or the configuration failed */
        r.source = CLOCK_SRC_HSI;
        fill_buses(&r, 16000000u, 1, 1);
        return r;
    }

    /* No RCC: the writes are harmless, and make the same image right on hardware. */
    rcc->CR |= RCC_CR_HSEON;
    if (cfg->emulated_sysclk_hz) {
        r.source = CLOCK_SRC_EMULATED;
        fill_buses(&r, cfg->emulated_sysclk_hz, cfg->apb1_div, cfg->apb2_div);
    } else {
        r.source = CLOCK_SRC_HSI;
        fill_buses(&r, 16000000u, 1, 1);
    }
    return r;
}
