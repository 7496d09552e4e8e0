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
}

void cmd_source_put(cmd_select_t *s, cmd_src_t id, const fc_cmd_t *c, uint32_t now_us)
{
    if ((unsigned)id >= CMD_SRC_COUNT) return;
    cmd_source_t *src = &s->src[id];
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

int cmd_select(cmd_select_t *s, uint32_t now_us, fc_cmd_t *out)
{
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
