/* hal/stm32f4/dshot_timer.c - DShot by timer compare + DMA burst, bidirectional reply capture
 * (RM0090 10.3 DMA streams, 18.3.19 DMA burst mode, 18.3.5 input capture; see dshot_timer.h). */
#include "hal/stm32f4/dshot_timer.h"
#include "hal/stm32f4/udiv64.h"

#include <stddef.h>
#include "mixer/dshot_reply.h"
#include <string.h>

/* Every register write goes through DSHOT_WR so the host test can record the
 * programming sequence; on the target it is a plain store. */
#ifndef DSHOT_WR
#define DSHOT_WR(reg, val) ((reg) = (val))
#endif

#define DSHOT_MIN_RATE_HZ 50u
#define DSHOT_STREAM_OFF_TRIES 1000u   /* a stream stops within a transfer (a few bus cycles) */
#define DSHOT_REPLY_SLACK_BITS 2u      /* reply window beyond the 21 bits */

static uint32_t addr_of(volatile const void *p)
{
    return (uint32_t)(uintptr_t)p;
}

static unsigned flag_shift(unsigned stream)
{
    static const uint8_t k[4] = {0, 6, 16, 22};  /* RM0090 10.5.1-10.5.4 */
    return k[stream & 3u];
}

static volatile uint32_t *ifcr_of(dma_regs_t *dma, unsigned stream)
{
    return stream < 4 ? &dma->LIFCR : &dma->HIFCR;
}

static uint32_t flags_of(const dma_regs_t *dma, unsigned stream)
{
    uint32_t isr = stream < 4 ? dma->LISR : dma->HISR;
    return (isr >> flag_shift(stream)) & DMA_FLAGS_ALL;
}

static void flags_clear(dma_regs_t *dma, unsigned stream)
{
    volatile uint32_t *ifcr = ifcr_of(dma, stream);
    DSHOT_WR(*ifcr, DMA_FLAGS_ALL << flag_shift(stream));
}

/* Clear EN and wait (bounded) until the stream reads disabled (RM0090 10.3.17). */
static void stream_off(dma_regs_t *dma, unsigned stream)
{
    dma_stream_regs_t *st = &dma->S[stream & 7u];
    if (st->CR & DMA_SxCR_EN) DSHOT_WR(st->CR, st->CR & ~DMA_SxCR_EN);
    for (uint32_t i = 0; i < DSHOT_STREAM_OFF_TRIES && (st->CR & DMA_SxCR_EN); i++) {
    }
}

static void ccmr_set(tim_regs_t *tim, uint8_t ch, uint32_t byte)
{
    uint32_t sh = 8u * (ch & 1u);
    volatile uint32_t *r = ch < 2 ? &tim->CCMR1 : &tim->CCMR2;
    DSHOT_WR(*r, (*r & ~(0xFFu << sh)) | (byte << sh));
}

static uint32_t ccer_mask(uint8_t ch)
{
    return TIM_CCER_CCE(ch) | TIM_CCER_CCP(ch) | TIM_CCER_CCNP(ch);
}

uint32_t stm32_dshot_max_rate_hz(hal_esc_protocol_t proto, bool bidir)
{
    static const uint32_t kBitRate[3] = {150000u, 300000u, 600000u};
    if (proto < HAL_ESC_DSHOT150 || proto > HAL_ESC_DSHOT600) return 0;
    uint64_t rate = kBitRate[proto - HAL_ESC_DSHOT150];
    /* period in units of 1 / (5e6 * rate) s, so every term is whole: write -> line idle is one
     * period until the first update, the bits, the trailing slots (1 + DSHOT_DMA_LEN bits);
     * bidirectional adds the turnaround and 21 reply bits (+ slack) at 5/4 the bit rate */
    uint64_t period = (uint64_t)(1u + DSHOT_DMA_LEN) * 5000000u;
    if (bidir)
        period += (uint64_t)DSHOT_TURNAROUND_US * 5u * rate + (uint64_t)(DSHOT_REPLY_LINE_BITS + DSHOT_REPLY_SLACK_BITS) * 4000000u;
    return (uint32_t)stm32_udiv64(5000000u * rate, period);
}

