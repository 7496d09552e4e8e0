/* tests/test_hal_dshot.c - DShot by timer + DMA burst (hal/stm32f4/dshot_timer.c) against fake
 * timer and DMA blocks; every register write is recorded and compared with the sequence below.
 *
 * Truths worked by hand from RM0090 and the DShot spec (mixer/dshot.h layout):
 * - DShot600 on an 84 MHz timer: T = 84e6 / 600e3 = 140 ticks (ARR 139); a 0
 *   bit is high for 0.375 T = 52.5 -> 53 ticks (half up), a 1 for 0.75 T = 105;
 *   on TIM1 (168 MHz) T = 280, 105 / 210. Reply bit 0.8 T = 112 ticks.
 * - Burst: TIMx_DCR DBA = CCR1's word offset 0x34 / 4 = 13 plus the first
 *   channel, DBL = channels - 1; the UP stream moves 18 rows x channels words.
 * - Stream flags sit at bit 0, 6, 16, 22 of LISR/HISR for stream x & 3;
 *   DMA1 stream 2 -> LIFCR 0x3D << 16.
 * - SxCR: CHSEL 27:25, DIR 7:6 (01 memory-to-peripheral), MINC 10, PSIZE 12:11
 *   and MSIZE 14:13 (10 word, 01 half-word), PL 17:16, TCIE 4, TEIE 2, EN 0.
 *   TIM3 burst on DMA1 stream 2 channel 5: 5<<25 | 1<<6 | 1<<10 | 2<<11 |
 *   2<<13 | 3<<16 = 0x0A035440; capture: 5<<25 | 1<<10 | 1<<11 | 1<<13 |
 *   2<<16 = 0x0A022C00.
 * - Frames (value << 5 | t << 4 | checksum, checksum = XOR of the three
 *   nibbles of value << 1 | t): 1046 -> 0x82C | 6 = 0x82C6; 48 -> 0x0606;
 *   2047 + telemetry -> 0xFFFF; 1000 -> 0x7D0A; bidirectional 1046 -> 0x82C9.
 * - Reply for an electrical period of 1000 us: 500 << 1, value 0x3F4, checksum
 *   ~(3 ^ F ^ 4) = 7, GCR 13 0F 1D 17 -> line (start bit first)
 *   0 111 0 11 0 1 0 1 0 1 0 0 1 0 0 1 0 1 (levels from gcr bit k = line bit k
 *   ^ line bit k+1); eRPM = 60e6 / 1000 = 60000. */
#include <stdint.h>

typedef struct {
    volatile uint32_t *reg;
    uint32_t val;
} wr_t;
static wr_t g_log[2048];
static unsigned g_nlog;
static void trace_wr(volatile uint32_t *reg, uint32_t val)
{
    if (g_nlog < sizeof g_log / sizeof g_log[0]) g_log[g_nlog++] = (wr_t){reg, val};
    *reg = val;
}
#define DSHOT_WR(reg, val) trace_wr(&(reg), (val))

#include "hal/stm32f4/dshot_timer.c"
#include "hal/stm32f4/udiv64.c"
#include "mixer/dshot_reply.h"
#include "tests/harness.h"

static tim_regs_t T3, T2, T5, T1, T4;
static dma_regs_t D1, D2;
static stm32_dshot_t g_d;

static void reset_fakes(void)
{
    memset(&T3, 0, sizeof T3);
    memset(&T2, 0, sizeof T2);
    memset(&T5, 0, sizeof T5);
    memset(&T1, 0, sizeof T1);
    memset(&T4, 0, sizeof T4);
    memset(&D1, 0, sizeof D1);
    memset(&D2, 0, sizeof D2);
    memset(&g_d, 0, sizeof g_d);
    g_nlog = 0;
}

static uint32_t A(volatile const void *p) { return (uint32_t)(uintptr_t)p; }

