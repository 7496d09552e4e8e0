/* hal/stm32f4/gpio.c - pin set-up and output (RM0090 section 8.4). */
#include "hal/stm32f4/gpio.h"

void stm32_gpio_config(gpio_regs_t *port, uint8_t pin, stm32_gpio_mode_t mode, uint8_t af)
{
    if (pin > 15) return;
    uint32_t two = 2u * pin;
    if (mode == GPIO_MODE_AF) {
        uint32_t idx = pin >> 3, sh = 4u * (pin & 7u);
        port->AFR[idx] = (port->AFR[idx] & ~(0xFu << sh)) | ((uint32_t)(af & 0xFu) << sh);
    }
    port->OTYPER &= ~(1u << pin);
    port->OSPEEDR = (port->OSPEEDR & ~(3u << two)) | ((mode == GPIO_MODE_AF ? 3u : 1u) << two);
    port->PUPDR &= ~(3u << two);
    port->MODER = (port->MODER & ~(3u << two)) | ((uint32_t)mode << two);
}

void stm32_gpio_pull_up(gpio_regs_t *port, uint8_t pin, bool up)
{
    if (pin > 15) return;
    uint32_t two = 2u * pin;
    port->PUPDR = (port->PUPDR & ~(3u << two)) | ((up ? 1u : 0u) << two);  /* PUPDRy = 01: pull-up */
}

void stm32_gpio_pull(gpio_regs_t *port, uint8_t pin, stm32_gpio_pull_t pull)
{
    if (pin > 15) return;
    uint32_t two = 2u * pin;
    port->PUPDR = (port->PUPDR & ~(3u << two)) | ((uint32_t)pull << two);
}

void stm32_gpio_write(gpio_regs_t *port, uint8_t pin, bool high)
{
    if (pin > 15) return;
    port->BSRR = high ? (1u << pin) : (1u << (pin + 16u));
}
