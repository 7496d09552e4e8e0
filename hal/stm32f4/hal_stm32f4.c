/* hal/stm32f4/hal_stm32f4.c - hal/include/hal.h on an STM32F4/F2 board.
 *
 * Glue: picks the board file (-DBOARD_HEADER), brings up clocks, SysTick,
 * the link USART, the ESC timers, the IMU, the battery ADC and the
 * parameter store, and routes the interrupt vectors to the drivers. The
 * driver state lives in one struct, g_hal: interrupt handlers take no
 * argument, so this is the one place the HAL keeps state at file scope. */
#include "hal/include/hal.h"

#include <string.h>

#include "hal/stm32f4/adc.h"
#include "hal/stm32f4/board_cfg.h"
#include "hal/stm32f4/board_pins.h"
#include "hal/stm32f4/clock.h"
#include "hal/stm32f4/cpu.h"
#include "hal/stm32f4/dshot_timer.h"
#include "hal/stm32f4/esc_timer.h"
#include "hal/stm32f4/exti.h"
#include "hal/stm32f4/flash.h"
#include "hal/stm32f4/gpio.h"
#include "hal/stm32f4/hal_internal.h"
#include "hal/stm32f4/iwdg.h"
#include "hal/stm32f4/link_semihost.h"
#include "hal/stm32f4/mpu6000.h"
#include "hal/stm32f4/param_store.h"
#include "hal/stm32f4/regs.h"
#include "hal/stm32f4/spi.h"
#include "hal/stm32f4/timebase.h"
#include "hal/stm32f4/uart.h"

#ifndef BOARD_HEADER
#error "BOARD_HEADER not set: build with make firmware BOARD=<name>"
#endif
#include BOARD_HEADER

#define IRQ_PRIO_LINK 0x40u     /* NVIC priority byte (upper 4 bits used) */
#define IRQ_PRIO_SYSTICK 0x80u
#define IRQ_PRIO_DSHOT 0x20u      /* the switch to reply capture must come within ~25 us of the frame's end */

typedef struct {
    hal_board_t info;
    stm32_clock_result_t clock;
    stm32_timebase_t time;
    stm32_uart_t link;
    stm32_link_sh_t sh;          /* semihosting link (emulated boards), used when sh.ok */
    stm32_uart_ts_t uart[HAL_UART_PORTS]; /* RC receiver, MAVLink radio (hal_uart_config) */
    uint32_t uart_byte_ns[HAL_UART_PORTS]; /* 0: not configured */
    stm32_spi_t imu_bus;
    stm32_spi_dev_t imu_dev;
    mpu6000_t imu;
    stm32_edge_stamp_t imu_drdy;  /* data-ready edges (boards that wire the line) */
    stm32_adc_vbat_t vbat;
    stm32_esc_t esc;
    stm32_dshot_t dshot;
    pstore_t params;
    uint32_t last_fault_pc;
} hal_state_t;

static hal_state_t g_hal;
#ifdef BOARD_PARAM_RAM_BYTES  /* emulated boards: the parameter store's slots in RAM (param_store.h) */
_Static_assert(BOARD_PARAM_RAM_BYTES >= HAL_PARAM_MAX_BYTES + PSTORE_HEADER_BYTES, "a slot holds the largest blob");
__attribute__((section(".noinit"), aligned(4))) static uint8_t g_param_ram[2][BOARD_PARAM_RAM_BYTES];
#endif
__attribute__((section(".noinit"))) static fault_record_t g_fault_record;

const board_cfg_t *hal_stm32f4_cfg(void) { return &board_cfg; }
const stm32_esc_t *hal_stm32f4_esc(void) { return &g_hal.esc; }
fault_record_t *hal_stm32f4_fault_record(void) { return &g_fault_record; }

/* ---- clocks of the peripherals (RCC enable bits by base address) ----
 * Two bytes a peripheral: its base as 1 KiB slots above 0x40000000 (APB1
 * below 0x40010000, APB2 from there, RM0090 table 1) and its enable bit in
 * RCC_APB1ENR / RCC_APB2ENR. */