/* The omnibusf4 motor map (hal/boards/omnibusf4.h), 84 MHz APB1 timers, TIM1 at 168 MHz. */
static void omnibus_hw(stm32_dshot_hw_t hw[6])
{
    memset(hw, 0, 6 * sizeof hw[0]);
    const stm32_dshot_hw_t h[6] = {
        {&T3, 2, false, 84000000u, &D1, 2, 5, &D1, 7, 5},
        {&T3, 3, false, 84000000u, &D1, 2, 5, &D1, 2, 5},
        {&T2, 3, false, 84000000u, &D1, 1, 3, &D1, 6, 3},
        {&T2, 2, false, 84000000u, &D1, 1, 3, &D1, 1, 3},
        {&T5, 1, false, 84000000u, &D1, 0, 6, &D1, 4, 6},
        {&T1, 0, true, 168000000u, &D2, 5, 6, &D2, 1, 6},
    };
    memcpy(hw, h, sizeof h);
}

/* What the DMA engine does at the end of a transfer: EN cleared, NDTR 0, TCIF set. */
static void dma_finish(dma_regs_t *dma, unsigned s)
{
    dma->S[s].CR &= ~DMA_SxCR_EN;
    dma->S[s].NDTR = 0;
    if (s < 4) dma->LISR |= DMA_FLAG_TCIF << flag_shift(s);
    else dma->HISR |= DMA_FLAG_TCIF << flag_shift(s);
}

/* IFCR writes clear flags (the fake's registers do not do it by themselves). */
static void dma_apply_ifcr(dma_regs_t *dma)
{
    dma->LISR &= ~dma->LIFCR;
    dma->HISR &= ~dma->HIFCR;
    dma->LIFCR = dma->HIFCR = 0;
}

static int log_equals(unsigned from, const wr_t *want, unsigned n, const char *what)
{
    if (g_nlog - from < n) {
        printf("    %s: %u writes, %u expected\n", what, g_nlog - from, n);
        return 0;
    }
    for (unsigned i = 0; i < n; i++) {
        if (g_log[from + i].reg != want[i].reg || g_log[from + i].val != want[i].val) {
            printf("    %s: write %u: got 0x%08X (reg %p), want 0x%08X (reg %p)\n", what, i, g_log[from + i].val,
                   (void *)g_log[from + i].reg, want[i].val, (void *)want[i].reg);
            return 0;
        }
    }
    return 1;
}

static int log_has(unsigned from, volatile uint32_t *reg, uint32_t val)
{
    for (unsigned i = from; i < g_nlog; i++)
        if (g_log[i].reg == reg && g_log[i].val == val) return 1;
    return 0;
}

/* Compare value of bit r (0 = MSB) of frame: T1H for a 1, T0H for a 0; trailing rows 0. */
static uint32_t want_slot(uint16_t frame, unsigned r, uint32_t t0h, uint32_t t1h)
{
    if (r >= 16) return 0;
    return (frame >> (15 - r)) & 1u ? t1h : t0h;
}

static int buffer_is(const stm32_dshot_timer_t *t, unsigned slot, uint16_t frame, uint32_t t0h, uint32_t t1h)
{
    const uint32_t *buf = g_d.buf[t - g_d.t];
    for (unsigned r = 0; r < DSHOT_DMA_LEN; r++)
        if (buf[r * t->n_slots + slot] != want_slot(frame, r, t0h, t1h)) {
            printf("    slot %u row %u: %u, want %u\n", slot, r, buf[r * t->n_slots + slot], want_slot(frame, r, t0h, t1h));
            return 0;
        }
    return 1;
}

TEST(frames_by_hand_match_the_mixer)
{
    /* the HAL sends the frames it is given; the vectors used below are what the mixer builds */
    CHECK(dshot_frame(1046, 0, 0) == 0x82C6 && dshot_frame(48, 0, 0) == 0x0606 && dshot_frame(2047, 1, 0) == 0xFFFF &&
              dshot_frame(1000, 0, 0) == 0x7D0A && dshot_frame(1046, 0, 1) == 0x82C9 && dshot_frame(0, 0, 1) == 0x000F,
          "hand-worked frames");
}

