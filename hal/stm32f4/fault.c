/* hal/stm32f4/fault.c - HardFault: disarm every ESC output first, then report and reset.
 *
 * Everything here assumes RAM may be corrupt: timer addresses come from the
 * const board table in flash, and the disarm compare values from RAM are
 * used only if the ESC state's magic and the timer's ARR agree; otherwise the
 * output gets CCR = 0 (no pulse, which ESCs treat as signal loss: motor off).
 * DShot outputs (stm32_esc_t not configured) get DIER = 0, which stops their
 * DMA bursts mid-frame, and CCR = 0: the line stays idle.
 * Then the stacked PC/LR and the fault status registers go to a .noinit
 * record (reported at the next boot), the firmware's hal_fault_hook() may
 * send them out, and the core resets (AIRCR.SYSRESETREQ). */
#include "hal/include/hal.h"
#include "hal/stm32f4/hal_internal.h"
#include "hal/stm32f4/link_semihost.h"
#include "hal/stm32f4/regs.h"

__attribute__((weak)) void hal_fault_hook(const hal_fault_t *f)
{
    (void)f;
}

__attribute__((used, noreturn)) static void fault_c(const uint32_t *frame)
{
    const board_cfg_t *cfg = hal_stm32f4_cfg();
    const stm32_esc_t *esc = hal_stm32f4_esc();
    hal_fault_t f;
    f.n_esc = cfg->n_esc > HAL_ESC_MAX ? HAL_ESC_MAX : cfg->n_esc;
    for (unsigned i = 0; i < f.n_esc; i++) {
        tim_regs_t *tim = (tim_regs_t *)cfg->esc[i].tim_base;
        uint8_t ch = cfg->esc[i].channel & 3u;
        tim->DIER = 0u;  /* DShot: no more DMA bursts (a frame cut short fails its checksum) */
        bool same = esc->magic == ESC_MAGIC && i < esc->n && esc->ch[i].tim == tim && esc->ch[i].channel == ch;
        tim->CCR[ch] = same ? stm32_esc_disarm_ccr_checked(esc, i, tim->ARR) : 0u;
    }
    for (unsigned i = 0; i < f.n_esc; i++)
        f.esc_ccr[i] = ((tim_regs_t *)cfg->esc[i].tim_base)->CCR[cfg->esc[i].channel & 3u];

    /* frame: r0 r1 r2 r3 r12 lr pc xpsr (PM0214 2.3.7) */
    f.lr = frame[5];
    f.pc = frame[6];
    f.cfsr = SCB_P->CFSR;
    f.hfsr = SCB_P->HFSR;
    fault_record_t *rec = hal_stm32f4_fault_record();
    rec->pc = f.pc;
    rec->lr = f.lr;
    rec->cfsr = f.cfsr;
    rec->hfsr = f.hfsr;
    rec->magic = FAULT_RECORD_MAGIC;

    hal_fault_hook(&f);
    for (volatile uint32_t i = 0; i < 2000000u; i++) {  /* let the last UART byte leave */
    }
    SCB_P->AIRCR = SCB_AIRCR_VECTKEY | SCB_AIRCR_SYSRESETREQ;
    __asm__ volatile("dsb" ::: "memory");
    for (;;) {
    }
}

/* A semihosting call (BKPT 0xAB) that faulted - QEMU without semihosting, or a
 * board with no debugger attached (PM0214 4.4.16: BKPT escalates to HardFault):
 * resume after the instruction with r0 = -1, the call's failure value, so
 * hal_init's probe of the semihosting link falls back to the USART. */
__attribute__((used)) static uint32_t fault_semihost_probe(uint32_t *frame)
{
    uint32_t pc = frame[6];
    if ((pc & 1u) || pc < FLASH_BASE_ADDR || pc >= FLASH_BASE_ADDR + 0x100000u) return 0;
    if (*(const volatile uint16_t *)pc != SH_BKPT_INSN) return 0;
    SCB_P->HFSR = SCB_P->HFSR;  /* write 1 to clear FORCED / DEBUGEVT */
    SCB_P->DFSR = SCB_P->DFSR;  /* and BKPT */
    frame[0] = 0xFFFFFFFFu;
    frame[6] = pc + 2u;
    return 1;
}

/* Which stack the exception frame is on: EXC_RETURN bit 2 (0 = MSP, 1 = PSP).
 * A faulted semihosting probe returns to the caller (BX EXC_RETURN); anything
 * else goes to fault_c with interrupts off. */
__attribute__((naked)) void HardFault_Handler(void)
{
    __asm__ volatile(
        "tst lr, #4\n\t"
        "ite eq\n\t"
        "mrseq r0, msp\n\t"
        "mrsne r0, psp\n\t"
        "push {r0, lr}\n\t"
        "bl fault_semihost_probe\n\t"
        "pop {r1, r2}\n\t"
        "cmp r0, #0\n\t"
        "it ne\n\t"
        "bxne r2\n\t"
        "cpsid i\n\t"
        "mov r0, r1\n\t"
        "b fault_c\n\t");
}