/* ---- phases of one timer ---- */

static void timer_output_mode(stm32_dshot_t *d, unsigned k)
{
    stm32_dshot_timer_t *t = &d->t[k];
    tim_regs_t *tim = t->tim;
    DSHOT_WR(tim->CR1, 0u);
    for (unsigned s = 0; s < t->n_slots; s++) {
        if (t->slot_out[s] < 0) continue;
        uint8_t ch = (uint8_t)(t->first_ch + s);
        DSHOT_WR(tim->CCER, tim->CCER & ~ccer_mask(ch));  /* CCxS is writable only with CCxE = 0 */
        ccmr_set(tim, ch, (TIM_CCMR_OC_PWM1 << 4) | TIM_CCMR_OCPE);
        DSHOT_WR(tim->CCR[ch], 0u);                         /* idle: no pulse */
        DSHOT_WR(tim->CCER, tim->CCER | TIM_CCER_CCE(ch) | (d->bidir ? TIM_CCER_CCP(ch) : 0u));
    }
    DSHOT_WR(tim->ARR, (uint32_t)t->timing.bit_ticks - 1u);
    DSHOT_WR(tim->CNT, 0u);
    DSHOT_WR(tim->EGR, TIM_EGR_UG);                         /* load ARR and the zero CCRs now */
    DSHOT_WR(tim->CR1, TIM_CR1_ARPE | TIM_CR1_CEN);
    t->phase = DSHOT_PHASE_IDLE;
}

/* The frame has left: every motor channel of timer k listens for the ESC's answer. */
static void timer_capture_mode(stm32_dshot_t *d, unsigned k)
{
    stm32_dshot_timer_t *t = &d->t[k];
    tim_regs_t *tim = t->tim;
    DSHOT_WR(tim->CR1, 0u);
    for (unsigned s = 0; s < t->n_slots; s++) {
        if (t->slot_out[s] < 0) continue;
        int oi = t->slot_out[s];
        stm32_dshot_out_t *o = &d->out[oi];
        uint8_t ch = o->channel;
        DSHOT_WR(tim->CCER, tim->CCER & ~ccer_mask(ch));
        ccmr_set(tim, ch, (DSHOT_CAPTURE_FILTER << TIM_CCMR_ICF_Pos) | TIM_CCMR_CCS_TI);
        DSHOT_WR(tim->CCER, tim->CCER | ccer_mask(ch));      /* capture on both edges */
        stream_off(o->cap_dma, o->cap_stream);
        dma_stream_regs_t *st = &o->cap_dma->S[o->cap_stream];
        flags_clear(o->cap_dma, o->cap_stream);
        DSHOT_WR(st->PAR, addr_of(&tim->CCR[ch]));
        DSHOT_WR(st->M0AR, addr_of(d->cap_buf[oi]));
        DSHOT_WR(st->NDTR, (uint32_t)HAL_DSHOT_MAX_EDGES);
        DSHOT_WR(st->FCR, 0u);                               /* direct mode */
        uint32_t cr = ((uint32_t)o->cap_chsel << DMA_SxCR_CHSEL_Pos) | DMA_SxCR_DIR_P2M | DMA_SxCR_MINC |
                      DMA_SxCR_PSIZE_16 | DMA_SxCR_MSIZE_16 | DMA_SxCR_PL_HIGH;
        DSHOT_WR(st->CR, cr);
        DSHOT_WR(st->CR, cr | DMA_SxCR_EN);
        DSHOT_WR(tim->DIER, tim->DIER | TIM_DIER_CCDE(ch));
    }
    DSHOT_WR(tim->ARR, 0xFFFFu);  /* free-running 16 bits: the decoder takes differences mod 2^16 */
    DSHOT_WR(tim->CNT, 0u);
    DSHOT_WR(tim->CR1, TIM_CR1_CEN);
    t->phase = DSHOT_PHASE_CAPTURING;
}