TEST(rates_by_hand)
{
    /* plain: 19 bit periods (one to the first update, 16 bits, 2 idle rows): 600e3 / 19 = 31578.9 */
    CHECK(stm32_dshot_max_rate_hz(HAL_ESC_DSHOT600, false) == 31578, "%u", stm32_dshot_max_rate_hz(HAL_ESC_DSHOT600, false));
    CHECK(stm32_dshot_max_rate_hz(HAL_ESC_DSHOT150, false) == 7894, "%u", stm32_dshot_max_rate_hz(HAL_ESC_DSHOT150, false));
    /* bidirectional: + 40 us turnaround + 23 reply bits of 0.8 T: 31.667 + 40 + 30.667 us -> 9771.99 Hz */
    CHECK(stm32_dshot_max_rate_hz(HAL_ESC_DSHOT600, true) == 9771, "%u", stm32_dshot_max_rate_hz(HAL_ESC_DSHOT600, true));
    /* DShot300: 63.33 + 40 + 61.33 us = 164.67 us -> 6072 Hz */
    CHECK(stm32_dshot_max_rate_hz(HAL_ESC_DSHOT300, true) == 6072, "%u", stm32_dshot_max_rate_hz(HAL_ESC_DSHOT300, true));
    CHECK(stm32_dshot_max_rate_hz(HAL_ESC_PWM, false) == 0, "not DShot");
}

TEST(config_registers_omnibus)
{
    reset_fakes();
    stm32_dshot_hw_t hw[6];
    omnibus_hw(hw);
    CHECK(stm32_dshot_config(&g_d, hw, 6, HAL_ESC_DSHOT600, 8000, false) == HAL_OK, "config");
    CHECK(g_d.n_timers == 4, "four timers");
    CHECK(T3.PSC == 0 && T3.ARR == 139 && T1.ARR == 279, "T = 140 / 280 ticks: ARR %u %u", T3.ARR, T1.ARR);
    CHECK(T3.CCMR2 == 0x6868u && T3.CCMR1 == 0, "TIM3 CH3+CH4 PWM mode 1 with preload: 0x%X", T3.CCMR2);
    CHECK(T3.CCER == 0x1100u, "CC3E CC4E, active high: 0x%X", T3.CCER);
    CHECK(T3.DCR == 0x10Fu, "DBA 13 + 2 (CCR3), DBL 1 (two transfers): 0x%X", T3.DCR);
    CHECK(T2.DCR == 0x10Fu && T2.CCMR2 == 0x6868u, "TIM2 CH3..CH4 burst");
    CHECK(T5.DCR == 0x00Eu && T5.CCMR1 == 0x6800u && T5.CCER == 0x10u, "TIM5 CH2 alone: DBA 14, DBL 0");
    CHECK(T1.DCR == 0x00Du && T1.CCMR1 == 0x68u && (T1.BDTR & TIM_BDTR_MOE), "TIM1 CH1 with MOE");
    CHECK(T3.CR1 == 0x81u && T3.EGR == 1u && T3.DIER == 0 && T3.CCR[2] == 0 && T3.CCR[3] == 0,
          "running, preloads loaded, no DMA request yet, lines idle");
    /* TIM2: CH3 (S4, output 3) is slot 0, CH4 (S3, output 2) slot 1 */
    CHECK(g_d.t[1].first_ch == 2 && g_d.t[1].slot_out[0] == 3 && g_d.t[1].slot_out[1] == 2, "TIM2 slots");
    CHECK(g_d.t[0].timing.t0h_ticks == 53 && g_d.t[0].timing.t1h_ticks == 105 && g_d.t[3].timing.t1h_ticks == 210,
          "bit timing");
}