#define APB_BASE 0x40000000u
#define APB2_FIRST 0x40010000u

typedef struct {
    uint8_t slot;    /* (base - APB_BASE) / 1 KiB */
    uint8_t bit;     /* enable bit number */
} periph_clock_t;

#define PCLK(base, en) {(uint8_t)(((base) - APB_BASE) >> 10), (uint8_t)__builtin_ctz(en)}
static const periph_clock_t kPeriphClocks[] = {
    PCLK(TIM2_BASE, RCC_APB1ENR_TIM2EN),     PCLK(TIM3_BASE, RCC_APB1ENR_TIM3EN),
    PCLK(TIM4_BASE, RCC_APB1ENR_TIM4EN),     PCLK(TIM5_BASE, RCC_APB1ENR_TIM5EN),
    PCLK(SPI2_BASE, RCC_APB1ENR_SPI2EN),     PCLK(SPI3_BASE, RCC_APB1ENR_SPI3EN),
    PCLK(USART2_BASE, RCC_APB1ENR_USART2EN), PCLK(USART3_BASE, RCC_APB1ENR_USART3EN),
    PCLK(UART4_BASE, RCC_APB1ENR_UART4EN),   PCLK(UART5_BASE, RCC_APB1ENR_UART5EN),
    PCLK(TIM1_BASE, RCC_APB2ENR_TIM1EN),     PCLK(TIM8_BASE, RCC_APB2ENR_TIM8EN),
    PCLK(USART1_BASE, RCC_APB2ENR_USART1EN), PCLK(USART6_BASE, RCC_APB2ENR_USART6EN),
    PCLK(ADC1_BASE, RCC_APB2ENR_ADC1EN),     PCLK(SPI1_BASE, RCC_APB2ENR_SPI1EN),
};
_Static_assert(((SPI1_BASE - APB_BASE) >> 10) <= 0xFFu, "every slot fits a byte");

/* 1 (APB1) or 2 (APB2) after enabling the peripheral at base, 0 if it is not in the table */
static uint8_t periph_clock_on(uint32_t base)
{
    for (size_t i = 0; i < sizeof kPeriphClocks / sizeof kPeriphClocks[0]; i++) {
        if (APB_BASE + ((uint32_t)kPeriphClocks[i].slot << 10) != base) continue;
        bool apb2 = base >= APB2_FIRST;
        if (apb2)
            RCC_P->APB2ENR |= 1u << kPeriphClocks[i].bit;
        else
            RCC_P->APB1ENR |= 1u << kPeriphClocks[i].bit;
        (void)RCC_P->APB2ENR;  /* RM0090 errata 2.1.13: wait a bus cycle after enabling */
        return apb2 ? 2 : 1;
    }
    return 0;
}

static uint32_t pclk_of(uint32_t base)
{
    return base >= 0x40010000u ? g_hal.clock.pclk2_hz : g_hal.clock.pclk1_hz;
}

static uint32_t timclk_of(uint32_t base)
{
    return base >= 0x40010000u ? g_hal.clock.tim_apb2_hz : g_hal.clock.tim_apb1_hz;
}

static gpio_regs_t *port_of(stm32_pin_t p)
{
    return (gpio_regs_t *)GPIO_BASE(p.port);
}

static gpio_regs_t *const kPorts[BOARD_PORTS] = {
    (gpio_regs_t *)GPIO_BASE(0), (gpio_regs_t *)GPIO_BASE(1), (gpio_regs_t *)GPIO_BASE(2),
    (gpio_regs_t *)GPIO_BASE(3), (gpio_regs_t *)GPIO_BASE(4), (gpio_regs_t *)GPIO_BASE(5),
    (gpio_regs_t *)GPIO_BASE(6), (gpio_regs_t *)GPIO_BASE(7), (gpio_regs_t *)GPIO_BASE(8),
};