/* Stop timer k's captures and keep what they caught. */
static void timer_collect(stm32_dshot_t *d, unsigned k)
{
    stm32_dshot_timer_t *t = &d->t[k];
    for (unsigned s = 0; s < t->n_slots; s++) {
        if (t->slot_out[s] < 0) continue;
        int oi = t->slot_out[s];
        stm32_dshot_out_t *o = &d->out[oi];
        DSHOT_WR(t->tim->DIER, t->tim->DIER & ~TIM_DIER_CCDE(o->channel));
        stream_off(o->cap_dma, o->cap_stream);
        uint32_t left = o->cap_dma->S[o->cap_stream].NDTR;
        uint32_t n = left > HAL_DSHOT_MAX_EDGES ? 0u : HAL_DSHOT_MAX_EDGES - left;
        hal_dshot_edges_t *e = &d->last[oi];
        memcpy(e->edge_ticks, d->cap_buf[oi], sizeof e->edge_ticks);
        e->n_edges = (uint8_t)n;
        e->bit_ticks = t->timing.reply_bit_ticks;
        e->seq = ++d->captures;
        d->fresh[oi] = true;
    }
}

static void timer_send(stm32_dshot_t *d, unsigned k)
{
    stm32_dshot_timer_t *t = &d->t[k];
    uint16_t rows[DSHOT_DMA_LEN * DSHOT_MAX_SLOTS];
    unsigned n_words = DSHOT_DMA_LEN * t->n_slots;
    for (unsigned s = 0; s < t->n_slots; s++) {
        if (t->slot_out[s] >= 0) {
            dshot_dma_fill(&t->timing, d->out[t->slot_out[s]].frame, rows + s, t->n_slots);
        } else {
            for (unsigned r = 0; r < DSHOT_DMA_LEN; r++) rows[r * t->n_slots + s] = 0;
        }
    }
    for (unsigned j = 0; j < n_words; j++) d->buf[k][j] = rows[j];  /* word transfers (32-bit CCRs) */

    dma_stream_regs_t *st = &t->dma->S[t->stream];
    DSHOT_WR(t->tim->DIER, t->tim->DIER & ~TIM_DIER_UDE);
    flags_clear(t->dma, t->stream);
    DSHOT_WR(st->PAR, addr_of(&t->tim->DMAR));
    DSHOT_WR(st->M0AR, addr_of(d->buf[k]));
    DSHOT_WR(st->NDTR, (uint32_t)n_words);
    DSHOT_WR(st->FCR, 0u);
    uint32_t cr = ((uint32_t)t->chsel << DMA_SxCR_CHSEL_Pos) | DMA_SxCR_DIR_M2P | DMA_SxCR_MINC |
                  DMA_SxCR_PSIZE_32 | DMA_SxCR_MSIZE_32 | DMA_SxCR_PL_VERY_HIGH |
                  (d->bidir ? DMA_SxCR_TCIE | DMA_SxCR_TEIE : 0u);
    DSHOT_WR(st->CR, cr);
    t->phase = DSHOT_PHASE_SENDING;
    DSHOT_WR(st->CR, cr | DMA_SxCR_EN);
    DSHOT_WR(t->tim->DIER, t->tim->DIER | TIM_DIER_UDE);  /* first burst at the next update */
}

static bool timer_busy(const stm32_dshot_t *d, unsigned k)
{
    const stm32_dshot_timer_t *t = &d->t[k];
    if (t->phase == DSHOT_PHASE_CAPTURING) return false;  /* listening until this write (the stream may be shared) */
    if (t->dma->S[t->stream].CR & DMA_SxCR_EN) return true;
    /* finished but its interrupt (the switch to capture) has not run yet */
    return d->bidir && t->phase == DSHOT_PHASE_SENDING && (flags_of(t->dma, t->stream) & DMA_FLAG_TCIF);
}

