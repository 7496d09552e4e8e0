/* tests/bench/alloc_m4/probe.h - what every QEMU icount probe (alloc_m4, fc_m4,
 * loop_m4, rc_m4) shares: the SysTick registers it counts with (ARMv7-M ARM
 * B3.3) and one "label value" line out over semihosting (start.c's sh_puts). */
#ifndef TESTS_BENCH_PROBE_H
#define TESTS_BENCH_PROBE_H

#include <stdint.h>

void sh_puts(const char *s);
#define SYST_CSR (*(volatile uint32_t *)0xE000E010)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018)

/* "label" followed by v in decimal and a newline */
static inline void put_u(const char *label, uint32_t v)
{
    char b[80];
    int n = 0;
    while (*label && n < 60) b[n++] = *label++;
    char t[12];
    int k = 0;
    do { t[k++] = (char)('0' + v % 10); v /= 10; } while (v);
    while (k) b[n++] = t[--k];
    b[n++] = '\n';
    b[n] = 0;
    sh_puts(b);
}

#endif