static void pin_af(stm32_pin_t p, uint8_t af)
{
    if (p.port != PORT_NONE) stm32_gpio_config(port_of(p), p.pin, GPIO_MODE_AF, af);
}

static void nvic_enable(uint8_t irq, uint8_t prio)
{
    NVIC_P->IPR[irq] = prio;
    NVIC_P->ISER[irq >> 5] = 1u << (irq & 31u);
}

/* ---- hal.h ---- */

/* ---- RAM use: the stack below hal_init's caller is painted, the peak read back ---- */

extern uint32_t _end_of_ram_use[], _estack[];
#define STACK_PAINT 0x5AC3A55Au
#define RAM_ORIGIN 0x20000000u

static void stack_paint(void)
{
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (volatile uint32_t *w = _end_of_ram_use; (uint32_t)(uintptr_t)w + 128u < sp; w++) *w = STACK_PAINT;
}

void hal_ram_usage(uint32_t *static_bytes, uint32_t *stack_peak_bytes)
{
    const volatile uint32_t *w = _end_of_ram_use;
    while (w < _estack && *w == STACK_PAINT) w++;
    uint32_t st = (uint32_t)(uintptr_t)_end_of_ram_use - RAM_ORIGIN;
#ifdef BOARD_PARAM_RAM_BYTES
    st -= (uint32_t)sizeof g_param_ram;  /* stands in for the flash sectors a real board uses: not counted */
#endif
    if (static_bytes) *static_bytes = st;
    if (stack_peak_bytes) *stack_peak_bytes = (uint32_t)((uintptr_t)_estack - (uintptr_t)w);
}

