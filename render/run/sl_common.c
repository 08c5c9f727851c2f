/* Sort-last helpers the render nodes and the compositing tasks share: waiting for the
 * master, noticing its stop, the per-frame visibility order of the kd tree's leaves, the
 * checks and parameters of the pipelined compositing tree, and the nodes' own communicator
 * (ranks 2.. renumbered from 0) whose receives also watch for the master's M_QUIT. */
#include "render/run/common.h"
#include "core/clock.h"
#include "core/mem.h"
#include "core/prec.h"
#include "net/comm_sub.h"
#include "render/compose/compose.h"

#include <stdio.h>
#include <string.h>

int run_sl_wait_master(comm *c, double timeout, int want, void **buf, size_t *len,
                       mural_error *e)
{
    double t0 = clock_now();
    for (;;) {
        int rc = run_recv(c, RUN_MASTER, buf, len, NULL);
        if (rc == MURAL_ETIMEDOUT) {
            if (clock_now() - t0 > timeout) return err_set(e, rc, "no word from the master");
            continue;
        }
        if (rc) return err_set(e, rc, "waiting for the master: %s", err_str(rc));
        wire_reader r;
        int type = 0;
        if (proto_open(*buf, *len, &r, &type) == 0 && type == M_QUIT) {
            mem_free(*buf);
            *buf = NULL;
            return 1;
        }
        if (type == want) return 0;
        mem_free(*buf);
    }
}

int run_sl_master_quit(comm *c)
{
    double saved = c->timeout;
    comm_set_timeout(c, 0);
    void *buf;
    size_t len;
    int quit = 0;
    while (!quit && run_recv(c, RUN_MASTER, &buf, &len, NULL) == 0) {
        wire_reader r;
        int type = 0;
        if (proto_open(buf, len, &r, &type) == 0 && type == M_QUIT) quit = 1;
        mem_free(buf);
    }
    comm_set_timeout(c, saved);
    return quit || !comm_peer_alive(c, RUN_MASTER);
}

void run_sl_frame_order(const part_tree *t, const volume *info, const scene *s, int f,
                        int *order)
{
    /* the eye in index space, shifted half a voxel: a cut at sample c is the boundary
     * face(c) = c - 1/2 between the boxes (render/volume/volume.h) */
    camera cam = scene_camera(s, f);
    double eye[3] = { cam.eye.x, cam.eye.y, cam.eye.z };
    if (info) {
        part_world_to_index(info->origin, info->spacing, cam.eye, eye);
        for (int a = 0; a < 3; a++) eye[a] += 0.5;
    }
    part_order(t, eye, order);
}

int run_sl_compositors_check(const run_params *p, int P, mural_error *e)
{
    int C = p->compositors;
    if (C == 0) return 0;
    if (C < 0)                         /* the nodes check what came over the wire */
        return err_set(e, MURAL_EINVAL, "compositors must be >= 0 (%d given)", C);
    if (p->mode != RUN_SORT_LAST || strcmp(p->compose, "tree") != 0)
        return err_set(e, MURAL_EINVAL, "compositors need sort-last with --compose tree");
    if (P < 2)
        return err_set(e, MURAL_EINVAL, "compositors need at least 2 render nodes (%d given)", P);
    if (C > P - 1)
        return err_set(e, MURAL_EINVAL, "%d render nodes make %d compositing operations: at "
                       "most %d compositors (%d given)", P, P - 1, P - 1, C);
    int K = (P - 1 + C - 1) / C, used = (P - 1 + K - 1) / K;
    if (used != C)
        return err_set(e, MURAL_EINVAL, "%d compositors for %d operations: K = %d operations "
                       "each fills only %d of them; use %d", C, P - 1, K, used, used);
    return 0;
}

void run_sl_pipe_params(const run_params *p, const scene *s, int P, int is_volume,
                        comp_params *cp)
{
    memset(cp, 0, sizeof *cp);
    cp->op = is_volume ? COMP_OVER : COMP_DEPTH;
    cp->width = s->width;
    cp->height = s->height;
    cp->tag = 0;
    cp->compositors = p->compositors;
    cp->precision = p->precision ? p->precision : PREC_FLOAT;
    cp->zlib = p->zlib > 0 ? p->zlib : 0;   /* --zlib 1..9 on the pieces, as the lockstep path */
    cp->root = comp_pipe_top_rank(cp, P + p->compositors);
}

/* The nodes' communicator, stoppable: its receives wait in slices of STOP_SLICE seconds
 * and between slices look for the master's M_QUIT (or its death) on the parent, so a rank
 * blocked on a peer that has stopped cleanly (the run failed elsewhere) stops too instead
 * of waiting out the timeout.  It owns the sub communicator it wraps. */