/* ---- configuration ---- */

static bool same_stream(const dma_regs_t *a, uint8_t sa, const dma_regs_t *b, uint8_t sb)
{
    return a == b && sa == sb;
}

/* A configuration being checked: the layout of stm32_dshot_t without its buffers. */
typedef struct {
    hal_esc_protocol_t proto;
    bool bidir;
    uint32_t rate_hz;
    uint8_t n, n_timers;
    stm32_dshot_timer_t t[DSHOT_MAX_TIMERS];
    stm32_dshot_out_t out[HAL_ESC_MAX];
} dshot_plan_t;

static int check_streams(const dshot_plan_t *d)
{
    for (unsigned a = 0; a < d->n_timers; a++)
        for (unsigned b = a + 1; b < d->n_timers; b++)
            if (same_stream(d->t[a].dma, d->t[a].stream, d->t[b].dma, d->t[b].stream)) return HAL_ERR_ARG;
    if (!d->bidir) return HAL_OK;
    for (unsigned i = 0; i < d->n; i++) {
        const stm32_dshot_out_t *o = &d->out[i];
        for (unsigned j = i + 1; j < d->n; j++)
            if (same_stream(o->cap_dma, o->cap_stream, d->out[j].cap_dma, d->out[j].cap_stream)) return HAL_ERR_ARG;
        /* a timer's own UP stream may serve one of its captures (used one after the other) */
        for (unsigned k = 0; k < d->n_timers; k++)
            if (k != o->timer && same_stream(o->cap_dma, o->cap_stream, d->t[k].dma, d->t[k].stream))
                return HAL_ERR_ARG;
    }
    return HAL_OK;
}

