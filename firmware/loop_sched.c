/* firmware/loop_sched.c - period scheduling and its counters (loop_sched.h). */
#include "firmware/loop_sched.h"

#include <string.h>

void loop_sched_init(loop_sched_t *s, uint32_t period_us)
{
    memset(s, 0, sizeof *s);
    s->period_us = period_us ? period_us : 1000u;
}

loop_sched_verdict_t loop_sched_begin(loop_sched_t *s, int sample_new, uint32_t sample_us, uint32_t now_us)
{
    if (!sample_new || s->in_period) return LOOP_SCHED_IDLE;
    if (s->have_sample) {
        const uint32_t gap = sample_us - s->last_sample_us;
        if (gap == 0u || gap > 0x80000000u) return LOOP_SCHED_IDLE; /* this one (or an older one) ran */
        /* whole periods without a sample (lost under a long period, or never
         * made): a late sample alone (gap under 2 periods) is not one */
        if (gap >= 2u * s->period_us) s->missed += gap / s->period_us - 1u;
    }
    const uint32_t latency = now_us - sample_us;
    if (latency > s->latency_worst_us) s->latency_worst_us = latency;
    if (2u * latency > s->period_us) s->late++;
    s->last_sample_us = sample_us;
    s->have_sample = 1;
    s->in_period = 1;
    s->begin_us = now_us;
    return LOOP_SCHED_RUN;
}

int loop_sched_end(loop_sched_t *s, uint32_t now_us)
{
    if (!s->in_period) return 0;
    s->in_period = 0;
    const uint32_t took = now_us - s->begin_us;
    s->last_us = took;
    if (took > s->worst_us) s->worst_us = took;
    if (took > s->period_us) s->overruns++;
    s->periods++;
    return 1;
}
