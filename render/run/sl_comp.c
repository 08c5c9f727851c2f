/* Sort-last with separate compositing tasks: PVR's pipelined compositing tree in a run
 * (doc/sort-last.md, "Pipelined tree with compositors").
 *
 * With run_params.compositors = C >= 1 (compose "tree"), ranks 2 .. P+1 render and ranks
 * P+2 .. P+1+C only composite.  Render nodes hand each frame's sub-image to the pipeline
 * (comp_pipe_submit) and go on to the next frame; compositing tasks run their K operations
 * of every frame (comp_pipe_compose, K = ceil((P-1)/C)); the task running the top operation
 * is the pipeline's root: it collects the frame and streams it to the collector as the
 * frame's one piece.  Up to run_params.in_flight frames are in flight on every edge of the
 * tree (the pipe's depth), so renderers run ahead of compositors by at most that.
 *
 * A compositing task loads no scene data.  For a volume it takes the master's kd tree
 * (M_SLPART, the same message the render nodes get) and computes each frame's visibility
 * order from the eye, as the render nodes do in the lockstep path; the pipeline's tree is
 * built over rank order, which is the kd tree's shape (render/compose/compose.h), so that
 * order decides which child of each operation is in front.  It reports every frame to the
 * master (M_SLDONE: render 0, its compositing CPU, bytes sent). */
#include "render/run/common.h"
#include "core/clock.h"
#include "core/mem.h"
#include "core/prec.h"
#include "net/comm_sub.h"
#include "render/compose/compose.h"
#include "render/scene/load.h"

#include <stdio.h>
#include <string.h>

typedef struct compositor {
    comm             *c, *sub;
    const run_params *p;
    const scene      *s;
    int               P, is_volume;
    part_tree         tree;
    volume            info;
    comp_pipe        *pipe;
    int               stopped;       /* the master said stop while this rank waited */
    mural_error      *e;
} compositor;

/* Frame f, the nth of the range (1-based), as the pipeline's frame nth - 1. */
static int comp_frame(compositor *k, int f, int nth, wire_buf *b)
{
    const run_params *p = k->p;
    int me = comm_rank(k->c);
    if (run_fail_here(p, me, nth) && p->fail_mode != 1)
        return err_set(k->e, MURAL_EPEER, "compositor %d: injected failure in frame %d", me, f);
    int root = (comp_pipe_roles(k->pipe) & COMP_ROLE_ROOT) != 0;
    if (run_fail_here(p, me, nth) && !root)
        return err_set(k->e, MURAL_EPROTO, "compositor %d: injected error in frame %d", me, f);
    int order[PART_MAX_PARTS], *op = NULL;
    if (k->is_volume) {
        run_sl_frame_order(&k->tree, k->s->vol[0].tet ? NULL : &k->info, k->s, f, order);
        op = order;
    }
    uint64_t sent0 = comm_bytes_sent(k->c);
    double c0 = clock_thread_cpu();
    double t[7] = { clock_now(), 0, 0, 0, 0, 0, 0 };
    t[1] = t[2] = t[0];                             /* no lead wait, no render */
    int rc = comp_pipe_compose(k->pipe, nth - 1, op, k->e);
    t[3] = t[4] = t[5] = clock_now();
    image out = { 0 };
    if (!rc && root) {
        rc = comp_pipe_collect(k->pipe, nth - 1, &out, k->e);
        if (!rc) {
            proto_begin(b, M_PIECE);
            wire_put_i32(b, f);
            wire_put_i32(b, 0);
            t[3] = clock_now();
            rc = proto_put_image(b, &out, p->zlib, k->e);
            t[4] = clock_now();
            if (!rc && run_fail_here(p, me, nth))
                b->len -= (b->len - 9) / 2;              /* fail_mode 1: truncated */
            if (!rc && (rc = proto_send(k->c, RUN_COLLECTOR, b)) != 0)
                err_set(k->e, rc, "cannot reach the collector");
            t[5] = clock_now();
        }
    }
    image_fini(&out);
    double c1 = clock_thread_cpu();
    if (rc) {
        char pre[96];
        snprintf(pre, sizeof pre, "compositor %d in frame %d", me, f);
        err_prefix(k->e, pre);
        return rc;
    }
    proto_begin(b, M_SLDONE);
    wire_put_i32(b, f);
    wire_put_double(b, 0.0);
    wire_put_double(b, c1 - c0);
    wire_put_i64(b, (int64_t)(comm_bytes_sent(k->c) - sent0));
    wire_put_i64(b, 0);
    wire_put_i64(b, 0);
    t[6] = clock_now();
    proto_put_times(b, t, 7);
    return proto_send(k->c, RUN_MASTER, b);
}

int run_comp_sl(comm *c, const run_params *p, const scene *s, mural_error *e)
{
    compositor k;
    memset(&k, 0, sizeof k);
    k.c = c; k.p = p; k.s = s; k.e = e;
    k.P = comm_size(c) - RUN_FIRST_NODE - p->compositors;
    k.is_volume = run_piece_planes(p, s) == IMG_RGBAF;
    wire_buf b;
    wire_buf_init(&b);
    int rc = run_sl_compositors_check(p, k.P, e);
    int tet = s->nvolumes > 0 && s->vol[0].tet;   /* world-space tree, no grid */
    if (!rc && k.is_volume && (tet || (rc = load_volume_info(s, 0, &k.info, e)) == 0)) {
        void *buf;
        size_t len;
        rc = run_sl_wait_master(c, p->timeout, M_SLPART, &buf, &len, e);
        if (rc == 0) {
            wire_reader r;
            int type;
            proto_open(buf, len, &r, &type);
            rc = run_sl_unpack_tree(&r, k.P, tet ? NULL : k.info.dim, &k.tree, e);
            mem_free(buf);
        }
    }
    if (rc == 1) goto done;                            /* stopped before it began */
    if (!rc) rc = run_sl_sub_create(c, k.P + p->compositors, p, &k.stopped, &k.sub, e);
    if (!rc) {
        comp_params cp;
        run_sl_pipe_params(p, s, k.P, k.is_volume, &cp);
        rc = comp_pipe_create(k.sub, &cp, p->in_flight, &k.pipe, e);
    }
    if (rc) proto_send_error(c, RUN_MASTER, rc, e);
    else if ((rc = run_sl_ready_go(c, p, &b, 0, 0, e)) == 1) goto done;
    int first, count;
    run_frame_range(p, s, &first, &count);
    for (int i = 0; !rc && i < count; i++) {
        if (run_sl_master_quit(c)) goto done;
        rc = comp_frame(&k, first + i, i + 1, &b);
        if (rc && k.stopped) goto done;                 /* the run stopped elsewhere */
        if (rc) run_sl_frame_failed(c, p, i + 1, rc, e);
    }
    if (!rc) {                                          /* wait for the master's stop */
        void *buf;
        size_t len;
        rc = run_sl_wait_master(c, p->timeout, M_QUIT, &buf, &len, e);
    }
done:
    if (k.stopped) rc = 0;
    comp_pipe_destroy(k.pipe);
    comm_destroy(k.sub);
    wire_buf_fini(&b);
    part_tree_fini(&k.tree);
    return rc == 1 ? 0 : rc;
}