#define STOP_SLICE 0.2

typedef struct stop_comm {
    comm  base;
    comm *inner, *parent;
    int  *stopped;
    run_sl_stash *stash;   /* NULL, or where the master's M_SLREPART is kept */
} stop_comm;

static int sc_send(comm *c, int dest, int tag, const void *buf, size_t len)
{
    return comm_send(((stop_comm *)c)->inner, dest, tag, buf, len);
}

static int sc_recv(comm *c, int src, int tag, double timeout, void **buf, size_t *len,
                   int *from)
{
    stop_comm *s = (stop_comm *)c;
    double t0 = clock_now();
    for (;;) {
        double left = timeout < 0 ? STOP_SLICE : timeout - (clock_now() - t0);
        comm_set_timeout(s->inner, left < STOP_SLICE ? (left > 0 ? left : 0) : STOP_SLICE);
        int rc = comm_recv(s->inner, src, tag, buf, len, from);
        if (rc != MURAL_ETIMEDOUT) return rc;
        int v = s->stash ? run_sl_poll_master(s->parent, s->stash) : run_sl_master_quit(s->parent);
        if (*s->stopped || v == 1) {
            *s->stopped = 1;
            return MURAL_ECLOSED;
        }
        if (v == 2) return MURAL_ECLOSED;     /* re-partitioned: this epoch is over */
        if (timeout >= 0 && clock_now() - t0 >= timeout) return MURAL_ETIMEDOUT;
    }
}

static int sc_alive(comm *c, int rank) { return comm_peer_alive(((stop_comm *)c)->inner, rank); }

static void sc_destroy(comm *c)
{
    comm_destroy(((stop_comm *)c)->inner);
    mem_free(c);
}

static const comm_ops stop_ops = { "sl-stoppable", sc_send, sc_recv, sc_destroy, sc_alive };

int run_sl_sub_create(comm *c, int ranks, const run_params *p, int *stopped, comm **sub,
                      mural_error *e)
{
    *sub = NULL;
    int *map = mem_alloc_array((size_t)ranks, sizeof *map);
    if (!map) return err_set(e, MURAL_ENOMEM, "out of memory");
    for (int i = 0; i < ranks; i++) map[i] = RUN_FIRST_NODE + i;
    int rc = run_sl_sub_create_map(c, map, ranks, RUN_SL_TAG_BASE, p, stopped, NULL, sub, e);
    mem_free(map);
    return rc;
}

int run_sl_sub_create_map(comm *c, const int *map, int ranks, int tag_offset,
                          const run_params *p, int *stopped, run_sl_stash *stash, comm **sub,
                          mural_error *e)
{
    *sub = NULL;
    comm *inner;
    int rc = comm_sub_create(c, map, ranks, tag_offset, &inner);
    if (rc) return err_set(e, rc, "cannot make the nodes' communicator");
    stop_comm *s = mem_calloc(1, sizeof *s);
    if (!s) {
        comm_destroy(inner);
        return err_set(e, MURAL_ENOMEM, "out of memory");
    }
    s->base.ops = &stop_ops;
    s->base.rank = comm_rank(inner);
    s->base.size = comm_size(inner);
    s->inner = inner;
    s->parent = c;
    s->stopped = stopped;
    s->stash = stash;
    *sub = &s->base;
    comm_set_timeout(*sub, p->timeout);
    return 0;
}

int run_sl_ready_go(comm *c, const run_params *p, wire_buf *b, int64_t bytes, int64_t tris,
                    mural_error *e)
{
    proto_begin(b, M_READY);
    wire_put_i64(b, bytes);
    wire_put_i64(b, tris);
    double now = clock_now();
    proto_put_times(b, &now, 1);
    int rc = proto_send(c, RUN_MASTER, b);
    if (rc) {
        err_set(e, rc, "cannot reach the master");
        proto_send_error(c, RUN_MASTER, rc, e);
        return rc;
    }
    void *buf;
    size_t len;
    rc = run_sl_wait_master(c, p->timeout, M_SLGO, &buf, &len, e);
    if (rc == 0) mem_free(buf);
    return rc;
}

void run_sl_frame_failed(comm *c, const run_params *p, int nth, int rc, mural_error *e)
{
    if (!(run_fail_here(p, comm_rank(c), nth) && p->fail_mode != 1))
        proto_send_error(c, RUN_MASTER, rc, e);         /* an injected death is silent */
}
