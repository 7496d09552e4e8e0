/* tests/test_hal_pins.c - the Omnibus F4's pins from boot until the ESC protocol is known
 * (hal/stm32f4/board_pins.c with hal/boards/omnibusf4.h) against GPIO register models.
 *
 * Truths: RM0090 8.4: MODER 2 bits a pin (00 input, 01 output, 10 alternate
 * function), PUPDR 2 bits (01 pull-up, 10 pull-down), AFRL/AFRH 4 bits,
 * BSRR low half sets, high half resets. The Omnibus F4's motor pins S1..S6
 * are PB0 PB1 PA3 PA2 PA1 PA8 (TIM3 CH3/CH4 AF2, TIM2 CH4/CH3 AF1, TIM5 CH2
 * AF2, TIM1 CH1 AF1), the buzzer PB4 sounds at high (Betaflight OMNIBUSF4
 * BEEPER PB4 + BEEPER_INVERTED), the link is USART3 on PB10 (TX) / PB11 (RX),
 * AF7 (Betaflight's OMNIBUSF4 target; RM0090 / DS8626 alternate functions). */
#include "hal/stm32f4/board_pins.c"
#include "hal/stm32f4/gpio.c"
#include "hal/boards/omnibusf4.h"
#include "tests/harness.h"

static gpio_regs_t G[BOARD_PORTS];
static gpio_regs_t *const P[BOARD_PORTS] = {&G[0], &G[1], &G[2], &G[3], &G[4], &G[5], &G[6], &G[7], &G[8]};

static unsigned moder(int port, int pin) { return (G[port].MODER >> (2 * pin)) & 3u; }
static unsigned pupdr(int port, int pin) { return (G[port].PUPDR >> (2 * pin)) & 3u; }
static unsigned afr(int port, int pin) { return (G[port].AFR[pin >> 3] >> (4 * (pin & 7))) & 0xFu; }

enum { A = 0, B = 1 };
static const struct { int port, pin, af; } kMotors[6] = {{B, 0, 2}, {B, 1, 2}, {A, 3, 1}, {A, 2, 1}, {A, 1, 2}, {A, 8, 1}};

static void power_on(void)
{
    memset(G, 0, sizeof G);
    /* reset values (RM0090 8.4.1, 8.4.4): port A's PA13-15 and port B's PB3/PB4 are debug pins, the rest inputs */
    G[A].MODER = 0xA8000000u;
    G[A].PUPDR = 0x64000000u;
    G[B].MODER = 0x00000280u;
    G[B].PUPDR = 0x00000100u;
}

TEST(motor_pins_low_and_silent_at_boot)
{
    power_on();
    stm32_board_pins_boot(&board_cfg, P);
    for (int i = 0; i < 6; i++) {
        CHECK(moder(kMotors[i].port, kMotors[i].pin) == 0, "S%d: input (no timer drives it): %u", i + 1,
              moder(kMotors[i].port, kMotors[i].pin));
        CHECK(pupdr(kMotors[i].port, kMotors[i].pin) == 2, "S%d: pulled down", i + 1);
    }
}

TEST(buzzer_off_and_link_rx_pulled_up)
{
    power_on();
    stm32_board_pins_boot(&board_cfg, P);
    CHECK(moder(B, 4) == 1, "PB4 an output (it resets as NJTRST, pulled up: the buzzer would sound)");
    CHECK(G[B].BSRR == (1u << (4 + 16)), "PB4 driven low (BSRR reset bit 20), written before the mode switch");
    CHECK(moder(B, 11) == 2 && afr(B, 11) == 7 && pupdr(B, 11) == 1, "PB11 USART3_RX: AF7 with a pull-up");
    CHECK(moder(B, 10) == 2 && afr(B, 10) == 7, "PB10 USART3_TX: AF7");
}

TEST(hal_esc_config_gives_the_pins_to_their_timers)
{
    power_on();
    stm32_board_pins_boot(&board_cfg, P);
    stm32_board_pins_esc(&board_cfg, P, 4);
    for (int i = 0; i < 6; i++) {
        int port = kMotors[i].port, pin = kMotors[i].pin;
        if (i < 4) {
            CHECK(moder(port, pin) == 2 && afr(port, pin) == (unsigned)kMotors[i].af,
                  "S%d: AF%d for its timer (moder %u af %u)", i + 1, kMotors[i].af, moder(port, pin), afr(port, pin));
            CHECK(pupdr(port, pin) == 2, "S%d: still pulled down", i + 1);
        } else {
            CHECK(moder(port, pin) == 0 && pupdr(port, pin) == 2, "S%d unused: stays an input pulled down", i + 1);
        }
    }
    stm32_board_pins_esc(&board_cfg, P, 2);  /* a smaller airframe: the others go back to parked */
    CHECK(moder(A, 3) == 0 && moder(A, 2) == 0 && moder(B, 1) == 2, "S3, S4 parked again, S2 still driven");
    CHECK(moder(B, 4) == 1, "the buzzer untouched");
}

TEST(gpio_pull_bits)
{
    memset(G, 0, sizeof G);
    stm32_gpio_pull(&G[2], 15, GPIO_PULL_DOWN);
    CHECK(G[2].PUPDR == 0x80000000u, "PC15 pull-down: PUPDR15 = 10");
    stm32_gpio_pull(&G[2], 15, GPIO_PULL_UP);
    CHECK(G[2].PUPDR == 0x40000000u, "pull-up: 01");
    stm32_gpio_pull(&G[2], 15, GPIO_PULL_NONE);
    stm32_gpio_pull(&G[2], 16, GPIO_PULL_UP);
    CHECK(G[2].PUPDR == 0, "none; pin 16 ignored");
}

int main(void)
{
    RUN(motor_pins_low_and_silent_at_boot);
    RUN(buzzer_off_and_link_rx_pulled_up);
    RUN(hal_esc_config_gives_the_pins_to_their_timers);
    RUN(gpio_pull_bits);
    TEST_MAIN_END();
}
