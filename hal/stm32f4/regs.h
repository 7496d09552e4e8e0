/* hal/stm32f4/regs.h - STM32F4/F2 peripheral and Cortex-M core registers.
 *
 * Layouts and bit names as in RM0090 (STM32F405/407 reference manual; the
 * STM32F205's RM0033 has the same layouts for every block used here) and
 * PM0214 (Cortex-M4 programming manual: SysTick, SCB, NVIC, CPACR). Written
 * from the manuals, no vendor header. Drivers take a pointer to a block, so
 * host tests can hand them a fake block in RAM; the addresses below are only
 * used by the board glue (hal_stm32f4.c, startup.c, fault.c). */
#ifndef HAL_STM32F4_REGS_H
#define HAL_STM32F4_REGS_H

#include <stddef.h>
#include <stdint.h>

#define REG volatile uint32_t

/* ---- RCC, RM0090 section 7.3 ---- */
typedef struct {
    REG CR;          /* 0x00 */
    REG PLLCFGR;     /* 0x04 */
    REG CFGR;        /* 0x08 */
    REG CIR;         /* 0x0C */
    REG AHB1RSTR;    /* 0x10 */
    REG AHB2RSTR;    /* 0x14 */
    REG AHB3RSTR;    /* 0x18 */
    REG RESERVED0;   /* 0x1C */
    REG APB1RSTR;    /* 0x20 */
    REG APB2RSTR;    /* 0x24 */
    REG RESERVED1[2];
    REG AHB1ENR;     /* 0x30 */
    REG AHB2ENR;     /* 0x34 */
    REG AHB3ENR;     /* 0x38 */
    REG RESERVED2;
    REG APB1ENR;     /* 0x40 */
    REG APB2ENR;     /* 0x44 */
    REG RESERVED3[2];
    REG AHB1LPENR;   /* 0x50 */
    REG AHB2LPENR;
    REG AHB3LPENR;
    REG RESERVED4;
    REG APB1LPENR;   /* 0x60 */
    REG APB2LPENR;
    REG RESERVED5[2];
    REG BDCR;        /* 0x70 */
    REG CSR;         /* 0x74 */
    REG RESERVED6[2];
    REG SSCGR;       /* 0x80 */
    REG PLLI2SCFGR;  /* 0x84 */
} rcc_regs_t;
_Static_assert(offsetof(rcc_regs_t, AHB1ENR) == 0x30, "RCC layout");
_Static_assert(offsetof(rcc_regs_t, CSR) == 0x74, "RCC layout");

#define RCC_CR_HSION (1u << 0)
#define RCC_CR_HSIRDY (1u << 1)
#define RCC_CR_HSEON (1u << 16)
#define RCC_CR_HSERDY (1u << 17)
#define RCC_CR_HSEBYP (1u << 18)
#define RCC_CR_CSSON (1u << 19)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)

#define RCC_PLLCFGR_PLLM_Pos 0    /* 6 bits, 2..63: VCO input = f_in / PLLM (1-2 MHz) */
#define RCC_PLLCFGR_PLLN_Pos 6    /* 9 bits: VCO = VCO input * PLLN (100-432 MHz) */
#define RCC_PLLCFGR_PLLP_Pos 16   /* 2 bits: 00=/2 01=/4 10=/6 11=/8 */
#define RCC_PLLCFGR_PLLSRC_HSE (1u << 22)
#define RCC_PLLCFGR_PLLQ_Pos 24   /* 4 bits, 2..15: USB/SDIO clock = VCO / PLLQ */

#define RCC_CFGR_SW_Msk (3u << 0)
#define RCC_CFGR_SW_HSI (0u << 0)
#define RCC_CFGR_SW_HSE (1u << 0)
#define RCC_CFGR_SW_PLL (2u << 0)
#define RCC_CFGR_SWS_Msk (3u << 2)
#define RCC_CFGR_SWS_PLL (2u << 2)
#define RCC_CFGR_HPRE_Msk (0xFu << 4)     /* 0xxx: AHB = SYSCLK */
#define RCC_CFGR_PPRE1_Pos 10             /* 3 bits: 0xx /1, 100 /2, 101 /4, 110 /8, 111 /16 */
#define RCC_CFGR_PPRE1_Msk (7u << 10)
#define RCC_CFGR_PPRE2_Pos 13
#define RCC_CFGR_PPRE2_Msk (7u << 13)

