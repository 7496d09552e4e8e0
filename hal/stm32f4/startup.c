/* hal/stm32f4/startup.c - vector table and reset for STM32F405/F205 (Cortex-M4F/M3).
 *
 * The table follows PM0214 2.3.4 (16 core exceptions) and RM0090 table 61
 * (82 interrupt lines; the F205's 81 are the same up to HASH_RNG). Every
 * handler not defined elsewhere is a weak alias of Default_Handler. Reset
 * enables the FPU (CPACR CP10/CP11 full access) before any C code can touch
 * an FP register, then copies .data (with .ramfunc) from flash, zeroes .bss,
 * points VTOR at the table and calls main(). */
#include <stdint.h>

#include "hal/stm32f4/regs.h"

extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _estack[];
int main(void);

void Reset_Handler(void);
void Default_Handler(void);
#define WEAK_DEFAULT __attribute__((weak, alias("Default_Handler")))

void NMI_Handler(void) WEAK_DEFAULT;
void HardFault_Handler(void); /* fault.c */
void MemManage_Handler(void) WEAK_DEFAULT;
void BusFault_Handler(void) WEAK_DEFAULT;
void UsageFault_Handler(void) WEAK_DEFAULT;
void SVC_Handler(void) WEAK_DEFAULT;
void DebugMon_Handler(void) WEAK_DEFAULT;
void PendSV_Handler(void) WEAK_DEFAULT;
void SysTick_Handler(void) WEAK_DEFAULT;
void WWDG_IRQHandler(void) WEAK_DEFAULT;
void PVD_IRQHandler(void) WEAK_DEFAULT;
void TAMP_STAMP_IRQHandler(void) WEAK_DEFAULT;
void RTC_WKUP_IRQHandler(void) WEAK_DEFAULT;
void FLASH_IRQHandler(void) WEAK_DEFAULT;
void RCC_IRQHandler(void) WEAK_DEFAULT;
void EXTI0_IRQHandler(void) WEAK_DEFAULT;
void EXTI1_IRQHandler(void) WEAK_DEFAULT;
void EXTI2_IRQHandler(void) WEAK_DEFAULT;
void EXTI3_IRQHandler(void) WEAK_DEFAULT;
void EXTI4_IRQHandler(void) WEAK_DEFAULT;
void DMA1_Stream0_IRQHandler(void) WEAK_DEFAULT;
void DMA1_Stream1_IRQHandler(void) WEAK_DEFAULT;
void DMA1_Stream2_IRQHandler(void) WEAK_DEFAULT;
void DMA1_Stream3_IRQHandler(void) WEAK_DEFAULT;
void DMA1_Stream4_IRQHandler(void) WEAK_DEFAULT;
void DMA1_Stream5_IRQHandler(void) WEAK_DEFAULT;
void DMA1_Stream6_IRQHandler(void) WEAK_DEFAULT;
void ADC_IRQHandler(void) WEAK_DEFAULT;
void CAN1_TX_IRQHandler(void) WEAK_DEFAULT;
void CAN1_RX0_IRQHandler(void) WEAK_DEFAULT;
void CAN1_RX1_IRQHandler(void) WEAK_DEFAULT;
void CAN1_SCE_IRQHandler(void) WEAK_DEFAULT;
void EXTI9_5_IRQHandler(void) WEAK_DEFAULT;
void TIM1_BRK_TIM9_IRQHandler(void) WEAK_DEFAULT;
void TIM1_UP_TIM10_IRQHandler(void) WEAK_DEFAULT;
void TIM1_TRG_COM_TIM11_IRQHandler(void) WEAK_DEFAULT;
void TIM1_CC_IRQHandler(void) WEAK_DEFAULT;
void TIM2_IRQHandler(void) WEAK_DEFAULT;
void TIM3_IRQHandler(void) WEAK_DEFAULT;
void TIM4_IRQHandler(void) WEAK_DEFAULT;
void I2C1_EV_IRQHandler(void) WEAK_DEFAULT;
void I2C1_ER_IRQHandler(void) WEAK_DEFAULT;
void I2C2_EV_IRQHandler(void) WEAK_DEFAULT;
void I2C2_ER_IRQHandler(void) WEAK_DEFAULT;
void SPI1_IRQHandler(void) WEAK_DEFAULT;
void SPI2_IRQHandler(void) WEAK_DEFAULT;
void USART1_IRQHandler(void) WEAK_DEFAULT;
void USART2_IRQHandler(void) WEAK_DEFAULT;
void USART3_IRQHandler(void) WEAK_DEFAULT;
void EXTI15_10_IRQHandler(void) WEAK_DEFAULT;
void RTC_Alarm_IRQHandler(void) WEAK_DEFAULT;
void OTG_FS_WKUP_IRQHandler(void) WEAK_DEFAULT;
void TIM8_BRK_TIM12_IRQHandler(void) WEAK_DEFAULT;
void TIM8_UP_TIM13_IRQHandler(void) WEAK_DEFAULT;
void TIM8_TRG_COM_TIM14_IRQHandler(void) WEAK_DEFAULT;
void TIM8_CC_IRQHandler(void) WEAK_DEFAULT;
void DMA1_Stream7_IRQHandler(void) WEAK_DEFAULT;
void FSMC_IRQHandler(void) WEAK_DEFAULT;
void SDIO_IRQHandler(void) WEAK_DEFAULT;
void TIM5_IRQHandler(void) WEAK_DEFAULT;
void SPI3_IRQHandler(void) WEAK_DEFAULT;
void UART4_IRQHandler(void) WEAK_DEFAULT;
void UART5_IRQHandler(void) WEAK_DEFAULT;
void TIM6_DAC_IRQHandler(void) WEAK_DEFAULT;
void TIM7_IRQHandler(void) WEAK_DEFAULT;
void DMA2_Stream0_IRQHandler(void) WEAK_DEFAULT;
void DMA2_Stream1_IRQHandler(void) WEAK_DEFAULT;
void DMA2_Stream2_IRQHandler(void) WEAK_DEFAULT;
void DMA2_Stream3_IRQHandler(void) WEAK_DEFAULT;
void DMA2_Stream4_IRQHandler(void) WEAK_DEFAULT;
void ETH_IRQHandler(void) WEAK_DEFAULT;
void ETH_WKUP_IRQHandler(void) WEAK_DEFAULT;
void CAN2_TX_IRQHandler(void) WEAK_DEFAULT;
void CAN2_RX0_IRQHandler(void) WEAK_DEFAULT;
void CAN2_RX1_IRQHandler(void) WEAK_DEFAULT;
void CAN2_SCE_IRQHandler(void) WEAK_DEFAULT;
void OTG_FS_IRQHandler(void) WEAK_DEFAULT;
void DMA2_Stream5_IRQHandler(void) WEAK_DEFAULT;
void DMA2_Stream6_IRQHandler(void) WEAK_DEFAULT;
void DMA2_Stream7_IRQHandler(void) WEAK_DEFAULT;
void USART6_IRQHandler(void) WEAK_DEFAULT;
void I2C3_EV_IRQHandler(void) WEAK_DEFAULT;
void I2C3_ER_IRQHandler(void) WEAK_DEFAULT;
void OTG_HS_EP1_OUT_IRQHandler(void) WEAK_DEFAULT;
void OTG_HS_EP1_IN_IRQHandler(void) WEAK_DEFAULT;
void OTG_HS_WKUP_IRQHandler(void) WEAK_DEFAULT;
void OTG_HS_IRQHandler(void) WEAK_DEFAULT;
void DCMI_IRQHandler(void) WEAK_DEFAULT;
void CRYP_IRQHandler(void) WEAK_DEFAULT;
void HASH_RNG_IRQHandler(void) WEAK_DEFAULT;
void FPU_IRQHandler(void) WEAK_DEFAULT;