TEST(write_sequence_and_buffers)
{
    reset_fakes();
    stm32_dshot_hw_t hw[6];
    omnibus_hw(hw);
    CHECK(stm32_dshot_config(&g_d, hw, 6, HAL_ESC_DSHOT600, 8000, false) == HAL_OK, "config");
    T3.DIER = 0;
    const uint16_t f[6] = {0x82C6, 0x0606, 0xFFFF, 0x7D0A, 0x0000, 0x82C6};
    unsigned from = g_nlog;
    CHECK(stm32_dshot_write(&g_d, f, 6) == HAL_OK, "write");
    const uint32_t cr = 0x0A035440u;
    const wr_t want[] = {
        {&T3.DIER, 0},
        {&D1.LIFCR, 0x3Du << 16},
        {&D1.S[2].PAR, A(&T3.DMAR)},
        {&D1.S[2].M0AR, A(g_d.buf[0])},
        {&D1.S[2].NDTR, 36},
        {&D1.S[2].FCR, 0},
        {&D1.S[2].CR, cr},
        {&D1.S[2].CR, cr | 1u},
        {&T3.DIER, TIM_DIER_UDE},
    };
    CHECK(log_equals(from, want, sizeof want / sizeof want[0], "TIM3 burst start"), "TIM3 sequence");
    CHECK(buffer_is(&g_d.t[0], 0, 0x82C6, 53, 105) && buffer_is(&g_d.t[0], 1, 0x0606, 53, 105), "TIM3 rows");
    /* TIM2: slot 0 = CH3 = output 3, slot 1 = CH4 = output 2 */
    CHECK(buffer_is(&g_d.t[1], 0, 0x7D0A, 53, 105) && buffer_is(&g_d.t[1], 1, 0xFFFF, 53, 105), "TIM2 rows");
    CHECK(buffer_is(&g_d.t[2], 0, 0x0000, 53, 105), "TIM5 row: all zeros are 53 ticks");
    CHECK(buffer_is(&g_d.t[3], 0, 0x82C6, 105, 210), "TIM1 at 168 MHz");
    CHECK(D1.S[1].NDTR == 36 && log_has(from, &D1.LIFCR, 0x3Du << 6) && D1.S[1].PAR == A(&T2.DMAR), "TIM2 on DMA1 stream 1");
    CHECK(D1.S[0].NDTR == 18 && D1.S[0].CR == (0x0C035441u), "TIM5 on DMA1 stream 0 channel 6: 0x%X", D1.S[0].CR);
    CHECK(D2.S[5].NDTR == 18 && log_has(from, &D2.HIFCR, 0x3Du << 6) && D2.S[5].CR == 0x0C035441u, "TIM1 on DMA2 stream 5");

    /* still sending: refused, nothing written, frames kept */
    from = g_nlog;
    const uint16_t g[6] = {1, 2, 3, 4, 5, 6};
    CHECK(stm32_dshot_write(&g_d, g, 6) == HAL_ERR_BUSY && g_nlog == from, "busy while a burst runs");
    CHECK(g_d.out[0].frame == 0x82C6, "frame kept");
    dma_finish(&D1, 2);
    dma_finish(&D1, 1);
    dma_finish(&D1, 0);
    CHECK(stm32_dshot_write(&g_d, g, 6) == HAL_ERR_BUSY, "one timer still running");
    dma_finish(&D2, 5);
    /* fewer frames: outputs 2.. resend theirs */
    const uint16_t h[2] = {0x7D0A, 0x82C6};
    CHECK(stm32_dshot_write(&g_d, h, 2) == HAL_OK, "write after the bursts ended");
    CHECK(buffer_is(&g_d.t[0], 0, 0x7D0A, 53, 105) && buffer_is(&g_d.t[0], 1, 0x82C6, 53, 105) &&
              buffer_is(&g_d.t[1], 1, 0xFFFF, 53, 105),
          "new frames on 0, 1; output 2 resends");
    CHECK(stm32_dshot_write(&g_d, h, 7) == HAL_ERR_ARG, "more frames than outputs");
}