int hal_init(void)
{
    const board_cfg_t *cfg = &board_cfg;
    stack_paint();
    memset(&g_hal, 0, sizeof g_hal);

    g_hal.clock = stm32_clock_init(RCC_P, FLASH_P, PWR_P, &cfg->clock);
    RCC_P->AHB1ENR |= 0x1FFu;  /* GPIOA..GPIOI */
    stm32_timebase_init(&g_hal.time, SYSTICK_P, SCB_P, g_hal.clock.sysclk_hz);
    SCB_P->SHPR[11] = IRQ_PRIO_SYSTICK;  /* SysTick is exception 15 */

    g_hal.info.name = cfg->name;
    g_hal.info.mcu = cfg->mcu;
    g_hal.info.cpu_hz = g_hal.clock.sysclk_hz;
    g_hal.info.flags = cfg->flags;
    g_hal.info.n_esc = cfg->n_esc;
    memcpy(g_hal.info.imu_rot, cfg->imu_rot, sizeof g_hal.info.imu_rot);
    for (unsigned k = 0; k < HAL_UART_PORTS; k++)
        if (cfg->uart[k].usart) g_hal.info.uart_wired |= (uint8_t)(1u << k);
    g_hal.info.rc_sbus = cfg->rc_sbus;
    g_hal.info.mav_baud = cfg->mav_baud;

    if (g_fault_record.magic == FAULT_RECORD_MAGIC) g_hal.last_fault_pc = g_fault_record.pc;
    g_fault_record.magic = 0;

    if (cfg->led.port != PORT_NONE) {
        stm32_gpio_config(port_of(cfg->led), cfg->led.pin, GPIO_MODE_OUT, 0);
        hal_led_set(0, false);
    }

    /* motor pins low and quiet, buzzer off, link RX pulled up (board_pins.h) */
    stm32_board_pins_boot(cfg, kPorts);
    periph_clock_on(cfg->link_usart);
    stm32_uart_init(&g_hal.link, (usart_regs_t *)cfg->link_usart, pclk_of(cfg->link_usart), cfg->link_baud,
              &NVIC_P->ISPR[cfg->link_irq >> 5], 1u << (cfg->link_irq & 31u));
    nvic_enable(cfg->link_irq, IRQ_PRIO_LINK);
    if (cfg->link_sh_in && stm32_link_sh_open(&g_hal.sh, cfg->link_sh_in, cfg->link_sh_out))
        g_hal.info.flags |= HAL_BOARD_LINK_SEMIHOST;

    for (unsigned i = 0; i < cfg->n_esc; i++) periph_clock_on(cfg->esc[i].tim_base);  /* pins: hal_esc_config */

    int rc = HAL_OK;
    if (cfg->imu_spi) {
        periph_clock_on(cfg->imu_spi);
        pin_af(cfg->imu_sck, cfg->imu_af);
        pin_af(cfg->imu_miso, cfg->imu_af);
        pin_af(cfg->imu_mosi, cfg->imu_af);
        stm32_gpio_config(port_of(cfg->imu_cs), cfg->imu_cs.pin, GPIO_MODE_OUT, 0);
        stm32_gpio_write(port_of(cfg->imu_cs), cfg->imu_cs.pin, true);
        uint32_t pclk = pclk_of(cfg->imu_spi);
        g_hal.imu_dev.bus = &g_hal.imu_bus;
        g_hal.imu_dev.cs_port = port_of(cfg->imu_cs);
        g_hal.imu_dev.cs_pin = cfg->imu_cs.pin;
        g_hal.imu_dev.br_slow = stm32_spi_br_for(pclk, MPU_SPI_SLOW_HZ);
        g_hal.imu_dev.br_fast = stm32_spi_br_for(pclk, MPU_SPI_FAST_HZ);
        stm32_spi_init(&g_hal.imu_bus, (spi_regs_t *)cfg->imu_spi, g_hal.imu_dev.br_slow);
        rc = mpu6000_init(&g_hal.imu, &g_hal.imu_dev, cfg->imu_rot);
        if (cfg->imu_drdy_wired) {  /* INT is push-pull, active high, 50 us pulses (INT_PIN_CFG) */
            RCC_P->APB2ENR |= RCC_APB2ENR_SYSCFGEN;
            (void)RCC_P->APB2ENR;
            stm32_gpio_config(port_of(cfg->imu_drdy), cfg->imu_drdy.pin, GPIO_MODE_IN, 0);
            stm32_exti_rising((syscfg_regs_t *)SYSCFG_BASE, (exti_regs_t *)EXTI_BASE, cfg->imu_drdy.port,
                              cfg->imu_drdy.pin);
            nvic_enable(stm32_exti_irq(cfg->imu_drdy.pin), IRQ_PRIO_DSHOT);  /* the stamp must be prompt */
        }
    }

    if (cfg->vbat_adc) {
        periph_clock_on(cfg->vbat_adc);
        if (cfg->vbat_pin.port != PORT_NONE)
            stm32_gpio_config(port_of(cfg->vbat_pin), cfg->vbat_pin.pin, GPIO_MODE_ANALOG, 0);
        if (cfg->ibat_wired && cfg->ibat_pin.port != PORT_NONE)
            stm32_gpio_config(port_of(cfg->ibat_pin), cfg->ibat_pin.pin, GPIO_MODE_ANALOG, 0);
        stm32_adc_batt_init(&g_hal.vbat, (adc_regs_t *)cfg->vbat_adc, ADC_COMMON_P, cfg->vbat_channel,
                            cfg->vbat_scale_milli, cfg->ibat_wired ? cfg->ibat_channel : ADC_NO_CHANNEL,
                            cfg->ibat_offset_mv, cfg->ibat_scale_01mv_per_a);
    }

    pstore_cfg_t pc = {{cfg->param_addr[0], cfg->param_addr[1]},
                       {cfg->param_sector[0], cfg->param_sector[1]},
                       cfg->param_sector_bytes, cfg->param_in_ram};
#ifdef BOARD_PARAM_RAM_BYTES
    pc.addr[0] = (uintptr_t)g_param_ram[0];
    pc.addr[1] = (uintptr_t)g_param_ram[1];
#endif
    stm32_flash_set_timebase(&g_hal.time);
    pstore_init(&g_hal.params, &pc);

    cpu_irq_enable();
    return rc;
}