#define RCC_AHB1ENR_GPIOAEN (1u << 0)     /* GPIOx = bit x */
#define RCC_AHB1ENR_CCMDATARAMEN (1u << 20)
#define RCC_AHB1ENR_DMA1EN (1u << 21)
#define RCC_AHB1ENR_DMA2EN (1u << 22)
#define RCC_APB1ENR_TIM2EN (1u << 0)
#define RCC_APB1ENR_TIM3EN (1u << 1)
#define RCC_APB1ENR_TIM4EN (1u << 2)
#define RCC_APB1ENR_TIM5EN (1u << 3)
#define RCC_APB1ENR_SPI2EN (1u << 14)
#define RCC_APB1ENR_SPI3EN (1u << 15)
#define RCC_APB1ENR_USART2EN (1u << 17)
#define RCC_APB1ENR_USART3EN (1u << 18)
#define RCC_APB1ENR_UART4EN (1u << 19)
#define RCC_APB1ENR_UART5EN (1u << 20)
#define RCC_APB1ENR_PWREN (1u << 28)
#define RCC_APB2ENR_TIM1EN (1u << 0)
#define RCC_APB2ENR_TIM8EN (1u << 1)
#define RCC_APB2ENR_USART1EN (1u << 4)
#define RCC_APB2ENR_USART6EN (1u << 5)
#define RCC_APB2ENR_ADC1EN (1u << 8)
#define RCC_APB2ENR_ADC2EN (1u << 9)
#define RCC_APB2ENR_ADC3EN (1u << 10)
#define RCC_APB2ENR_SPI1EN (1u << 12)
#define RCC_APB2ENR_SYSCFGEN (1u << 14)
#define RCC_CSR_LSION (1u << 0)
#define RCC_CSR_LSIRDY (1u << 1)

/* ---- FLASH interface, RM0090 section 3.9 ---- */
typedef struct {
    REG ACR;      /* 0x00 */
    REG KEYR;     /* 0x04 */
    REG OPTKEYR;  /* 0x08 */
    REG SR;       /* 0x0C */
    REG CR;       /* 0x10 */
    REG OPTCR;    /* 0x14 */
} flash_regs_t;

#define FLASH_ACR_LATENCY_Msk (7u << 0)   /* wait states */
#define FLASH_ACR_PRFTEN (1u << 8)
#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)
#define FLASH_ACR_ICRST (1u << 11)       /* instruction cache reset: write only while ICEN = 0 */
#define FLASH_ACR_DCRST (1u << 12)       /* data cache reset: write only while DCEN = 0 */
#define FLASH_KEY1 0x45670123u
#define FLASH_KEY2 0xCDEF89ABu
#define FLASH_SR_EOP (1u << 0)
#define FLASH_SR_OPERR (1u << 1)
#define FLASH_SR_WRPERR (1u << 4)
#define FLASH_SR_PGAERR (1u << 5)
#define FLASH_SR_PGPERR (1u << 6)
#define FLASH_SR_PGSERR (1u << 7)
#define FLASH_SR_BSY (1u << 16)
#define FLASH_SR_ERRORS (FLASH_SR_OPERR | FLASH_SR_WRPERR | FLASH_SR_PGAERR | FLASH_SR_PGPERR | FLASH_SR_PGSERR)
#define FLASH_CR_PG (1u << 0)
#define FLASH_CR_SER (1u << 1)
#define FLASH_CR_SNB_Pos 3                /* 4 bits: sector number */
#define FLASH_CR_SNB_Msk (0xFu << 3)
#define FLASH_CR_PSIZE_X32 (2u << 8)      /* 32-bit parallelism (VDD 2.7-3.6 V) */
#define FLASH_CR_PSIZE_Msk (3u << 8)
#define FLASH_CR_STRT (1u << 16)
#define FLASH_CR_LOCK (1u << 31)

/* ---- PWR, RM0090 section 5.4 ---- */
typedef struct {
    REG CR;   /* 0x00 */
    REG CSR;  /* 0x04 */
} pwr_regs_t;
#define PWR_CR_VOS (1u << 14)  /* F405/407: 1 = scale 1, needed above 144 MHz */