int stm32_dshot_config(stm32_dshot_t *d, const stm32_dshot_hw_t *hw, unsigned n, hal_esc_protocol_t proto,
                       uint32_t rate_hz, bool bidir)
{
    if (!d || (!hw && n) || n > HAL_ESC_MAX) return HAL_ERR_ARG;
    uint32_t max_rate = stm32_dshot_max_rate_hz(proto, bidir);
    if (max_rate == 0) return HAL_ERR_ARG;
    if (rate_hz < DSHOT_MIN_RATE_HZ || rate_hz > max_rate) return HAL_ERR_ARG;

    dshot_plan_t c;  /* built aside: a refused configuration touches no register */
    memset(&c, 0, sizeof c);
    c.proto = proto;
    c.bidir = bidir;
    c.rate_hz = rate_hz;
    c.n = (uint8_t)n;
    uint16_t stop = dshot_frame(DSHOT_VALUE_STOP, 0, bidir);
    for (unsigned i = 0; i < n; i++) {
        const stm32_dshot_hw_t *h = &hw[i];
        if (!h->tim || h->channel > 3 || h->up_stream > 7 || h->up_chsel > 7) return HAL_ERR_ARG;
        if (!h->up_dma) return HAL_ERR_UNSUPPORTED;
        if (bidir && !h->cap_dma) return HAL_ERR_UNSUPPORTED;
        if (bidir && (h->cap_stream > 7 || h->cap_chsel > 7)) return HAL_ERR_ARG;
        unsigned k = 0;
        while (k < c.n_timers && c.t[k].tim != h->tim) k++;
        stm32_dshot_timer_t *t = &c.t[k];
        if (k == c.n_timers) {
            if (k == DSHOT_MAX_TIMERS) return HAL_ERR_ARG;
            c.n_timers++;
            t->tim = h->tim;
            t->advanced = h->advanced;
            t->dma = h->up_dma;
            t->stream = h->up_stream;
            t->chsel = h->up_chsel;
            t->first_ch = h->channel;
            t->n_slots = 1;
            for (unsigned s = 0; s < DSHOT_MAX_SLOTS; s++) t->slot_out[s] = -1;
            if (dshot_timing_init(&t->timing, (af_esc_protocol_t)proto, h->tim_clk_hz) != DSHOT_OK) return HAL_ERR_ARG;
        } else {
            dshot_timing_t other;
            if (!same_stream(t->dma, t->stream, h->up_dma, h->up_stream) || t->chsel != h->up_chsel) return HAL_ERR_ARG;
            if (dshot_timing_init(&other, (af_esc_protocol_t)proto, h->tim_clk_hz) != DSHOT_OK ||
                other.bit_ticks != t->timing.bit_ticks)
                return HAL_ERR_ARG;  /* one timer, one clock */
        }
        /* slots span the lowest to the highest motor channel of the timer */
        unsigned lo = h->channel < t->first_ch ? h->channel : t->first_ch;
        unsigned hi_old = t->first_ch + t->n_slots - 1u;
        unsigned hi = h->channel > hi_old ? h->channel : hi_old;
        int8_t slots[DSHOT_MAX_SLOTS];
        for (unsigned s = 0; s < DSHOT_MAX_SLOTS; s++) slots[s] = -1;
        for (unsigned s = 0; s < t->n_slots; s++) slots[t->first_ch + s - lo] = t->slot_out[s];
        if (slots[h->channel - lo] >= 0) return HAL_ERR_ARG;  /* channel given twice */
        slots[h->channel - lo] = (int8_t)i;
        t->first_ch = (uint8_t)lo;
        t->n_slots = (uint8_t)(hi - lo + 1u);
        memcpy(t->slot_out, slots, sizeof slots);

        stm32_dshot_out_t *o = &c.out[i];
        o->timer = (uint8_t)k;
        o->channel = h->channel;
        o->cap_dma = bidir ? h->cap_dma : NULL;
        o->cap_stream = h->cap_stream;
        o->cap_chsel = h->cap_chsel;
        o->frame = stop;
    }
    int rc = check_streams(&c);
    if (rc != HAL_OK) return rc;

    stm32_dshot_stop(d);
    memset(d, 0, sizeof *d);
    d->proto = c.proto;
    d->bidir = c.bidir;
    d->rate_hz = c.rate_hz;
    d->n = c.n;
    d->n_timers = c.n_timers;
    memcpy(d->t, c.t, sizeof c.t);
    memcpy(d->out, c.out, sizeof c.out);
    for (unsigned k = 0; k < d->n_timers; k++) {
        stm32_dshot_timer_t *t = &d->t[k];
        tim_regs_t *tim = t->tim;
        DSHOT_WR(tim->CR1, 0u);
        DSHOT_WR(tim->DIER, 0u);
        stream_off(t->dma, t->stream);
        for (unsigned s = 0; s < t->n_slots; s++)
            if (t->slot_out[s] >= 0 && bidir) stream_off(d->out[t->slot_out[s]].cap_dma, d->out[t->slot_out[s]].cap_stream);
        DSHOT_WR(tim->PSC, 0u);
        DSHOT_WR(tim->DCR, ((uint32_t)(t->n_slots - 1u) << TIM_DCR_DBL_Pos) |
                               ((TIM_DCR_DBA_CCR1 + t->first_ch) << TIM_DCR_DBA_Pos));
        if (t->advanced) {
            DSHOT_WR(tim->RCR, 0u);
            DSHOT_WR(tim->BDTR, tim->BDTR | TIM_BDTR_MOE);
        }
        timer_output_mode(d, k);
    }
    d->magic = DSHOT_MAGIC;
    return HAL_OK;
}

/* ---- per loop ---- */