TEST(channels_apart_leave_zero_slots)
{
    reset_fakes();
    stm32_dshot_hw_t hw[2] = {{&T4, 0, false, 84000000u, &D1, 6, 2, NULL, 0, 0},
                              {&T4, 3, false, 84000000u, &D1, 6, 2, NULL, 0, 0}};
    CHECK(stm32_dshot_config(&g_d, hw, 2, HAL_ESC_DSHOT300, 4000, false) == HAL_OK, "config");
    CHECK(T4.DCR == 0x30Du && T4.ARR == 279 && T4.CCMR1 == 0x68u && T4.CCMR2 == 0x6800u && T4.CCER == 0x1001u,
          "CCR1..CCR4 burst, CH1 + CH4 only: DCR 0x%X", T4.DCR);
    const uint16_t f[2] = {0xFFFF, 0x0606};
    CHECK(stm32_dshot_write(&g_d, f, 2) == HAL_OK, "write");
    const stm32_dshot_timer_t *t = &g_d.t[0];
    int zero = 1;
    for (unsigned r = 0; r < DSHOT_DMA_LEN; r++) zero &= g_d.buf[0][r * 4 + 1] == 0 && g_d.buf[0][r * 4 + 2] == 0;
    CHECK(zero && D1.S[6].NDTR == 72, "CCR2/CCR3 slots hold 0, 18 x 4 words");
    /* DShot300 at 84 MHz: T = 280, 0.375 T = 105, 0.75 T = 210 */
    CHECK(buffer_is(t, 0, 0xFFFF, 105, 210) && buffer_is(t, 3, 0x0606, 105, 210), "CH1 and CH4 rows");
}