/* ---- GPIO, RM0090 section 8.4 ---- */
typedef struct {
    REG MODER;    /* 0x00: 2 bits per pin: 00 in, 01 out, 10 AF, 11 analog */
    REG OTYPER;   /* 0x04 */
    REG OSPEEDR;  /* 0x08 */
    REG PUPDR;    /* 0x0C */
    REG IDR;      /* 0x10 */
    REG ODR;      /* 0x14 */
    REG BSRR;     /* 0x18: low half sets, high half resets */
    REG LCKR;     /* 0x1C */
    REG AFR[2];   /* 0x20 AFRL, 0x24 AFRH: 4 bits per pin */
} gpio_regs_t;
_Static_assert(offsetof(gpio_regs_t, AFR) == 0x20, "GPIO layout");

/* ---- USART, RM0090 section 30.6 ---- */
typedef struct {
    REG SR;    /* 0x00 */
    REG DR;    /* 0x04 */
    REG BRR;   /* 0x08 */
    REG CR1;   /* 0x0C */
    REG CR2;   /* 0x10 */
    REG CR3;   /* 0x14 */
    REG GTPR;  /* 0x18 */
} usart_regs_t;

#define USART_SR_PE (1u << 0)
#define USART_SR_FE (1u << 1)
#define USART_SR_NF (1u << 2)
#define USART_SR_ORE (1u << 3)
#define USART_SR_IDLE (1u << 4)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TC (1u << 6)
#define USART_SR_TXE (1u << 7)
#define USART_CR1_RE (1u << 2)
#define USART_CR1_TE (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_TCIE (1u << 6)
#define USART_CR1_TXEIE (1u << 7)
#define USART_CR1_PEIE (1u << 8)
#define USART_CR1_PS (1u << 9)     /* parity selection: 0 even, 1 odd */
#define USART_CR1_PCE (1u << 10)   /* parity control enable */
#define USART_CR1_M (1u << 12)     /* word length: 1 = 9 bits (8 data + parity) */
#define USART_CR1_UE (1u << 13)
#define USART_CR1_OVER8 (1u << 15)
#define USART_CR2_STOP_Pos 12u     /* STOP[1:0]: 00 1 bit, 01 0.5, 10 2 bits, 11 1.5 */
#define USART_CR2_STOP_Msk (3u << 12)
#define USART_CR2_STOP_2 (2u << 12)

/* ---- SPI, RM0090 section 28.5 ---- */
typedef struct {
    REG CR1;      /* 0x00 */
    REG CR2;      /* 0x04 */
    REG SR;       /* 0x08 */
    REG DR;       /* 0x0C */
    REG CRCPR;    /* 0x10 */
    REG RXCRCR;   /* 0x14 */
    REG TXCRCR;   /* 0x18 */
    REG I2SCFGR;  /* 0x1C */
    REG I2SPR;    /* 0x20 */
} spi_regs_t;

#define SPI_CR1_CPHA (1u << 0)
#define SPI_CR1_CPOL (1u << 1)
#define SPI_CR1_MSTR (1u << 2)
#define SPI_CR1_BR_Pos 3      /* 3 bits: f_PCLK / 2^(BR+1) */
#define SPI_CR1_BR_Msk (7u << 3)
#define SPI_CR1_SPE (1u << 6)
#define SPI_CR1_SSI (1u << 8)
#define SPI_CR1_SSM (1u << 9)
#define SPI_SR_RXNE (1u << 0)
#define SPI_SR_TXE (1u << 1)
#define SPI_SR_MODF (1u << 5)
#define SPI_SR_OVR (1u << 6)
#define SPI_SR_BSY (1u << 7)

/* ---- General-purpose and advanced timers, RM0090 sections 14.4, 17.4, 18.4 ---- */
typedef struct {
    REG CR1;    /* 0x00 */
    REG CR2;    /* 0x04 */
    REG SMCR;   /* 0x08 */
    REG DIER;   /* 0x0C */
    REG SR;     /* 0x10 */
    REG EGR;    /* 0x14 */
    REG CCMR1;  /* 0x18 */
    REG CCMR2;  /* 0x1C */
    REG CCER;   /* 0x20 */
    REG CNT;    /* 0x24 */
    REG PSC;    /* 0x28 */
    REG ARR;    /* 0x2C */
    REG RCR;    /* 0x30 (TIM1/TIM8 only) */
    REG CCR[4]; /* 0x34 CCR1 .. 0x40 CCR4 */
    REG BDTR;   /* 0x44 (TIM1/TIM8 only) */
    REG DCR;    /* 0x48 */
    REG DMAR;   /* 0x4C */
    REG OR;     /* 0x50 (TIM2/TIM5 only) */
} tim_regs_t;
_Static_assert(offsetof(tim_regs_t, CCR) == 0x34, "TIM layout");
_Static_assert(offsetof(tim_regs_t, BDTR) == 0x44, "TIM layout");

