/* firmware/telemetry.c - event queue and the packed periodic record (telemetry.h). */
#include <string.h>
#include "firmware/telemetry.h"

void tlm_queue_init(tlm_queue_t *q) { memset(q, 0, sizeof *q); }

void tlm_queue_push(tlm_queue_t *q, const tlm_event_t *ev)
{
    if (q->count == TLM_QUEUE_LEN) {   /* full: drop the oldest */
        q->head = (uint8_t)((q->head + 1) % TLM_QUEUE_LEN);
        q->count--;
        q->dropped++;
    }
    q->ev[(q->head + q->count) % TLM_QUEUE_LEN] = *ev;
    q->count++;
}

int tlm_queue_pop(tlm_queue_t *q, tlm_event_t *ev)
{
    if (q->count == 0) return 0;
    *ev = q->ev[q->head];
    q->head = (uint8_t)((q->head + 1) % TLM_QUEUE_LEN);
    q->count--;
    return 1;
}

void tlm_add_event(fc_telemetry_t *t, tlm_queue_t *q, const tlm_event_t *ev)
{
    if (t->n_events < TLM_EVENTS_PER_STEP) t->events[t->n_events++] = *ev;
    tlm_queue_push(q, ev);
}

static uint8_t *put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = (uint8_t)(v >> 24);
    return p + 4;
}

static uint8_t *put_f32(uint8_t *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, sizeof v);
    return put_u32(p, v);
}

static uint8_t *put_fv(uint8_t *p, const float *v, int n)
{
    for (int i = 0; i < n; i++) p = put_f32(p, v[i]);
    return p;
}

size_t tlm_pack(const fc_telemetry_t *t, uint8_t *buf, size_t cap)
{
    if (cap < TLM_PACKED_LEN) return 0;
    uint8_t *p = put_u32(buf, t->t_ms);
    *p++ = t->state; *p++ = t->reason; *p++ = t->mode; *p++ = t->ctl_mode;
    p = put_u32(p, t->sensor_faults);
    p = put_u32(p, t->failed_rotors);
    *p++ = t->unmet_axes; *p++ = t->saturated; *p++ = t->pos_ok; *p++ = t->airborne;
    p = put_fv(p, t->q_est, 4);
    p = put_fv(p, t->p_est_m, 3);
    p = put_fv(p, t->v_est_m_s, 3);
    p = put_fv(p, t->ref_p_m, 3);
    p = put_f32(p, t->att_err_rad);
    p = put_f32(p, t->vbat_v);
    p = put_fv(p, t->wrench_wanted, 6);
    p = put_fv(p, t->wrench_achieved, 6);
    return (size_t)(p - buf);
}

const char *tlm_event_kind_name(tlm_event_kind_t k)
{
    switch (k) {
    case TLM_EV_STATE: return "state";
    case TLM_EV_ARM_REFUSED: return "arm refused";
    case TLM_EV_ROTOR_FAILED: return "rotor failed";
    case TLM_EV_SENSOR: return "sensor fault";
    case TLM_EV_BENCH: return "bench";
    case TLM_EV_ACTUATION: return "actuation";
    case TLM_EV_RC: return "rc";
    }
    return "?";
}