TEST(bidirectional_capture_cycle)
{
    reset_fakes();
    stm32_dshot_hw_t hw[6];
    omnibus_hw(hw);
    CHECK(stm32_dshot_config(&g_d, hw, 6, HAL_ESC_DSHOT600, 8000, true) == HAL_OK, "config");
    CHECK(T3.CCER == 0x3300u && T1.CCER == 0x3u, "active-low outputs (idle high): 0x%X", T3.CCER);
    uint16_t f[6];
    for (int i = 0; i < 6; i++) f[i] = 0x82C9;
    CHECK(stm32_dshot_write(&g_d, f, 6) == HAL_OK, "write");
    CHECK(D1.S[2].CR == (0x0A035440u | 0x14u | 1u), "burst with TCIE|TEIE: 0x%X", D1.S[2].CR);
    CHECK(buffer_is(&g_d.t[0], 0, 0x82C9, 53, 105), "same compare values; the polarity inverts them");

    /* TIM3's burst ends: its interrupt turns both channels into captures */
    dma_finish(&D1, 2);
    CHECK(stm32_dshot_write(&g_d, f, 6) == HAL_ERR_BUSY, "finished but not yet switched: busy");
    unsigned from = g_nlog;
    stm32_dshot_dma_irq(&g_d, &D1, 2);
    const uint32_t cap = 0x0A022C00u;
    const wr_t want[] = {
        {&D1.LIFCR, 0x3Du << 16},
        {&T3.DIER, 0},
        {&T3.CR1, 0},
        /* CH3 (output 0): capture on DMA1 stream 7 */
        {&T3.CCER, 0x3000u},
        {&T3.CCMR2, 0x6831u},
        {&T3.CCER, 0x3B00u},
        {&D1.HIFCR, 0x3Du << 22},
        {&D1.S[7].PAR, A(&T3.CCR[2])},
        {&D1.S[7].M0AR, A(g_d.cap_buf[0])},
        {&D1.S[7].NDTR, 22},
        {&D1.S[7].FCR, 0},
        {&D1.S[7].CR, cap},
        {&D1.S[7].CR, cap | 1u},
        {&T3.DIER, TIM_DIER_CCDE(2)},
        /* CH4 (output 1): on stream 2, which just finished the burst */
        {&T3.CCER, 0x0B00u},
        {&T3.CCMR2, 0x3131u},
        {&T3.CCER, 0xBB00u},
        {&D1.LIFCR, 0x3Du << 16},
        {&D1.S[2].PAR, A(&T3.CCR[3])},
        {&D1.S[2].M0AR, A(g_d.cap_buf[1])},
        {&D1.S[2].NDTR, 22},
        {&D1.S[2].FCR, 0},
        {&D1.S[2].CR, cap},
        {&D1.S[2].CR, cap | 1u},
        {&T3.DIER, TIM_DIER_CCDE(2) | TIM_DIER_CCDE(3)},
        {&T3.ARR, 0xFFFFu},
        {&T3.CNT, 0},
        {&T3.CR1, TIM_CR1_CEN},
    };
    CHECK(log_equals(from, want, sizeof want / sizeof want[0], "switch to capture"), "capture sequence");
    dma_apply_ifcr(&D1);

    /* the ESC on output 0 answers: 1000 us electrical period; the counter wraps inside the frame */
    const char *line = "011101101010100100101";
    const uint16_t t0 = 65000, bit = 112;
    uint16_t edges[22];
    unsigned n = 0;
    edges[n++] = t0;
    for (unsigned j = 1; j < 21; j++)
        if (line[j] != line[j - 1]) edges[n++] = (uint16_t)(t0 + j * bit);
    CHECK(n == 16, "16 edges");
    memcpy(g_d.cap_buf[0], edges, n * sizeof edges[0]);
    D1.S[7].NDTR = 22 - n;  /* what the capture stream leaves */
    /* output 1 stays silent: NDTR untouched at 22 */

    /* the other timers finish too */
    dma_finish(&D1, 1);
    stm32_dshot_dma_irq(&g_d, &D1, 1);
    dma_finish(&D1, 0);
    stm32_dshot_dma_irq(&g_d, &D1, 0);
    dma_finish(&D2, 5);
    stm32_dshot_dma_irq(&g_d, &D2, 5);
    dma_apply_ifcr(&D1);
    dma_apply_ifcr(&D2);
    CHECK(g_d.t[3].phase == DSHOT_PHASE_CAPTURING && T1.ARR == 0xFFFFu && D2.S[1].PAR == A(&T1.CCR[0]),
          "TIM1 listens on DMA2 stream 1");

    hal_dshot_edges_t e;
    CHECK(stm32_dshot_read_edges(&g_d, 0, &e) == HAL_ERR_NODATA, "collected only at the next write");
    from = g_nlog;
    CHECK(stm32_dshot_write(&g_d, f, 6) == HAL_OK, "next frame");
    /* TIM3: captures stopped (their EN bits are set in the fake), outputs restored */
    const wr_t back[] = {
        {&T3.DIER, TIM_DIER_CCDE(3)},
        {&D1.S[7].CR, cap},
        {&T3.DIER, 0},
        {&D1.S[2].CR, cap},
        {&T3.CR1, 0},
        {&T3.CCER, 0xB000u},
        {&T3.CCMR2, 0x3168u},
        {&T3.CCR[2], 0},
        {&T3.CCER, 0xB300u},
        {&T3.CCER, 0x0300u},
        {&T3.CCMR2, 0x6868u},
        {&T3.CCR[3], 0},
        {&T3.CCER, 0x3300u},
        {&T3.ARR, 139},
        {&T3.CNT, 0},
        {&T3.EGR, TIM_EGR_UG},
        {&T3.CR1, 0x81u},
    };
    CHECK(log_equals(from, back, sizeof back / sizeof back[0], "back to output"), "restore sequence");
    CHECK(D1.S[2].PAR == A(&T3.DMAR) && D1.S[2].NDTR == 36 && (D1.S[2].CR & 1u), "stream 2 bursts again");

    CHECK(stm32_dshot_read_edges(&g_d, 0, &e) == HAL_OK, "reply of output 0");
    CHECK(e.n_edges == 16 && e.bit_ticks == 112 && memcmp(e.edge_ticks, edges, sizeof(uint16_t) * 16) == 0,
          "edges as captured: %u, bit %u", e.n_edges, e.bit_ticks);
    dshot_reply_t r;
    CHECK(dshot_reply_decode_edges(e.edge_ticks, e.n_edges, e.bit_ticks, 0, &r, NULL) == DSHOT_REPLY_OK &&
              r.period_us == 1000 && r.erpm == 60000.0f,
          "decoded: period %u us, eRPM %g", r.period_us, (double)r.erpm);
    CHECK(stm32_dshot_read_edges(&g_d, 0, &e) == HAL_ERR_NODATA, "read once");
    CHECK(stm32_dshot_read_edges(&g_d, 1, &e) == HAL_OK && e.n_edges == 0 && e.seq > 0, "silent ESC: zero edges");
    CHECK(dshot_reply_decode_edges(e.edge_ticks, e.n_edges, e.bit_ticks, 0, &r, NULL) != DSHOT_REPLY_OK,
          "which does not decode");
    CHECK(stm32_dshot_read_edges(&g_d, 6, &e) == HAL_ERR_ARG, "no output 6");
}