const hal_board_t *hal_board(void) { return &g_hal.info; }

uint32_t hal_time_us(void) { return stm32_timebase_us(&g_hal.time); }

uint32_t hal_cycles(void) { return stm32_timebase_cycles(&g_hal.time); }

void hal_spin(uint32_t iterations)
{
    if (iterations == 0) return;
    __asm__ volatile("1: subs %0, %0, #1\n\t"
                     "bne 1b\n\t"
                     : "+r"(iterations)::"cc");
}

void hal_delay_us(uint32_t us)
{
    uint32_t t0 = hal_time_us();
    /* also bounded by a loop count, in case SysTick is not running */
    uint64_t budget = (uint64_t)us * (g_hal.time.cycles_per_us ? g_hal.time.cycles_per_us : 16u);
    for (uint64_t i = 0; i < budget; i++)
        if (hal_time_us() - t0 >= us) return;
}

static dma_regs_t *dma_of(uint8_t n)
{
    return n == 1 ? (dma_regs_t *)DMA1_BASE : n == 2 ? (dma_regs_t *)DMA2_BASE : NULL;
}

static uint8_t dma_irq_of(uint8_t n, uint8_t stream)
{
    if (n == 1) return stream < 7 ? (uint8_t)(DMA1_Stream0_IRQn + stream) : (uint8_t)DMA1_Stream7_IRQn;
    return stream < 5 ? (uint8_t)(DMA2_Stream0_IRQn + stream) : (uint8_t)(DMA2_Stream5_IRQn + stream - 5);
}

static int esc_config_dshot(hal_esc_protocol_t proto, uint32_t rate_hz, unsigned n, bool bidir)
{
    const board_cfg_t *cfg = &board_cfg;
    stm32_dshot_hw_t hw[HAL_ESC_MAX];
    memset(hw, 0, sizeof hw);
    for (unsigned i = 0; i < n; i++) {
        const stm32_esc_pin_t *p = &cfg->esc[i];
        hw[i].tim = (tim_regs_t *)p->tim_base;
        hw[i].channel = p->channel;
        hw[i].advanced = p->tim_base == TIM1_BASE || p->tim_base == TIM8_BASE;
        hw[i].tim_clk_hz = timclk_of(p->tim_base);
        for (unsigned k = 0; k < ESC_BURST_MAX && cfg->esc_burst[k].tim_base; k++) {
            if (cfg->esc_burst[k].tim_base != p->tim_base) continue;
            hw[i].up_dma = dma_of(cfg->esc_burst[k].up_dma.dma);
            hw[i].up_stream = cfg->esc_burst[k].up_dma.stream;
            hw[i].up_chsel = cfg->esc_burst[k].up_dma.channel;
        }
        hw[i].cap_dma = dma_of(p->cap_dma.dma);
        hw[i].cap_stream = p->cap_dma.stream;
        hw[i].cap_chsel = p->cap_dma.channel;
    }
    RCC_P->AHB1ENR |= RCC_AHB1ENR_DMA1EN | RCC_AHB1ENR_DMA2EN;
    (void)RCC_P->AHB1ENR;
    stm32_esc_disarm(&g_hal.esc);
    int rc = stm32_dshot_config(&g_hal.dshot, hw, n, proto, rate_hz, bidir);
    if (rc != HAL_OK) return rc;
    stm32_board_pins_esc(cfg, kPorts, n);  /* the timers run: give them the pins */
    memset(&g_hal.esc, 0, sizeof g_hal.esc);  /* the fault path then puts CCR = 0 on every output */
    for (unsigned i = 0; i < n && bidir; i++) {
        stm32_gpio_pull_up(port_of(cfg->esc[i].pin), cfg->esc[i].pin.pin, true);  /* idle high while listening */
        for (unsigned k = 0; k < ESC_BURST_MAX && cfg->esc_burst[k].tim_base; k++)
            if (cfg->esc_burst[k].tim_base == cfg->esc[i].tim_base)
                nvic_enable(dma_irq_of(cfg->esc_burst[k].up_dma.dma, cfg->esc_burst[k].up_dma.stream), IRQ_PRIO_DSHOT);
    }
    return HAL_OK;
}

