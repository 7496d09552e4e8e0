/* hal/stm32f4/udiv64.c - 64-bit unsigned division by shift and subtract (udiv64.h). */
#include "hal/stm32f4/udiv64.h"

uint64_t stm32_udiv64(uint64_t n, uint64_t d)
{
    if (d == 0) return UINT64_MAX;
    if ((n >> 32) == 0 && (d >> 32) == 0) return (uint32_t)n / (uint32_t)d; /* one UDIV */
    uint64_t q = 0, r = 0;
    for (int b = 63; b >= 0; b--) {
        r = (r << 1) | ((n >> b) & 1u);
        if (r >= d) {
            r -= d;
            q |= (uint64_t)1 << b;
        }
    }
    return q;
}