TEST(transfer_error_and_foreign_irq)
{
    reset_fakes();
    stm32_dshot_hw_t hw[6];
    omnibus_hw(hw);
    CHECK(stm32_dshot_config(&g_d, hw, 6, HAL_ESC_DSHOT600, 8000, true) == HAL_OK, "config");
    uint16_t f[6] = {0};
    CHECK(stm32_dshot_write(&g_d, f, 6) == HAL_OK, "write");
    unsigned from = g_nlog;
    stm32_dshot_dma_irq(&g_d, &D1, 3);  /* not ours */
    CHECK(g_nlog == from, "a stream the driver does not use: ignored");
    D1.S[2].CR &= ~DMA_SxCR_EN;
    D1.LISR |= DMA_FLAG_TEIF << 16;
    stm32_dshot_dma_irq(&g_d, &D1, 2);
    CHECK(g_d.t[0].phase == DSHOT_PHASE_IDLE && T3.ARR == 139, "transfer error: no capture, back to idle");
}

TEST(refusals_touch_nothing)
{
    reset_fakes();
    stm32_dshot_hw_t hw[6];
    omnibus_hw(hw);
    CHECK(stm32_dshot_config(&g_d, hw, 6, HAL_ESC_DSHOT600, 9772, true) == HAL_ERR_ARG, "bidirectional above 9771 Hz");
    CHECK(stm32_dshot_config(&g_d, hw, 6, HAL_ESC_DSHOT600, 31579, false) == HAL_ERR_ARG, "plain above 31578 Hz");
    CHECK(stm32_dshot_config(&g_d, hw, 6, HAL_ESC_DSHOT600, 49, false) == HAL_ERR_ARG, "below 50 Hz");
    CHECK(stm32_dshot_config(&g_d, hw, 6, HAL_ESC_PWM, 400, false) == HAL_ERR_ARG, "not DShot");
    stm32_dshot_hw_t b[6];
    memcpy(b, hw, sizeof b);
    b[5].tim_clk_hz = 2000000u;  /* 3.3 ticks per DShot600 bit */
    CHECK(stm32_dshot_config(&g_d, b, 6, HAL_ESC_DSHOT600, 8000, false) == HAL_ERR_ARG, "timer clock too slow");
    memcpy(b, hw, sizeof b);
    b[4].up_dma = NULL;
    CHECK(stm32_dshot_config(&g_d, b, 6, HAL_ESC_DSHOT600, 8000, false) == HAL_ERR_UNSUPPORTED, "no UP stream");
    memcpy(b, hw, sizeof b);
    b[2].cap_dma = NULL;
    CHECK(stm32_dshot_config(&g_d, b, 6, HAL_ESC_DSHOT600, 8000, true) == HAL_ERR_UNSUPPORTED, "no capture stream");
    CHECK(stm32_dshot_config(&g_d, b, 6, HAL_ESC_DSHOT600, 8000, false) == HAL_OK, "... which plain DShot does not need");
    stm32_dshot_stop(&g_d);
    reset_fakes();
    memcpy(b, hw, sizeof b);
    b[4].up_stream = 1;
    b[4].up_chsel = 3;  /* TIM5 on TIM2's stream */
    CHECK(stm32_dshot_config(&g_d, b, 6, HAL_ESC_DSHOT600, 8000, false) == HAL_ERR_ARG, "two timers on one UP stream");
    memcpy(b, hw, sizeof b);
    b[0].cap_stream = 1;  /* TIM3_CH3 capture on TIM2's UP stream */
    CHECK(stm32_dshot_config(&g_d, b, 6, HAL_ESC_DSHOT600, 8000, true) == HAL_ERR_ARG, "capture on another timer's stream");
    memcpy(b, hw, sizeof b);
    b[2].cap_stream = 7;
    b[2].cap_chsel = 5;  /* the same stream as output 0's capture */
    CHECK(stm32_dshot_config(&g_d, b, 6, HAL_ESC_DSHOT600, 8000, true) == HAL_ERR_ARG, "two captures on one stream");
    memcpy(b, hw, sizeof b);
    b[1].channel = 2;
    CHECK(stm32_dshot_config(&g_d, b, 6, HAL_ESC_DSHOT600, 8000, false) == HAL_ERR_ARG, "one channel twice");
    memcpy(b, hw, sizeof b);
    b[1].up_stream = 7;
    CHECK(stm32_dshot_config(&g_d, b, 6, HAL_ESC_DSHOT600, 8000, false) == HAL_ERR_ARG, "one timer, two UP streams");
    static tim_regs_t T8x;
    stm32_dshot_hw_t five[5] = {hw[0], hw[2], hw[4], hw[5], {&T8x, 0, true, 168000000u, &D2, 1, 7, NULL, 0, 0}};
    CHECK(stm32_dshot_config(&g_d, five, 5, HAL_ESC_DSHOT600, 8000, false) == HAL_ERR_ARG, "five timers");
    b[1].channel = 4;
    CHECK(stm32_dshot_config(&g_d, b, 6, HAL_ESC_DSHOT600, 8000, false) == HAL_ERR_ARG, "channel 5");
    CHECK(g_nlog == 0, "no register written by a refused configuration (%u writes)", g_nlog);
    CHECK(stm32_dshot_write(&g_d, NULL, 0) == HAL_ERR_ARG, "write before a configuration");
}