int hal_esc_config_flags(hal_esc_protocol_t proto, uint32_t rate_hz, unsigned n, uint32_t flags)
{
    const board_cfg_t *cfg = &board_cfg;
    if (n > cfg->n_esc || (flags & ~HAL_ESC_F_BIDIR)) return HAL_ERR_ARG;
    if (proto >= HAL_ESC_DSHOT150 && proto <= HAL_ESC_DSHOT600)
        return esc_config_dshot(proto, rate_hz, n, (flags & HAL_ESC_F_BIDIR) != 0);
    if (flags & HAL_ESC_F_BIDIR) return HAL_ERR_ARG;
    stm32_esc_hw_t hw[HAL_ESC_MAX];
    for (unsigned i = 0; i < n; i++) {
        hw[i].tim = (tim_regs_t *)cfg->esc[i].tim_base;
        hw[i].channel = cfg->esc[i].channel;
        hw[i].advanced = cfg->esc[i].tim_base == TIM1_BASE || cfg->esc[i].tim_base == TIM8_BASE;
        hw[i].tim_clk_hz = timclk_of(cfg->esc[i].tim_base);
    }
    stm32_dshot_stop(&g_hal.dshot);
    int rc = stm32_esc_config(&g_hal.esc, hw, n, proto, rate_hz);
    if (rc == HAL_OK) stm32_board_pins_esc(cfg, kPorts, n);  /* the timers run: give them the pins */
    return rc;
}

int hal_esc_config(hal_esc_protocol_t proto, uint32_t rate_hz, unsigned n)
{
    return hal_esc_config_flags(proto, rate_hz, n, 0);
}

int hal_esc_write_pulse_ns(const uint32_t *pulse_ns, unsigned n)
{
    return stm32_esc_write_ns(&g_hal.esc, pulse_ns, n);
}

int hal_esc_write_dshot(const uint16_t *frame, unsigned n)
{
    return stm32_dshot_write(&g_hal.dshot, frame, n);
}

int hal_esc_read_dshot_edges(unsigned i, hal_dshot_edges_t *e)
{
    return stm32_dshot_read_edges(&g_hal.dshot, i, e);
}

void hal_esc_disarm(void)
{
    if (g_hal.dshot.magic == DSHOT_MAGIC) stm32_dshot_disarm(&g_hal.dshot);
    else stm32_esc_disarm(&g_hal.esc);
}

int hal_imu_read(hal_imu_sample_t *s)
{
    if (!s) return HAL_ERR_ARG;
    if (!g_hal.imu.ok) return HAL_ERR_NODEV;
    uint32_t now = hal_time_us();
    int rc = mpu6000_read(&g_hal.imu, s);
    if (rc != HAL_OK) return rc;
    uint32_t t_edge;
    /* the data-ready edge's time when the line is wired, else the read's */
    s->t_us = board_cfg.imu_drdy_wired && stm32_edge_take(&g_hal.imu_drdy, &t_edge) ? t_edge : now;
    return rc;
}

float hal_battery_v(void)
{
    uint32_t mv;
    if (!board_cfg.vbat_adc || stm32_adc_vbat_poll(&g_hal.vbat, &mv) != 0)
        return __builtin_nanf("");  /* no divider, or no conversion finished yet: no data, not 0 V */
    return (float)mv * 0.001f;
}

float hal_battery_a(void)
{
    float a;
    if (!board_cfg.vbat_adc || stm32_adc_cur_poll(&g_hal.vbat, &a) != 0)
        return __builtin_nanf("");  /* no current sensor, or no current conversion finished yet */
    return a;
}

