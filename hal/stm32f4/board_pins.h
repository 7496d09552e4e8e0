/* hal/stm32f4/board_pins.h - what each pin of a board does from reset until its driver takes it.
 *
 * At boot (before any driver): the motor pins are inputs with pull-downs, so
 * an ESC sees a steady low, no pulses, until hal_esc_config gives the pins to
 * their timers (ESCs pick their input protocol once, at power-up, from what
 * they see first: Betaflight and ArduPilot keep the lines low the same way);
 * the buzzer is driven off; the link's RX has a pull-up (a UART line idles
 * high; a floating input reads noise as bytes). hal_stm32f4.c calls these
 * with the GPIO ports; a host test calls them with register models. */
#ifndef HAL_STM32F4_BOARD_PINS_H
#define HAL_STM32F4_BOARD_PINS_H

#include "hal/stm32f4/board_cfg.h"
#include "hal/stm32f4/regs.h"

#define BOARD_PORTS 9   /* GPIOA .. GPIOI */

/* The boot state of the motor, buzzer and link pins. */
void stm32_board_pins_boot(const board_cfg_t *cfg, gpio_regs_t *const ports[BOARD_PORTS]);
/* Outputs 0..n-1 to their timers (alternate function), the rest parked low again. */
void stm32_board_pins_esc(const board_cfg_t *cfg, gpio_regs_t *const ports[BOARD_PORTS], unsigned n);

#endif