#define TIM_CR1_CEN (1u << 0)
#define TIM_CR1_ARPE (1u << 7)
#define TIM_DIER_UDE (1u << 8)                /* update DMA request enable */
#define TIM_DIER_CCDE(ch) (1u << (9u + (ch))) /* CCxDE: capture/compare x DMA request, ch 0..3 */
#define TIM_EGR_UG (1u << 0)
#define TIM_CCMR_OC_PWM1 6u   /* OCxM = 110: active while CNT < CCRx */
#define TIM_CCMR_OCPE (1u << 3) /* OCxPE in the channel's byte */
#define TIM_CCMR_CCS_TI 1u      /* CCxS = 01: input, ICx mapped on TIx */
#define TIM_CCMR_ICF_Pos 4      /* ICxF in the channel's byte (input mode) */
#define TIM_CCER_CCE(ch) (1u << (4u * (ch)))  /* ch 0..3 */
#define TIM_CCER_CCP(ch) (1u << (4u * (ch) + 1u))  /* output active low / input falling edge */
#define TIM_CCER_CCNP(ch) (1u << (4u * (ch) + 3u)) /* with CCxP: input capture on both edges */
#define TIM_BDTR_MOE (1u << 15)
#define TIM_DCR_DBA_Pos 0     /* DMA burst base: register offset from CR1 in words (CCR1 = 13) */
#define TIM_DCR_DBL_Pos 8     /* DMA burst length - 1, in transfers */
#define TIM_DCR_DBA_CCR1 13u

/* ---- DMA controller, RM0090 section 10.5 ---- */
typedef struct {
    REG CR;    /* SxCR */
    REG NDTR;  /* SxNDTR: items left to transfer */
    REG PAR;   /* SxPAR: peripheral address */
    REG M0AR;  /* SxM0AR: memory address */
    REG M1AR;  /* SxM1AR (double-buffer mode) */
    REG FCR;   /* SxFCR: FIFO control */
} dma_stream_regs_t;

typedef struct {
    REG LISR;   /* 0x00: streams 0..3 flags */
    REG HISR;   /* 0x04: streams 4..7 */
    REG LIFCR;  /* 0x08: write 1 to clear */
    REG HIFCR;  /* 0x0C */
    dma_stream_regs_t S[8]; /* 0x10 + 0x18 * x */
} dma_regs_t;
_Static_assert(offsetof(dma_regs_t, S[1]) == 0x28, "DMA layout");
_Static_assert(offsetof(dma_regs_t, S[7].FCR) == 0xCC, "DMA layout");

#define DMA_SxCR_EN (1u << 0)
#define DMA_SxCR_TEIE (1u << 2)
#define DMA_SxCR_TCIE (1u << 4)
#define DMA_SxCR_DIR_P2M (0u << 6)
#define DMA_SxCR_DIR_M2P (1u << 6)
#define DMA_SxCR_PINC (1u << 9)
#define DMA_SxCR_MINC (1u << 10)
#define DMA_SxCR_PSIZE_16 (1u << 11)
#define DMA_SxCR_PSIZE_32 (2u << 11)
#define DMA_SxCR_MSIZE_16 (1u << 13)
#define DMA_SxCR_MSIZE_32 (2u << 13)
#define DMA_SxCR_PL_HIGH (2u << 16)
#define DMA_SxCR_PL_VERY_HIGH (3u << 16)
#define DMA_SxCR_CHSEL_Pos 25  /* 3 bits: request channel */
/* Flags of stream x in LISR/HISR (x & 3 -> bit offset 0, 6, 16, 22): FEIF, DMEIF, TEIF, HTIF, TCIF */
#define DMA_FLAG_FEIF 0x01u
#define DMA_FLAG_DMEIF 0x04u
#define DMA_FLAG_TEIF 0x08u
#define DMA_FLAG_HTIF 0x10u
#define DMA_FLAG_TCIF 0x20u
#define DMA_FLAGS_ALL 0x3Du