size_t hal_link_write(const uint8_t *buf, size_t n)
{
    if (g_hal.sh.ok) return stm32_link_sh_write(&g_hal.sh, buf, n);
    return stm32_uart_write(&g_hal.link, buf, n);
}

size_t hal_link_read(uint8_t *buf, size_t max)
{
    if (g_hal.sh.ok) return stm32_link_sh_read(&g_hal.sh, buf, max);
    return stm32_uart_read(&g_hal.link, buf, max);
}

size_t hal_link_write_polled(const uint8_t *buf, size_t n)
{
    if (g_hal.sh.ok) return stm32_link_sh_write(&g_hal.sh, buf, n);  /* a semihosting call is synchronous */
    uint32_t primask = cpu_irq_save();
    stm32_uart_write_polled((usart_regs_t *)board_cfg.link_usart, buf, n, 100000u);
    cpu_irq_restore(primask);
    return n;
}

int hal_param_load(void *buf, size_t len, size_t *len_out)
{
    return pstore_load(&g_hal.params, buf, len, len_out);
}

int hal_param_save(const void *buf, size_t len)
{
    if (len > HAL_PARAM_MAX_BYTES) return HAL_ERR_ARG;
    /* saves come only while disarmed; the outputs are put (again) to their disarmed
     * values, which the timers then hold on their own while the CPU waits on the erase */
    hal_esc_disarm();
    return pstore_save(&g_hal.params, buf, len);
}

void hal_watchdog_start(uint32_t timeout_ms) { (void)stm32_iwdg_start(IWDG_P, timeout_ms); }

void hal_watchdog_kick(void) { stm32_iwdg_kick(IWDG_P); }

void hal_led_set(unsigned led, bool on)
{
    if (led != 0 || board_cfg.led.port == PORT_NONE) return;
    stm32_gpio_write(port_of(board_cfg.led), board_cfg.led.pin, on != board_cfg.led_active_low);
}

void hal_idle(void) { cpu_wfi(); }

uint32_t hal_last_fault_pc(void) { return g_hal.last_fault_pc; }

int hal_fault_test(void)
{
    __asm__ volatile("udf #0");  /* UsageFault UNDEFINSTR, escalated to HardFault */
    return HAL_OK;
}

/* ---- interrupt vectors ---- */

void SysTick_Handler(void) { stm32_timebase_tick(&g_hal.time); }

static void exti_irq(void)
{
    if (board_cfg.imu_drdy_wired && stm32_exti_take((exti_regs_t *)EXTI_BASE, board_cfg.imu_drdy.pin))
        stm32_edge_stamp(&g_hal.imu_drdy, hal_time_us());
}

void EXTI0_IRQHandler(void) { exti_irq(); }
void EXTI1_IRQHandler(void) { exti_irq(); }
void EXTI2_IRQHandler(void) { exti_irq(); }
void EXTI3_IRQHandler(void) { exti_irq(); }
void EXTI4_IRQHandler(void) { exti_irq(); }
void EXTI9_5_IRQHandler(void) { exti_irq(); }
void EXTI15_10_IRQHandler(void) { exti_irq(); }

/* ---- serial ports next to the link (RC receiver, MAVLink) ---- */

