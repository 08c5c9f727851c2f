/* Sort-last without its collector (doc/sort-last.md, "Losing a node"): when the collector
 * task dies the master takes its place.  It begins a new epoch with the same render nodes
 * (sl_recover.c) whose M_SLREPART names rank 0 as the collector, so the compositing root
 * sends each finished frame to the master; the master assembles it with the collector's own
 * code (render/run/assemble.h, one piece covering the frame) and finishes it as the
 * collector would (job_finish_move), so the frames are the same bytes.  The frames the
 * collector had not delivered are redone. */
#include "render/run/sl_master.h"
#include "core/clock.h"
#include "core/mem.h"
#include "render/run/assemble.h"
#include "render/scene/job.h"

#include <stdio.h>
#include <string.h>

int run_sl_collector_lost(sl *x)
{
    run_master_ctx *m = x->m;
    if (m->C > 0 || x->fail_frame >= 0 || x->own)
        return err_set(m->e, MURAL_EPEER, "the collector (rank 1) died");
    int alive = 0;
    for (int r = RUN_FIRST_NODE; r < RUN_FIRST_NODE + x->P; r++) alive += m->alive[r];
    if (!alive) return err_set(m->e, MURAL_EPEER, "the collector (rank 1) died");
    int rc = collect_create(m->s.width, m->s.height, run_piece_planes(m->p, &m->s),
                            2 * m->p->in_flight + 4, &x->own);
    if (rc) return err_set(m->e, rc, "cannot collect the frames in place of the collector");
    return run_sl_recover_begin(x, RUN_COLLECTOR);
}

void run_sl_own_fini(sl *x)
{
    collect_destroy(x->own);
    x->own = NULL;
}

/* Hands the finished frame i (RGBA8) to the sink as run_master_frame does. */
static int deliver(sl *x, int f, image *out, run_frame_times *ft)
{
    run_master_ctx *m = x->m;
    int rc;
    ft->decoded = clock_now();
    run_master_note_empty(m, f, out);
    if (m->hooks && m->hooks->take_frame) rc = m->hooks->take_frame(m->hooks->ud, f, out, m->e);
    else if (m->sink && m->sink->frame) rc = m->sink->frame(m->sink->ud, f, out, m->e);
    else rc = 0;
    if (rc) return rc;
    ft->delivered = clock_now();
    ft->interval = ft->delivered - m->last_delivered;
    m->last_delivered = ft->delivered;
    m->last_progress = ft->delivered;
    m->res->frames++;
    return 0;
}

int run_sl_own_piece(sl *x, wire_reader *r, int from)
{
    run_master_ctx *m = x->m;
    run_frame_times ft;
    memset(&ft, 0, sizeof ft);
    ft.recvd = clock_now();
    int32_t f = -1, pc = -1;
    if (wire_get_i32(r, &f, NULL) || wire_get_i32(r, &pc, NULL) || pc != 0)
        return err_set(m->e, MURAL_EPROTO, "node %d sent a bad frame", from);
    int i = f - m->first;
    if (i < 0 || i >= m->count)
        return err_set(m->e, MURAL_EPROTO, "node %d sent frame %d", from, f);
    if (x->written[i]) return 0;                       /* a copy: taken already */
    image im, full, out;
    int rc = proto_get_image(r, (long)m->s.width * m->s.height, &im, m->e);
    if (rc) {
        err_prefix(m->e, "a node sent a bad frame");
        return rc;
    }
    img_rect all = { 0, 0, m->s.width, m->s.height };
    if (collect_complete(x->own, f) == MURAL_ENOENT) rc = collect_begin(x->own, f, &all, 1, m->e);
    if (!rc) rc = collect_add(x->own, f, 0, &im, m->e);
    image_fini(&im);
    if (rc < 0) {
        collect_drop(x->own, f);
        char pre[64];
        snprintf(pre, sizeof pre, "frame %d from node %d", f, from);
        err_prefix(m->e, pre);
        return rc;
    }
    if (collect_complete(x->own, f) != 1) return 0;
    if ((rc = collect_take(x->own, f, &full)) != 0)
        return err_set(m->e, rc, "frame %d: cannot take it", f);
    if ((rc = run_finish_frame(m->p, &m->s, &full, &out, m->e)) != 0) return rc;
    rc = deliver(x, f, &out, &ft);
    image_fini(&out);
    if (rc) return rc;
    x->ft[i] = ft;
    x->written[i] = 1;
    x->nwritten++;
    run_sl_frame_written(x, ft.interval);
    run_sl_try_emit(x);
    return 0;
}