typedef union {
    void (*fn)(void);
    uint32_t *sp;
} vector_t;

__attribute__((section(".isr_vector"), used)) const vector_t g_vectors[16 + IRQ_COUNT] = {
    [0] = {.sp = _estack},
    [1] = {.fn = Reset_Handler},
    [2] = {.fn = NMI_Handler},
    [3] = {.fn = HardFault_Handler},
    [4] = {.fn = MemManage_Handler},
    [5] = {.fn = BusFault_Handler},
    [6] = {.fn = UsageFault_Handler},
    [11] = {.fn = SVC_Handler},
    [12] = {.fn = DebugMon_Handler},
    [14] = {.fn = PendSV_Handler},
    [15] = {.fn = SysTick_Handler},
    [16 + 0] = {.fn = WWDG_IRQHandler},
    [16 + 1] = {.fn = PVD_IRQHandler},
    [16 + 2] = {.fn = TAMP_STAMP_IRQHandler},
    [16 + 3] = {.fn = RTC_WKUP_IRQHandler},
    [16 + 4] = {.fn = FLASH_IRQHandler},
    [16 + 5] = {.fn = RCC_IRQHandler},
    [16 + 6] = {.fn = EXTI0_IRQHandler},
    [16 + 7] = {.fn = EXTI1_IRQHandler},
    [16 + 8] = {.fn = EXTI2_IRQHandler},
    [16 + 9] = {.fn = EXTI3_IRQHandler},
    [16 + 10] = {.fn = EXTI4_IRQHandler},
    [16 + 11] = {.fn = DMA1_Stream0_IRQHandler},
    [16 + 12] = {.fn = DMA1_Stream1_IRQHandler},
    [16 + 13] = {.fn = DMA1_Stream2_IRQHandler},
    [16 + 14] = {.fn = DMA1_Stream3_IRQHandler},
    [16 + 15] = {.fn = DMA1_Stream4_IRQHandler},
    [16 + 16] = {.fn = DMA1_Stream5_IRQHandler},
    [16 + 17] = {.fn = DMA1_Stream6_IRQHandler},
    [16 + 18] = {.fn = ADC_IRQHandler},
    [16 + 19] = {.fn = CAN1_TX_IRQHandler},
    [16 + 20] = {.fn = CAN1_RX0_IRQHandler},
    [16 + 21] = {.fn = CAN1_RX1_IRQHandler},
    [16 + 22] = {.fn = CAN1_SCE_IRQHandler},
    [16 + 23] = {.fn = EXTI9_5_IRQHandler},
    [16 + 24] = {.fn = TIM1_BRK_TIM9_IRQHandler},
    [16 + 25] = {.fn = TIM1_UP_TIM10_IRQHandler},
    [16 + 26] = {.fn = TIM1_TRG_COM_TIM11_IRQHandler},
    [16 + 27] = {.fn = TIM1_CC_IRQHandler},
    [16 + 28] = {.fn = TIM2_IRQHandler},
    [16 + 29] = {.fn = TIM3_IRQHandler},
    [16 + 30] = {.fn = TIM4_IRQHandler},
    [16 + 31] = {.fn = I2C1_EV_IRQHandler},
    [16 + 32] = {.fn = I2C1_ER_IRQHandler},
    [16 + 33] = {.fn = I2C2_EV_IRQHandler},
    [16 + 34] = {.fn = I2C2_ER_IRQHandler},
    [16 + 35] = {.fn = SPI1_IRQHandler},
    [16 + 36] = {.fn = SPI2_IRQHandler},
    [16 + 37] = {.fn = USART1_IRQHandler},
    [16 + 38] = {.fn = USART2_IRQHandler},
    [16 + 39] = {.fn = USART3_IRQHandler},
    [16 + 40] = {.fn = EXTI15_10_IRQHandler},
    [16 + 41] = {.fn = RTC_Alarm_IRQHandler},
    [16 + 42] = {.fn = OTG_FS_WKUP_IRQHandler},
    [16 + 43] = {.fn = TIM8_BRK_TIM12_IRQHandler},
    [16 + 44] = {.fn = TIM8_UP_TIM13_IRQHandler},
    [16 + 45] = {.fn = TIM8_TRG_COM_TIM14_IRQHandler},
    [16 + 46] = {.fn = TIM8_CC_IRQHandler},
    [16 + 47] = {.fn = DMA1_Stream7_IRQHandler},
    [16 + 48] = {.fn = FSMC_IRQHandler},
    [16 + 49] = {.fn = SDIO_IRQHandler},
    [16 + 50] = {.fn = TIM5_IRQHandler},
    [16 + 51] = {.fn = SPI3_IRQHandler},
    [16 + 52] = {.fn = UART4_IRQHandler},
    [16 + 53] = {.fn = UART5_IRQHandler},
    [16 + 54] = {.fn = TIM6_DAC_IRQHandler},
    [16 + 55] = {.fn = TIM7_IRQHandler},
    [16 + 56] = {.fn = DMA2_Stream0_IRQHandler},
    [16 + 57] = {.fn = DMA2_Stream1_IRQHandler},
    [16 + 58] = {.fn = DMA2_Stream2_IRQHandler},
    [16 + 59] = {.fn = DMA2_Stream3_IRQHandler},
    [16 + 60] = {.fn = DMA2_Stream4_IRQHandler},
    [16 + 61] = {.fn = ETH_IRQHandler},
    [16 + 62] = {.fn = ETH_WKUP_IRQHandler},
    [16 + 63] = {.fn = CAN2_TX_IRQHandler},
    [16 + 64] = {.fn = CAN2_RX0_IRQHandler},
    [16 + 65] = {.fn = CAN2_RX1_IRQHandler},
    [16 + 66] = {.fn = CAN2_SCE_IRQHandler},
    [16 + 67] = {.fn = OTG_FS_IRQHandler},
    [16 + 68] = {.fn = DMA2_Stream5_IRQHandler},
    [16 + 69] = {.fn = DMA2_Stream6_IRQHandler},
    [16 + 70] = {.fn = DMA2_Stream7_IRQHandler},
    [16 + 71] = {.fn = USART6_IRQHandler},
    [16 + 72] = {.fn = I2C3_EV_IRQHandler},
    [16 + 73] = {.fn = I2C3_ER_IRQHandler},
    [16 + 74] = {.fn = OTG_HS_EP1_OUT_IRQHandler},
    [16 + 75] = {.fn = OTG_HS_EP1_IN_IRQHandler},
    [16 + 76] = {.fn = OTG_HS_WKUP_IRQHandler},
    [16 + 77] = {.fn = OTG_HS_IRQHandler},
    [16 + 78] = {.fn = DCMI_IRQHandler},
    [16 + 79] = {.fn = CRYP_IRQHandler},
    [16 + 80] = {.fn = HASH_RNG_IRQHandler},
    [16 + 81] = {.fn = FPU_IRQHandler},
};

/* An exception nobody handles is a bug: take the HardFault path (ESCs disarmed, report, reset). */
__attribute__((naked)) void Default_Handler(void)
{
    __asm__ volatile("b HardFault_Handler\n\t");
}

__attribute__((noreturn, used)) static void reset_c(void)
{
    for (uint32_t *s = _sidata, *d = _sdata; d < _edata;) *d++ = *s++;
    for (uint32_t *d = _sbss; d < _ebss;) *d++ = 0;
    SCB_P->VTOR = (uint32_t)(uintptr_t)g_vectors;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    (void)main();
    for (;;) {
    }
}

/* No C before the FPU is on: with -mfloat-abi=hard the compiler may use FP registers anywhere. */
__attribute__((naked, noreturn)) void Reset_Handler(void)
{
    __asm__ volatile(
#if defined(__ARM_FP)
        "movw r0, #0xED88\n\t"   /* CPACR = 0xE000ED88 */
        "movt r0, #0xE000\n\t"
        "ldr r1, [r0]\n\t"
        "orr r1, r1, #(0xF << 20)\n\t"
        "str r1, [r0]\n\t"
        "dsb\n\t"
        "isb\n\t"
#endif
        "b reset_c\n\t");
}
