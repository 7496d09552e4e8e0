/* hal/stm32f4/board_pins.c - boot state of the motor, buzzer and link pins (see board_pins.h). */
#include "hal/stm32f4/board_pins.h"

#include "hal/stm32f4/gpio.h"

static gpio_regs_t *port(gpio_regs_t *const ports[BOARD_PORTS], stm32_pin_t p)
{
    return p.port < BOARD_PORTS ? ports[p.port] : NULL;
}

/* input with a pull-down: the line reads low and nothing drives it */
static void park_low(gpio_regs_t *g, uint8_t pin)
{
    stm32_gpio_config(g, pin, GPIO_MODE_IN, 0);
    stm32_gpio_pull(g, pin, GPIO_PULL_DOWN);
}

void stm32_board_pins_boot(const board_cfg_t *cfg, gpio_regs_t *const ports[BOARD_PORTS])
{
    for (unsigned i = 0; i < cfg->n_esc; i++) {
        gpio_regs_t *g = port(ports, cfg->esc[i].pin);
        if (g) park_low(g, cfg->esc[i].pin.pin);
    }
    if (cfg->buzzer_wired) {
        gpio_regs_t *g = port(ports, cfg->buzzer);
        if (g) {
            stm32_gpio_write(g, cfg->buzzer.pin, !cfg->buzzer_on_high);  /* the level first, then drive it */
            stm32_gpio_config(g, cfg->buzzer.pin, GPIO_MODE_OUT, 0);
        }
    }
    gpio_regs_t *rx = port(ports, cfg->link_rx);
    if (rx) {
        stm32_gpio_config(rx, cfg->link_rx.pin, GPIO_MODE_AF, cfg->link_af);
        stm32_gpio_pull(rx, cfg->link_rx.pin, GPIO_PULL_UP);
    }
    gpio_regs_t *tx = port(ports, cfg->link_tx);
    if (tx) stm32_gpio_config(tx, cfg->link_tx.pin, GPIO_MODE_AF, cfg->link_af);
}

void stm32_board_pins_esc(const board_cfg_t *cfg, gpio_regs_t *const ports[BOARD_PORTS], unsigned n)
{
    for (unsigned i = 0; i < cfg->n_esc; i++) {
        gpio_regs_t *g = port(ports, cfg->esc[i].pin);
        if (!g) continue;
        if (i < n) {
            stm32_gpio_config(g, cfg->esc[i].pin.pin, GPIO_MODE_AF, cfg->esc[i].af);
            stm32_gpio_pull(g, cfg->esc[i].pin.pin, GPIO_PULL_DOWN);  /* low while the timer is between frames */
        } else {
            park_low(g, cfg->esc[i].pin.pin);
        }
    }
}