int stm32_dshot_write(stm32_dshot_t *d, const uint16_t *frame, unsigned n)
{
    if (!d || d->magic != DSHOT_MAGIC || (!frame && n) || n > d->n) return HAL_ERR_ARG;
    for (unsigned k = 0; k < d->n_timers; k++)
        if (timer_busy(d, k)) return HAL_ERR_BUSY;
    for (unsigned i = 0; i < n; i++) d->out[i].frame = frame[i];
    for (unsigned k = 0; k < d->n_timers; k++) {
        if (d->t[k].phase == DSHOT_PHASE_CAPTURING) {
            timer_collect(d, k);
            timer_output_mode(d, k);
        }
        timer_send(d, k);
    }
    return HAL_OK;
}

void stm32_dshot_dma_irq(stm32_dshot_t *d, const dma_regs_t *dma, unsigned stream)
{
    if (!d || d->magic != DSHOT_MAGIC) return;
    for (unsigned k = 0; k < d->n_timers; k++) {
        stm32_dshot_timer_t *t = &d->t[k];
        if (t->dma != dma || t->stream != stream) continue;
        uint32_t flags = flags_of(t->dma, t->stream);
        flags_clear(t->dma, t->stream);
        DSHOT_WR(t->tim->DIER, t->tim->DIER & ~TIM_DIER_UDE);
        if (t->phase != DSHOT_PHASE_SENDING) return;
        if ((flags & DMA_FLAG_TCIF) && !(flags & DMA_FLAG_TEIF) && d->bidir)
            timer_capture_mode(d, k);
        else if (flags & (DMA_FLAG_TCIF | DMA_FLAG_TEIF))
            t->phase = DSHOT_PHASE_IDLE;  /* transfer error: the next write starts over */
        return;
    }
}

int stm32_dshot_read_edges(stm32_dshot_t *d, unsigned i, hal_dshot_edges_t *out)
{
    if (!d || d->magic != DSHOT_MAGIC || !out || i >= d->n) return HAL_ERR_ARG;
    if (!d->bidir) return HAL_ERR_UNSUPPORTED;
    if (!d->fresh[i]) return HAL_ERR_NODATA;
    *out = d->last[i];
    d->fresh[i] = false;
    return HAL_OK;
}

static void timer_abort(stm32_dshot_t *d, unsigned k)
{
    stm32_dshot_timer_t *t = &d->t[k];
    DSHOT_WR(t->tim->DIER, 0u);
    stream_off(t->dma, t->stream);
    flags_clear(t->dma, t->stream);
    if (!d->bidir) return;
    for (unsigned s = 0; s < t->n_slots; s++)
        if (t->slot_out[s] >= 0) stream_off(d->out[t->slot_out[s]].cap_dma, d->out[t->slot_out[s]].cap_stream);
}

void stm32_dshot_disarm(stm32_dshot_t *d)
{
    if (!d || d->magic != DSHOT_MAGIC) return;
    for (unsigned k = 0; k < d->n_timers; k++) {
        timer_abort(d, k);
        timer_output_mode(d, k);
    }
    uint16_t stop = dshot_frame(DSHOT_VALUE_STOP, 0, d->bidir);
    for (unsigned i = 0; i < d->n; i++) d->out[i].frame = stop;
    (void)stm32_dshot_write(d, NULL, 0);
}

void stm32_dshot_stop(stm32_dshot_t *d)
{
    if (!d || d->magic != DSHOT_MAGIC) return;
    for (unsigned k = 0; k < d->n_timers; k++) {
        timer_abort(d, k);
        stm32_dshot_timer_t *t = &d->t[k];
        DSHOT_WR(t->tim->CR1, 0u);
        DSHOT_WR(t->tim->DCR, 0u);
        for (unsigned s = 0; s < t->n_slots; s++)
            if (t->slot_out[s] >= 0) {
                uint8_t ch = (uint8_t)(t->first_ch + s);
                DSHOT_WR(t->tim->CCER, t->tim->CCER & ~ccer_mask(ch));  /* polarity back to normal */
            }
    }
    d->magic = 0;
}
