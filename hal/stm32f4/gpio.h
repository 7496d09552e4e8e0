/* hal/stm32f4/gpio.h - pin set-up and output (RM0090 section 8). */
#ifndef HAL_STM32F4_GPIO_H
#define HAL_STM32F4_GPIO_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/stm32f4/regs.h"

typedef enum { GPIO_MODE_IN = 0, GPIO_MODE_OUT = 1, GPIO_MODE_AF = 2, GPIO_MODE_ANALOG = 3 } stm32_gpio_mode_t;

/* Configure pin (0..15) of port regs: mode, alternate function (AF mode only),
 * push-pull, very high speed for AF (timer/SPI/USART edges), no pull. */
void stm32_gpio_config(gpio_regs_t *port, uint8_t pin, stm32_gpio_mode_t mode, uint8_t af);
/* Pull-up (true) or no pull (false) on pin, any mode (e.g. a bidirectional-DShot line while it listens). */
void stm32_gpio_pull_up(gpio_regs_t *port, uint8_t pin, bool up);
typedef enum { GPIO_PULL_NONE = 0, GPIO_PULL_UP = 1, GPIO_PULL_DOWN = 2 } stm32_gpio_pull_t;  /* PUPDRy */
/* Pull-up, pull-down or none on pin, any mode. */
void stm32_gpio_pull(gpio_regs_t *port, uint8_t pin, stm32_gpio_pull_t pull);
/* Drive an output pin high or low (atomic, through BSRR). */
void stm32_gpio_write(gpio_regs_t *port, uint8_t pin, bool high);

#endif
