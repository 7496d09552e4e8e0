/* hal/stm32f4/dshot_timer.h - DShot150/300/600 outputs by timer compare + DMA burst, and the
 * bidirectional-DShot reply capture (RM0090 sections 10, 17.3.19 / 18.3.19 "DMA burst mode",
 * 18.3.5 input capture; frame and bit timing from mixer/dshot.h, reply from mixer/dshot_reply.h).
 *
 * Output. Each motor timer runs at the undivided timer clock with period
 * T = bit_ticks (ARR = bit_ticks - 1); its motor channels are in PWM mode 1
 * with CCR preload. One DMA stream per timer, on the TIMx_UP request, writes
 * through TIMx_DMAR a burst of one compare value per channel, CCR[first..last]
 * (TIMx_DCR: DBA = 13 + first, DBL = slots - 1), at every update: the values
 * written at update k are the bit that runs from update k+1. The buffer holds
 * DSHOT_DMA_LEN rows (16 bits, then zeros that leave the line idle), one
 * column per channel slot, from dshot_dma_fill() with stride = slots; a slot
 * between two motor channels that is not a motor gets 0. Transfers are 32-bit
 * words: TIM2/TIM5 have 32-bit CCRs and the APB bridge would copy a half-word
 * into both halves. A frame leaves one bit period after hal_esc_write_dshot().
 *
 * Bidirectional (inverted) DShot: CCxP = 1, so the idle line is high and bits
 * pull it low; the frame is sent with the inverted checksum (the caller's
 * dshot_frame(.., bidir = 1)). The burst stream's transfer-complete interrupt
 * comes when the last bit has left; it turns the timer into a free-running
 * 16-bit counter (ARR = 0xFFFF) and each motor channel into input capture on
 * both edges (CCxS = 01, CCxP = CCxNP = 1), whose TIMx_CHy DMA request copies
 * every edge time (16-bit reads of CCRx) into the output's edge buffer. The
 * next hal_esc_write_dshot() takes the edges (count = buffer size - NDTR),
 * restores the outputs and sends; mixer/dshot_reply.h decodes the edges with
 * reply_bit_ticks (dshot_reply_decode_edges). So the answer to frame k is
 * read after frame k+1 has been started: one control period of latency.
 *
 * Limits: every channel of a timer sends at the same instant (one burst);
 * the board file must give each motor timer an UP stream and, for
 * bidirectional DShot, each output a capture stream, no two of them in use
 * at once (a timer's UP stream may double as one of its own capture streams:
 * RM0090 maps TIM2_UP/TIM2_CH3, TIM3_UP/TIM3_CH4, TIM5_UP/TIM5_CH3 to one
 * line). The frame rate must leave room for the frame (+ trailing slots), and
 * bidirectional, for the ESC's turnaround (<= DSHOT_TURNAROUND_US) and its
 * 21-bit answer: stm32_dshot_max_rate_hz(). Special commands and their
 * repeats are the caller's (mixer/dshot.h dshot_cmd_rule). QEMU models no
 * DMA: this driver is tested on the host against fake registers only. */
#ifndef HAL_STM32F4_DSHOT_TIMER_H
#define HAL_STM32F4_DSHOT_TIMER_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/include/hal.h"
#include "hal/stm32f4/regs.h"
#include "mixer/dshot.h"

#define DSHOT_MAX_TIMERS 4
#define DSHOT_MAX_SLOTS 4                 /* CCR1..CCR4 */
#define DSHOT_TURNAROUND_US 40u           /* ESC answer starts <= this after the frame (spec: ~30 us) */
#define DSHOT_CAPTURE_FILTER 3u           /* ICxF = 0011: f_CK_INT, N = 8 (~50-100 ns glitch filter) */
#define DSHOT_MAGIC 0xD5407D4Au

/* One output as the board glue resolves it. */
typedef struct {
    tim_regs_t *tim;
    uint8_t channel;          /* 0..3 */
    bool advanced;            /* TIM1/TIM8: BDTR.MOE */
    uint32_t tim_clk_hz;      /* timer kernel clock (PSC = 0) */
    dma_regs_t *up_dma;       /* the timer's TIMx_UP stream (NULL: no DShot on this timer) */
    uint8_t up_stream, up_chsel;
    dma_regs_t *cap_dma;      /* this channel's TIMx_CHy stream (NULL: no reply capture) */
    uint8_t cap_stream, cap_chsel;
} stm32_dshot_hw_t;