int hal_uart_config(unsigned port, uint32_t baud, uint32_t flags)
{
    if (port >= HAL_UART_PORTS || baud == 0 || (flags & ~(HAL_UART_F_8E2 | HAL_UART_F_INVERTED))) return HAL_ERR_ARG;
    const stm32_uart_port_cfg_t *c = &board_cfg.uart[port];
    if (!c->usart) return HAL_ERR_UNSUPPORTED;
    /* the F405 USART cannot invert: the board's inverter does it; QEMU's serial carries bytes, not levels */
    bool invert = (flags & HAL_UART_F_INVERTED) != 0;
    if (invert && !c->inverter_wired && !(board_cfg.flags & HAL_BOARD_EMULATED)) return HAL_ERR_UNSUPPORTED;
    NVIC_P->ICER[c->irq >> 5] = 1u << (c->irq & 31u);  /* no interrupt while the port is rebuilt */
    periph_clock_on(c->usart);
    pin_af(c->rx, c->af);
    if (c->rx.port != PORT_NONE) stm32_gpio_pull(port_of(c->rx), c->rx.pin, GPIO_PULL_UP);  /* idle high when unplugged */
    pin_af(c->tx, c->af);
    if (c->inverter_wired) {
        stm32_gpio_config(port_of(c->inverter), c->inverter.pin, GPIO_MODE_OUT, 0);
        stm32_gpio_write(port_of(c->inverter), c->inverter.pin, invert == c->inverter_on_high);
    }
    stm32_uart_ts_init(&g_hal.uart[port], (usart_regs_t *)c->usart, pclk_of(c->usart), baud,
                       (flags & HAL_UART_F_8E2) ? STM32_UART_8E2 : STM32_UART_8N1, hal_time_us,
                       &NVIC_P->ISPR[c->irq >> 5], 1u << (c->irq & 31u));
    g_hal.uart_byte_ns[port] = (uint32_t)(((flags & HAL_UART_F_8E2) ? 12ull : 10ull) * 1000000000ull / baud);
    nvic_enable(c->irq, IRQ_PRIO_LINK);
    return HAL_OK;
}

uint32_t hal_uart_byte_ns(unsigned port) { return port < HAL_UART_PORTS ? g_hal.uart_byte_ns[port] : 0u; }

size_t hal_uart_rx(unsigned port, uint8_t *buf, size_t max, uint32_t *t_us)
{
    if (port >= HAL_UART_PORTS || !buf || !t_us || !g_hal.uart_byte_ns[port]) return 0;
    /* back to back: within 1.5 byte times of the one before (interrupt latency jitters the stamps) */
    uint32_t gap_us = (g_hal.uart_byte_ns[port] * 3u / 2u + 999u) / 1000u;
    return stm32_uart_ts_read_run(&g_hal.uart[port], buf, max, t_us, gap_us);
}

size_t hal_uart_tx(unsigned port, const uint8_t *buf, size_t n)
{
    return port < HAL_UART_PORTS && buf ? stm32_uart_ts_write(&g_hal.uart[port], buf, n) : 0;
}

static void link_irq(uint32_t base)
{
    if (board_cfg.link_usart == base) stm32_uart_irq(&g_hal.link);
    for (unsigned k = 0; k < HAL_UART_PORTS; k++)
        if (board_cfg.uart[k].usart == base && g_hal.uart[k].regs) stm32_uart_ts_irq(&g_hal.uart[k]);
}

void USART1_IRQHandler(void) { link_irq(USART1_BASE); }
void USART2_IRQHandler(void) { link_irq(USART2_BASE); }
void USART3_IRQHandler(void) { link_irq(USART3_BASE); }
void UART4_IRQHandler(void) { link_irq(UART4_BASE); }
void UART5_IRQHandler(void) { link_irq(UART5_BASE); }
void USART6_IRQHandler(void) { link_irq(USART6_BASE); }

/* DShot burst streams: transfer complete -> reply capture (bidirectional only). */
#define DMA_IRQ(n, s) \
    void DMA##n##_Stream##s##_IRQHandler(void) { stm32_dshot_dma_irq(&g_hal.dshot, (dma_regs_t *)DMA##n##_BASE, s); }
DMA_IRQ(1, 0) DMA_IRQ(1, 1) DMA_IRQ(1, 2) DMA_IRQ(1, 3) DMA_IRQ(1, 4) DMA_IRQ(1, 5) DMA_IRQ(1, 6) DMA_IRQ(1, 7)
DMA_IRQ(2, 0) DMA_IRQ(2, 1) DMA_IRQ(2, 2) DMA_IRQ(2, 3) DMA_IRQ(2, 4) DMA_IRQ(2, 5) DMA_IRQ(2, 6) DMA_IRQ(2, 7)