TEST(disarm_and_stop)
{
    reset_fakes();
    stm32_dshot_hw_t hw[6];
    omnibus_hw(hw);
    CHECK(stm32_dshot_config(&g_d, hw, 6, HAL_ESC_DSHOT600, 8000, true) == HAL_OK, "config");
    uint16_t f[6] = {0x82C9, 0x82C9, 0x82C9, 0x82C9, 0x82C9, 0x82C9};
    CHECK(stm32_dshot_write(&g_d, f, 6) == HAL_OK, "write");
    dma_finish(&D1, 2);
    stm32_dshot_dma_irq(&g_d, &D1, 2);  /* TIM3 listening, the others mid-burst */
    stm32_dshot_disarm(&g_d);
    CHECK(T3.CCMR2 == 0x6868u && T3.CCER == 0x3300u && T3.ARR == 139, "TIM3 back to output");
    CHECK(!(D1.S[7].CR & 1u), "capture stream stopped");
    /* bidirectional stop frame: value 0, inverted checksum 0xF */
    CHECK(buffer_is(&g_d.t[0], 0, 0x000F, 53, 105) && buffer_is(&g_d.t[3], 0, 0x000F, 105, 210), "stop frames sent");
    CHECK(D1.S[1].CR & 1u, "the aborted TIM2 burst restarted with the stop frame");
    stm32_dshot_stop(&g_d);
    CHECK(T3.CCER == 0 && T3.DCR == 0 && T3.DIER == 0 && T3.CR1 == 0 && !(D1.S[2].CR & 1u) && g_d.magic == 0,
          "stopped: polarity normal, no burst, forgotten");
    CHECK(stm32_dshot_write(&g_d, f, 6) == HAL_ERR_ARG, "no writes after stop");
}

int main(void)
{
    RUN(frames_by_hand_match_the_mixer);
    RUN(rates_by_hand);
    RUN(config_registers_omnibus);
    RUN(write_sequence_and_buffers);
    RUN(channels_apart_leave_zero_slots);
    RUN(bidirectional_capture_cycle);
    RUN(transfer_error_and_foreign_irq);
    RUN(refusals_touch_nothing);
    RUN(disarm_and_stop);
    TEST_MAIN_END();
}