/* ---- ADC, RM0090 section 13.13 ---- */
typedef struct {
    REG SR;        /* 0x00 */
    REG CR1;       /* 0x04 */
    REG CR2;       /* 0x08 */
    REG SMPR1;     /* 0x0C: channels 10..18, 3 bits each */
    REG SMPR2;     /* 0x10: channels 0..9 */
    REG JOFR[4];   /* 0x14 */
    REG HTR;       /* 0x24 */
    REG LTR;       /* 0x28 */
    REG SQR1;      /* 0x2C: L[23:20] = conversions - 1 */
    REG SQR2;      /* 0x30 */
    REG SQR3;      /* 0x34: SQ1 in [4:0] */
    REG JSQR;      /* 0x38 */
    REG JDR[4];    /* 0x3C */
    REG DR;        /* 0x4C */
} adc_regs_t;
_Static_assert(offsetof(adc_regs_t, DR) == 0x4C, "ADC layout");

typedef struct {
    REG CSR;  /* 0x300 from ADC1 */
    REG CCR;  /* 0x304 */
    REG CDR;  /* 0x308 */
} adc_common_regs_t;

#define ADC_SR_EOC (1u << 1)
#define ADC_SR_OVR (1u << 5)
#define ADC_CR2_ADON (1u << 0)
#define ADC_CR2_SWSTART (1u << 30)
#define ADC_CCR_ADCPRE_Pos 16  /* 00 /2, 01 /4, 10 /6, 11 /8 of PCLK2 */
#define ADC_SMP_480 7u         /* 480 cycles (F4); 7 is the longest on F2 too */

/* ---- IWDG, RM0090 section 19.4 ---- */
typedef struct {
    REG KR;   /* 0x00 */
    REG PR;   /* 0x04: LSI / 4 << PR (PR 0..6) */
    REG RLR;  /* 0x08: 12-bit reload */
    REG SR;   /* 0x0C */
} iwdg_regs_t;
#define IWDG_KEY_RELOAD 0xAAAAu
#define IWDG_KEY_ENABLE 0x5555u   /* unlocks PR and RLR */
#define IWDG_KEY_START 0xCCCCu
#define IWDG_SR_PVU (1u << 0)
#define IWDG_SR_RVU (1u << 1)

/* ---- Cortex-M core, PM0214 section 4 ---- */
typedef struct {
    REG CTRL;   /* 0xE000E010 */
    REG LOAD;
    REG VAL;
    REG CALIB;
} systick_regs_t;
#define SYSTICK_CTRL_ENABLE (1u << 0)
#define SYSTICK_CTRL_TICKINT (1u << 1)
#define SYSTICK_CTRL_CLKSOURCE (1u << 2)  /* 1 = processor clock */
#define SYSTICK_CTRL_COUNTFLAG (1u << 16) /* counted to 0 since CTRL was last read (read clears it) */

typedef struct {
    REG CPUID;   /* 0xE000ED00 */
    REG ICSR;
    REG VTOR;
    REG AIRCR;
    REG SCR;
    REG CCR;
    volatile uint8_t SHPR[12]; /* 0xE000ED18: system handler priorities 4..15 */
    REG SHCSR;   /* 0xE000ED24 */
    REG CFSR;    /* 0xE000ED28 */
    REG HFSR;    /* 0xE000ED2C */
    REG DFSR;
    REG MMFAR;
    REG BFAR;
    REG AFSR;
} scb_regs_t;
_Static_assert(offsetof(scb_regs_t, CFSR) == 0x28, "SCB layout");
#define SCB_ICSR_PENDSTSET (1u << 26)
#define SCB_AIRCR_VECTKEY (0x05FAu << 16)
#define SCB_AIRCR_SYSRESETREQ (1u << 2)
#define SCB_SHCSR_MEMFAULTENA (1u << 16)
#define SCB_SHCSR_BUSFAULTENA (1u << 17)
#define SCB_SHCSR_USGFAULTENA (1u << 18)
#define SCB_CCR_DIV_0_TRP (1u << 4)

typedef struct {
    REG ISER[8];         /* 0xE000E100 */
    REG RESERVED0[24];
    REG ICER[8];         /* 0xE000E180 */
    REG RESERVED1[24];
    REG ISPR[8];         /* 0xE000E200 */
    REG RESERVED2[24];
    REG ICPR[8];         /* 0xE000E280 */
    REG RESERVED3[24];
    REG IABR[8];         /* 0xE000E300 */
    REG RESERVED4[56];
    volatile uint8_t IPR[240]; /* 0xE000E400 */
} nvic_regs_t;
_Static_assert(offsetof(nvic_regs_t, IPR) == 0x300, "NVIC layout");

