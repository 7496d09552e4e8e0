/* firmware/cmd_source.c - command sources and the selector (cmd_source.h). */
#include <string.h>
#include "firmware/cmd_source.h"

void fc_cmd_neutral(fc_cmd_t *c)
{
    memset(c, 0, sizeof *c);
    c->mode = FC_MODE_POSITION;
    c->q_bw[0] = 1.0f;
}

void cmd_select_init(cmd_select_t *s, const uint32_t timeout_us[CMD_SRC_COUNT])
{
    memset(s, 0, sizeof *s);
    for (int i = 0; i < CMD_SRC_COUNT; i++) {
        fc_cmd_neutral(&s->src[i].cmd);
        s->src[i].timeout_us = timeout_us[i];
    }
    s->order[0] = CMD_SRC_RC;
    s->order[1] = CMD_SRC_GCS;
    s->order[2] = CMD_SRC_LINK;
    s->selected = CMD_SRC_COUNT;
    s->owner = CMD_SRC_COUNT;
}

void cmd_source_put(cmd_select_t *s, cmd_src_t id, const fc_cmd_t *c, uint32_t now_us)
{
    if ((unsigned)id >= CMD_SRC_COUNT) return;
    cmd_source_t *src = &s->src[id];
    if (c->arm && !(src->seen && src->cmd.arm) && s->armed) src->arm_edge = 1;
    if (!c->arm) src->arm_edge = 0;
    src->cmd = *c;
    src->last_us = now_us;
    src->seen = 1;
    src->lost = 0;
}

void cmd_source_lost(cmd_select_t *s, cmd_src_t id)
{
    if ((unsigned)id < CMD_SRC_COUNT) s->src[id].lost = 1;
}

int cmd_source_fresh(const cmd_select_t *s, cmd_src_t id, uint32_t now_us)
{
    if ((unsigned)id >= CMD_SRC_COUNT) return 0;
    const cmd_source_t *src = &s->src[id];
    return src->seen && !src->lost && (uint32_t)(now_us - src->last_us) < src->timeout_us;
}

void cmd_source_failsafe(cmd_select_t *s, cmd_src_t id, int on)
{
    if ((unsigned)id < CMD_SRC_COUNT) s->src[id].own_fs = (uint8_t)(on != 0);
}

void cmd_select_vehicle(cmd_select_t *s, int armed)
{
    if (armed && !s->armed) {
        s->owner = s->selected; /* the source that armed it */
        for (int i = 0; i < CMD_SRC_COUNT; i++) s->src[i].arm_edge = 0;
    }
    if (!armed) s->owner = CMD_SRC_COUNT;
    s->armed = (uint8_t)(armed != 0);
}

static int rank_of(const cmd_select_t *s, int id)
{
    for (int k = 0; k < CMD_SRC_COUNT; k++)
        if (s->order[k] == id) return k;
    return CMD_SRC_COUNT;
}

/* armed: the owner's command, or a deliberate takeover's */
static int select_owned(cmd_select_t *s, uint32_t now_us, fc_cmd_t *out)
{
    const int own = s->owner;
    const int own_fresh = cmd_source_fresh(s, (cmd_src_t)own, now_us);
    const int own_rank = rank_of(s, own);
    for (int k = 0; k < CMD_SRC_COUNT; k++) {
        const int id = s->order[k];
        cmd_source_t *src = &s->src[id];
        if (id == own || !src->arm_edge || !cmd_source_fresh(s, (cmd_src_t)id, now_us)) continue;
        if (k < own_rank || !own_fresh || s->src[own].own_fs) {
            s->owner = (uint8_t)id;
            s->takeovers++;
            break;
        }
    }
    for (int i = 0; i < CMD_SRC_COUNT; i++) s->src[i].arm_edge = 0; /* a refused bid is forgotten */
    const int id = s->owner;
    s->selected = (uint8_t)id;
    *out = s->src[id].cmd;
    if (cmd_source_fresh(s, (cmd_src_t)id, now_us)) return id;
    out->link_alive = 0; /* the owner is gone: the failsafe, not another source */
    return -1;
}

int cmd_select(cmd_select_t *s, uint32_t now_us, fc_cmd_t *out)
{
    if (s->armed && s->owner < CMD_SRC_COUNT) return select_owned(s, now_us, out);
    for (int k = 0; k < CMD_SRC_COUNT; k++) {
        cmd_src_t id = (cmd_src_t)s->order[k];
        if (cmd_source_fresh(s, id, now_us)) {
            s->selected = (uint8_t)id;
            *out = s->src[id].cmd;
            out->link_alive = s->src[id].cmd.link_alive;
            return (int)id;
        }
    }
    if (s->selected < CMD_SRC_COUNT) *out = s->src[s->selected].cmd;
    else fc_cmd_neutral(out);
    out->link_alive = 0;
    return -1;
}
