/* core.c: session ownership, sequence checks, newest-input selection, button edges and the
 * watchdog, as a pure state machine (see core.h) */
#include "net/core.h"

#include <stdio.h>
#include <string.h>

int bhl_peer_equal(const bhl_peer *a, const bhl_peer *b)
{
    size_t n = a->family == 6 ? 16 : 4;
    return a->family == b->family && a->port == b->port && memcmp(a->addr, b->addr, n) == 0;
}

void bhl_peer_format(const bhl_peer *p, char *buf, size_t len)
{
    const uint8_t *a = p->addr;
    if (p->family == 4) {
        snprintf(buf, len, "%u.%u.%u.%u:%u", a[0], a[1], a[2], a[3], p->port);
    } else if (p->family == 6) {
        snprintf(buf, len, "[%x:%x:%x:%x:%x:%x:%x:%x]:%u", a[0] << 8 | a[1], a[2] << 8 | a[3],
                 a[4] << 8 | a[5], a[6] << 8 | a[7], a[8] << 8 | a[9], a[10] << 8 | a[11],
                 a[12] << 8 | a[13], a[14] << 8 | a[15], p->port);
    } else {
        snprintf(buf, len, "none");
    }
}

void bhl_core_init(bhl_core *c, const bhl_core_opts *o, const bhl_operator_def *op, int64_t now_ns)
{
    memset(c, 0, sizeof *c);
    c->opts = *o;
    c->op = op;
    c->last_valid_ns = now_ns;
}

/* a new session for this sender, its first datagram being m */
static void start_session(bhl_core *c, const bhl_peer *from, const bhl_input_msg *m)
{
    /* a takeover: another client than the previous holder */
    if (c->n.sessions > 0 && (c->holder_id != m->client_id || !bhl_peer_equal(&c->holder, from)))
        c->n.takeovers++;
    c->n.sessions++;
    c->has_holder = 1;
    c->holder = *from;
    c->holder_id = m->client_id;
    /* the first datagram is the baseline of the button edges */
    c->last_buttons = m->buttons;
    c->reset_latched = c->checkpoint_latched = 0;
    c->have_input = 0;
}

int bhl_core_receive(bhl_core *c, const uint8_t *buf, size_t len, const bhl_peer *from,
                     int64_t now_ns)
{
    c->n.received++;
    bhl_input_msg m;
    int rc = bhl_net_decode_input(buf, len, &m);
    if (rc != BHL_DROP_NONE) {
        c->n.drops[rc]++;
        return rc;
    }
    /* session: the holder, a takeover of a timed-out holder, or refused */
    int expired = c->has_holder && now_ns - c->last_valid_ns > c->opts.holder_timeout_ns;
    int is_holder = c->has_holder && !expired && c->holder_id == m.client_id &&
                    bhl_peer_equal(&c->holder, from);
    if (!is_holder) {
        if (c->has_holder && !expired) {
            c->n.drops[BHL_DROP_BUSY]++;
            return BHL_DROP_BUSY;
        }
        start_session(c, from, &m);
    } else {
        /* sequence: strictly newer than the last accepted (wraps like RFC 1982) */
        int32_t d = (int32_t)(m.seq - c->last_seq);
        if (d <= 0) {
            rc = d == 0 ? BHL_DROP_REPEATED : BHL_DROP_STALE;
            c->n.drops[rc]++;
            return rc;
        }
        /* button edges relative to the previous accepted datagram */
        uint32_t rising = m.buttons & ~c->last_buttons;
        if (rising & BHL_BTN_RESET) c->reset_latched = 1;
        if (rising & BHL_BTN_RESET_CHECKPOINT) c->checkpoint_latched = 1;
        c->last_buttons = m.buttons;
    }
    /* accepted: the newest input, to be applied at the next step */
    if (c->pending) c->n.superseded++;
    c->last_seq = m.seq;
    c->last_valid_ns = now_ns;
    c->newest = m;
    c->newest_recv_ns = now_ns;
    c->pending = 1;
    c->n.drops[BHL_DROP_NONE]++;
    return BHL_DROP_NONE;
}

void bhl_core_tick(bhl_core *c, int64_t now_ns, bhl_core_cmd *cmd)
{
    memset(cmd, 0, sizeof *cmd);
    /* the session ends when the holder has been silent too long */
    if (c->has_holder && now_ns - c->last_valid_ns > c->opts.holder_timeout_ns) c->has_holder = 0;
    /* a newly accepted input applies from this step */
    if (c->pending) {
        c->pending = 0;
        c->have_input = 1;
        c->n.applied++;
        cmd->new_input = 1;
    }
    /* watchdog: silent for too long -> neutral until input resumes */
    int silent = now_ns - c->last_valid_ns > c->opts.watchdog_ns;
    if (silent && !c->watchdog) c->n.watchdog_engaged++;
    c->watchdog = silent;
    const bhl_input_msg *m = &c->newest;
    int live = c->have_input && !c->watchdog;
    cmd->lever[0] = live ? m->lift : 0.0;
    cmd->lever[1] = live ? m->bucket : 0.0;
    cmd->lever[2] = live ? m->throttle : 0.0;
    bhl_levers_to_controls(c->op, cmd->lever[0], cmd->lever[1], cmd->lever[2], &cmd->u);
    cmd->seq = c->have_input ? m->seq : 0;
    cmd->client_time = c->have_input ? m->client_time : 0;
    cmd->recv_ns = c->have_input ? c->newest_recv_ns : 0;
    cmd->buttons = c->have_input ? m->buttons : 0;
    /* pause is a level: the newest input's; it survives the watchdog (nobody to resume) */
    cmd->paused = c->have_input && (m->buttons & BHL_BTN_PAUSE) != 0;
    /* latched edges */
    cmd->reset = c->reset_latched;
    cmd->reset_checkpoint = c->checkpoint_latched;
    if (c->reset_latched) c->n.resets++;
    if (c->checkpoint_latched) c->n.checkpoint_requests++;
    c->reset_latched = c->checkpoint_latched = 0;
    cmd->watchdog = c->watchdog;
    cmd->holder = c->has_holder;
    cmd->warnings = (c->watchdog ? BHL_WARN_WATCHDOG : 0u) | (cmd->paused ? BHL_WARN_PAUSED : 0u);
}
