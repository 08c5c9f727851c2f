/* The master's common part: parameters, setup and readiness of every worker, decoding of
 * finished frames, errors, and the final stop.  The per-mode frame loops are sf_master.c
 * and sl_master.c. */
#include "render/run/common.h"
#include "core/clock.h"
#include "core/mem.h"
#include "render/balance/balance.h"
#include "render/compose/compose.h"
#include "render/scene/job.h"
#include "render/scene/scenes.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

void run_event(run_master_ctx *m, const char *fmt, ...)
{
    char text[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    if (m->sink && m->sink->event) m->sink->event(m->sink->ud, text);
}

int run_master_node_error(run_master_ctx *m, wire_reader *r, int from)
{
    int32_t code = MURAL_EPROTO;
    char text[300] = "";
    wire_get_i32(r, &code, NULL);
    wire_get_str(r, text, sizeof text, NULL);
    if (code >= 0) code = MURAL_EPROTO;
    return err_set(m->e, code, "%s %d: %s", from == RUN_COLLECTOR ? "collector" : "node", from,
                   text[0] ? text : err_str(code));
}

void run_master_note_empty(run_master_ctx *m, int f, const image *rgba8)
{
    if (!job_frame_empty(&m->s, 0, rgba8)) return;
    run_result *res = m->res;           /* keep the lowest RUN_EMPTY_LIST, sorted */
    int n = res->empty_frames < RUN_EMPTY_LIST ? res->empty_frames : RUN_EMPTY_LIST, k = n;
    while (k > 0 && res->empty_first[k - 1] > f) {
        if (k < RUN_EMPTY_LIST) res->empty_first[k] = res->empty_first[k - 1];
        k--;
    }
    if (k < RUN_EMPTY_LIST) res->empty_first[k] = f;
    res->empty_frames++;
}

int run_master_frame(run_master_ctx *m, wire_reader *r, int *frame, run_frame_times *ft)
{
    run_frame_times tmp;
    if (!ft) ft = &tmp;
    memset(ft, 0, sizeof *ft);
    ft->recvd = clock_now();
    int32_t f;
    if (wire_get_i32(r, &f, m->e)) return MURAL_EPROTO;
    *frame = f;
    if (proto_get_times(r, ft->coll, 4) == 4) rtrace_clock(&m->tr, RUN_COLLECTOR, ft->coll[3], ft->recvd);
    image im;
    int ow, oh;
    run_out_size(m->p, &m->s, &ow, &oh);
    int rc = proto_get_image(r, (long)ow * oh, &im, m->e);
    if (rc) { err_prefix(m->e, "collector sent a bad frame"); return rc; }
    if (im.width != ow || im.height != oh || im.x || im.y || !im.rgba8) {
        image_fini(&im);
        return err_set(m->e, MURAL_EPROTO, "collector sent frame %d of the wrong size", f);
    }
    ft->decoded = clock_now();
    run_master_note_empty(m, f, &im);
    if (m->hooks && m->hooks->take_frame) rc = m->hooks->take_frame(m->hooks->ud, f, &im, m->e);
    else if (m->sink && m->sink->frame) rc = m->sink->frame(m->sink->ud, f, &im, m->e);
    image_fini(&im);
    if (rc) return rc;
    ft->delivered = clock_now();
    ft->interval = ft->delivered - m->last_delivered;
    m->last_delivered = ft->delivered;
    m->res->frames++;
    m->last_progress = ft->delivered;
    rtrace_add(&m->tr, RUN_COLLECTOR, f, "finish", ft->coll[0], ft->coll[2]);
    rtrace_add(&m->tr, RUN_COLLECTOR, f, "send", ft->coll[3],
               ft->recvd - (isfinite(m->tr.off[RUN_COLLECTOR]) ? m->tr.off[RUN_COLLECTOR] : 0));
    rtrace_add(&m->tr, RUN_MASTER, f, "decode", ft->recvd, ft->decoded);
    rtrace_add(&m->tr, RUN_MASTER, f, "deliver", ft->decoded, ft->delivered);
    return 0;
}

void run_stats_frame_times(const run_master_ctx *m, const run_frame_times *ft, char *js,
                           size_t *k, size_t cap)
{
    if (*k >= cap) return;
    double sent = rtrace_to_master(&m->tr, RUN_COLLECTOR, ft->coll[3]);
    double send = ft->coll[3] > 0 && ft->recvd >= sent ? ft->recvd - sent : 0;
    int n = snprintf(js + *k, cap - *k,
                     ", \"collector\": {\"finish_s\": %.6f, \"encode_s\": %.6f, \"send_s\": %.6f}, "
                     "\"master\": {\"decode_s\": %.6f, \"deliver_s\": %.6f}",
                     ft->coll[1] - ft->coll[0], ft->coll[2] - ft->coll[1], send,
                     ft->decoded - ft->recvd, ft->delivered - ft->decoded);
    if (n > 0) *k += (size_t)n;
    if (*k > cap) *k = cap;
}

int run_master_poll(run_master_ctx *m, int written, void **buf, wire_reader *r, int *type,
                    int *from, int *dead)
{
    size_t len;
    *dead = -1;
    *from = -1;
    int rc = run_recv(m->c, COMM_ANY, buf, &len, from);
    if (rc == MURAL_ETIMEDOUT) {
        if (clock_now() - m->last_progress > m->p->timeout)
            return err_set(m->e, MURAL_ETIMEDOUT, "no progress for %g s (%d of %d frames written)",
                           m->p->timeout, written, m->count);
        return 0;
    }
    if (rc == MURAL_EPEER) {
        if (*from == RUN_COLLECTOR && !m->collector_lost_ok)
            return err_set(m->e, MURAL_EPEER, "the collector (rank 1) died");
        if (*from >= RUN_COLLECTOR) *dead = *from;
        return 0;
    }
    if (rc) return err_set(m->e, rc, "receiving: %s", err_str(rc));
    if (proto_open(*buf, len, r, type) != 0) {      /* an empty message: ignore it */
        mem_free(*buf);
        *buf = NULL;
        return 0;
    }
    return 1;
}

/* Waits until every worker reported M_READY.  A worker's M_ERROR or death fails the run. */
int run_master_turn(run_master_ctx *m, int written, const run_mode_ops *ops, void *x)
{
    void *buf;
    wire_reader r;
    int type, from, dead;
    int got = run_master_poll(m, written, &buf, &r, &type, &from, &dead);
    if (got == MURAL_ETIMEDOUT && ops->owes) {    /* name who the run was waiting for */
        char who[160] = "", msg[sizeof m->e->msg];
        size_t n = 0;
        for (int k = RUN_FIRST_NODE; k < m->nranks && n + 16 < sizeof who; k++)
            if (m->alive[k] && ops->owes(x, k))
                n += (size_t)snprintf(who + n, sizeof who - n, "%s%s %d", n ? ", " : "",
                                      k < RUN_FIRST_NODE + m->P ? "node" : "compositor", k);
        if (n) {
            snprintf(msg, sizeof msg, "%s", m->e ? m->e->msg : "");
            err_set(m->e, MURAL_ETIMEDOUT, "%s; waiting for %s", msg, who);
        }
    }
    if (got < 0) return got;
    if (got == 0) return dead >= 0 && m->alive[dead] ? ops->died(x, dead) : 0;
    int rc = ops->handle(x, type, &r, from);
    mem_free(buf);
    return rc;
}

static int wait_ready(run_master_ctx *m)
{
    int need = m->nranks - 1;
    unsigned char *ready = mem_calloc((size_t)m->nranks, 1);
    if (!ready) return err_set(m->e, MURAL_ENOMEM, "out of memory");
    int rc = 0;
    double t0 = clock_now();
    while (need > 0 && !rc) {
        void *buf;
        size_t len;
        int from = -1;
        rc = run_recv(m->c, COMM_ANY, &buf, &len, &from);
        if (rc == MURAL_ETIMEDOUT) {
            rc = clock_now() - t0 > m->p->timeout
                     ? err_set(m->e, MURAL_ETIMEDOUT, "%d worker%s not ready after %.0f s", need,
                               need == 1 ? "" : "s", m->p->timeout)
                     : 0;
            continue;
        }
        if (rc == MURAL_EPEER) {
            rc = err_set(m->e, MURAL_EPEER, "%s %d died during setup",
                         from == RUN_COLLECTOR ? "collector" : "node", from);
            break;
        }
        if (rc) { err_set(m->e, rc, "receiving: %s", err_str(rc)); break; }
        wire_reader r;
        int type = 0;
        if (proto_open(buf, len, &r, &type) == 0) {
            if (type == M_READY && !ready[from]) {
                /* the tail after the worker's fields: its clock when it sent this */
                double t[1];
                int64_t skip;
                if (from != RUN_COLLECTOR) { wire_get_i64(&r, &skip, NULL); wire_get_i64(&r, &skip, NULL); }
                if (proto_get_times(&r, t, 1) == 1) rtrace_clock(&m->tr, from, t[0], clock_now());
                ready[from] = 1;
                need--;
            } else if (type == M_ERROR) {
                rc = run_master_node_error(m, &r, from);
            }
        }
        mem_free(buf);
    }
    mem_free(ready);
    return rc;
}

int run_master(comm *c, const run_params *p, const run_source *src, const run_sink *sink,
               run_result *res, mural_error *e)
{
    return run_master_ex(c, p, src, sink, NULL, res, e);
}

int run_master_ex(comm *c, const run_params *p, const run_source *src, const run_sink *sink,
                  const run_hooks *h, run_result *res, mural_error *e)
{
    run_result dummy;
    if (!res) res = &dummy;
    memset(res, 0, sizeof *res);
    int rc = run_check_params(p, e);
    if (rc) return rc;
    if (comm_size(c) < 3 || comm_rank(c) != RUN_MASTER)
        return err_set(e, MURAL_EINVAL, "a run needs a master, a collector and at least one node");
    run_master_ctx m;
    memset(&m, 0, sizeof m);
    m.c = c; m.p = p; m.sink = sink; m.hooks = h; m.res = res; m.e = e;
    m.nranks = comm_size(c);
    m.C = p->mode == RUN_SORT_LAST ? p->compositors : 0;
    m.P = m.nranks - RUN_FIRST_NODE - m.C;
    if (m.P < 1)
        return err_set(e, MURAL_EINVAL, "%d ranks leave no render node besides %d compositors",
                       m.nranks, m.C);
    if ((rc = run_sl_compositors_check(p, m.P, e)) != 0) return rc;
    if ((rc = run_load_scene(src, p, &m.s, e)) != 0) return rc;
    run_frame_range(p, &m.s, &m.first, &m.count);
    m.alive = mem_alloc((size_t)m.nranks);
    if (!m.alive || rtrace_init(&m.tr, m.nranks, h && h->event) != 0) {
        mem_free(m.alive);
        rtrace_fini(&m.tr);
        return err_set(e, MURAL_ENOMEM, "out of memory");
    }
    memset(m.alive, 1, (size_t)m.nranks);
    double saved_timeout = c->timeout;
    comm_set_timeout(c, 0.25);          /* the loops poll so they can check for no progress */
    wire_buf b;
    wire_buf_init(&b);
    if ((rc = proto_pack_setup(&b, p, src)) != 0) err_set(e, rc, "cannot pack the setup");
    for (int r = 1; !rc && r < m.nranks; r++)
        if ((rc = proto_send(c, r, &b)) != 0) err_set(e, rc, "cannot reach rank %d", r);
    wire_buf_fini(&b);
    double t0 = clock_now();
    if (!rc && p->mode == RUN_SORT_LAST) rc = run_master_sl_setup(&m);
    double t_part = clock_now();
    if (!rc) rc = wait_ready(&m);
    res->partition_s = t_part - t0;
    res->load_s = clock_now() - t_part;
    /* start-up on the timeline: the sort-last partition, then the workers loading */
    rtrace_add(&m.tr, RUN_MASTER, -1, "partition", t0, t_part);
    rtrace_add(&m.tr, RUN_MASTER, -1, "wait", t_part, clock_now());
    m.last_progress = clock_now();
    m.last_delivered = m.last_progress;
    if (!rc) rc = p->mode == RUN_SORT_FIRST ? run_master_sf(&m) : run_master_sl(&m);
    res->seconds = clock_now() - t0;
    for (int r = 1; r < m.nranks; r++)
        if (m.alive[r]) proto_send_type(c, r, M_QUIT);
    comm_set_timeout(c, saved_timeout);
    rtrace_emit(&m.tr, h);
    rtrace_fini(&m.tr);
    mem_free(m.alive);
    return rc;
}