/* ---- addresses (RM0090 table 1 memory map) ---- */
#define FLASH_BASE_ADDR 0x08000000u
#define TIM2_BASE 0x40000000u
#define TIM3_BASE 0x40000400u
#define TIM4_BASE 0x40000800u
#define TIM5_BASE 0x40000C00u
#define IWDG_BASE 0x40003000u
#define SPI2_BASE 0x40003800u
#define SPI3_BASE 0x40003C00u
#define USART2_BASE 0x40004400u
#define USART3_BASE 0x40004800u
#define UART4_BASE 0x40004C00u
#define UART5_BASE 0x40005000u
#define PWR_BASE 0x40007000u
#define TIM1_BASE 0x40010000u
#define TIM8_BASE 0x40010400u
#define USART1_BASE 0x40011000u
#define USART6_BASE 0x40011400u
#define ADC1_BASE 0x40012000u
#define ADC_COMMON_BASE 0x40012300u
#define SPI1_BASE 0x40013000u
#define GPIO_BASE(port) (0x40020000u + 0x400u * (uint32_t)(port))  /* port 0 = A */
#define RCC_BASE 0x40023800u
#define DMA1_BASE 0x40026000u
#define DMA2_BASE 0x40026400u
#define FLASH_R_BASE 0x40023C00u
#define SYSTICK_BASE 0xE000E010u
#define NVIC_BASE 0xE000E100u
#define SCB_BASE 0xE000ED00u
#define CPACR_ADDR 0xE000ED88u

#define SYSCFG_BASE 0x40013800u
#define EXTI_BASE 0x40013C00u

#define RCC_P ((rcc_regs_t *)RCC_BASE)
#define FLASH_P ((flash_regs_t *)FLASH_R_BASE)
#define PWR_P ((pwr_regs_t *)PWR_BASE)
#define IWDG_P ((iwdg_regs_t *)IWDG_BASE)
#define SYSTICK_P ((systick_regs_t *)SYSTICK_BASE)
#define SCB_P ((scb_regs_t *)SCB_BASE)
#define NVIC_P ((nvic_regs_t *)NVIC_BASE)
#define ADC_COMMON_P ((adc_common_regs_t *)ADC_COMMON_BASE)

/* ---- SYSCFG and EXTI, RM0090 sections 9.2 and 12.3 ---- */
typedef struct {
    REG MEMRMP;     /* 0x00 */
    REG PMC;        /* 0x04 */
    REG EXTICR[4];  /* 0x08..0x14: EXTI line x's port in 4 bits (0 = A .. 8 = I) */
    REG RESERVED[2];
    REG CMPCR;      /* 0x20 */
} syscfg_regs_t;

typedef struct {
    REG IMR;        /* 0x00 interrupt mask: 1 = enabled */
    REG EMR;        /* 0x04 */
    REG RTSR;       /* 0x08 rising trigger */
    REG FTSR;       /* 0x0C falling trigger */
    REG SWIER;      /* 0x10 */
    REG PR;         /* 0x14 pending, rc_w1 */
} exti_regs_t;

/* Interrupt numbers (RM0090 table 61), the same on the STM32F205. */
enum {
    EXTI0_IRQn = 6,           /* EXTI lines 0..4: 6..10 */
    EXTI9_5_IRQn = 23,
    EXTI15_10_IRQn = 40,
    ADC_IRQn = 18,
    TIM2_IRQn = 28,
    TIM3_IRQn = 29,
    TIM4_IRQn = 30,
    SPI1_IRQn = 35,
    USART1_IRQn = 37,
    USART2_IRQn = 38,
    USART3_IRQn = 39,
    DMA1_Stream0_IRQn = 11,   /* DMA1 streams 0..6: 11..17 */
    DMA1_Stream7_IRQn = 47,
    TIM5_IRQn = 50,
    DMA2_Stream0_IRQn = 56,   /* DMA2 streams 0..4: 56..60 */
    DMA2_Stream5_IRQn = 68,   /* DMA2 streams 5..7: 68..70 */
    UART4_IRQn = 52,
    UART5_IRQn = 53,
    USART6_IRQn = 71,
    FPU_IRQn = 81,
    IRQ_COUNT = 82
};

#endif