typedef enum { DSHOT_PHASE_IDLE = 0, DSHOT_PHASE_SENDING, DSHOT_PHASE_CAPTURING } stm32_dshot_phase_t;

typedef struct {
    tim_regs_t *tim;
    bool advanced;
    dma_regs_t *dma;
    uint8_t stream, chsel;
    uint8_t first_ch, n_slots;        /* the burst covers CCR[first_ch .. first_ch + n_slots - 1] */
    int8_t slot_out[DSHOT_MAX_SLOTS]; /* output index of each slot, -1 = not a motor (sends 0) */
    dshot_timing_t timing;
    volatile uint8_t phase;           /* stm32_dshot_phase_t; the DMA interrupt moves SENDING -> CAPTURING */
} stm32_dshot_timer_t;

typedef struct {
    uint8_t timer;                    /* index into stm32_dshot_t.t */
    uint8_t channel;
    dma_regs_t *cap_dma;
    uint8_t cap_stream, cap_chsel;
    uint16_t frame;                   /* frame sent on every write until replaced */
} stm32_dshot_out_t;

typedef struct {
    uint32_t magic;
    hal_esc_protocol_t proto;
    bool bidir;
    uint32_t rate_hz;
    uint8_t n, n_timers;
    uint32_t captures;                /* captures finished (hal_dshot_edges_t.seq) */
    stm32_dshot_timer_t t[DSHOT_MAX_TIMERS];
    stm32_dshot_out_t out[HAL_ESC_MAX];
    /* the DMA buffers (apart, so that a configuration can be checked in a small copy) */
    uint32_t buf[DSHOT_MAX_TIMERS][DSHOT_DMA_LEN * DSHOT_MAX_SLOTS]; /* per timer: interleaved compare values */
    uint16_t cap_buf[HAL_ESC_MAX][HAL_DSHOT_MAX_EDGES];              /* per output: capture DMA target */
    hal_dshot_edges_t last[HAL_ESC_MAX];                             /* the last finished capture */
    bool fresh[HAL_ESC_MAX];                                         /* last not read yet */
} stm32_dshot_t;

/* Highest frame rate of proto (with the reply window when bidir). 0 for a non-DShot proto. */
uint32_t stm32_dshot_max_rate_hz(hal_esc_protocol_t proto, bool bidir);

/* Configure n outputs for proto at rate_hz (frames per second the caller
 * will write), lines idle. HAL_ERR_ARG for a bad set-up (rate, clock, channel,
 * a stream used twice, channels of a timer > 4 slots apart),
 * HAL_ERR_UNSUPPORTED when the board lacks a stream the mode needs. */
int stm32_dshot_config(stm32_dshot_t *d, const stm32_dshot_hw_t *hw, unsigned n, hal_esc_protocol_t proto,
                       uint32_t rate_hz, bool bidir);

/* Send frame[0..n-1] (outputs n.. resend their last frame). Collects the
 * replies to the previous frame first. HAL_ERR_BUSY (nothing touched) while a
 * frame or its reply window is still running. */
int stm32_dshot_write(stm32_dshot_t *d, const uint16_t *frame, unsigned n);

/* DMA stream interrupt: call with the controller and stream that raised it. */
void stm32_dshot_dma_irq(stm32_dshot_t *d, const dma_regs_t *dma, unsigned stream);

/* The edges of output i's last reply: HAL_OK, HAL_ERR_NODATA if none new since the last read. */
int stm32_dshot_read_edges(stm32_dshot_t *d, unsigned i, hal_dshot_edges_t *out);

/* Abort any frame or capture, lines idle, then send the motor-stop frame (value 0) on every output. */
void stm32_dshot_disarm(stm32_dshot_t *d);

/* Stop every DMA stream and timer request of d and forget the configuration (before an analog config). */
void stm32_dshot_stop(stm32_dshot_t *d);

#endif
