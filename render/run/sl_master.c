/* Sort-last on the master (doc/sort-last.md).
 *
 * Setup: for a volume scene the master builds the min/max brick grid by reading the volume
 * slab by slab (each slab freed before the next is read, so it never holds more than a
 * slab), marks the bricks the transfer function makes non-empty, builds the content-
 * balanced kd tree under a memory budget (render/partition/) and sends the tree to every
 * node (M_SLPART); node rank 2 + i renders leaf i.  Meshes inside a volume (the mixed
 * renderer) use the volume's tree with each brick weighted by its content and the
 * triangles whose centroids it holds (mixed_weights; doc/sort-last.md "Mixed scenes").
 * For a mesh scene it streams the meshes
 * (render/scene/meshshare.h: one vertex at a time, never a whole mesh) into a histogram of vertex
 * counts on a cell grid over the world bounding box, builds the kd tree over the cells
 * balancing those counts (part_kd_cells) and sends grid and tree (M_SLPART).
 *
 * Frame loop: the nodes go through every frame by themselves (render, composite, the
 * compositing root streams the finished frame to the collector as the one piece of the
 * frame); the master only declares a one-piece layout per frame to the collector, a few
 * frames ahead, writes the frames the collector finishes, and writes one stats line per
 * frame once every node's M_SLDONE for it is in.
 *
 * Losing a render node, a hung one or the collector, without compositing tasks: recovered
 * (sl_recover.c, sl_collect.c: a new partition over the survivors, the frames redone).
 *
 * Failure otherwise: a node that dies stops the run with "node R died during frame F" (F:
 * the frame after the last one it reported done).  Nodes that lose a compositing partner report
 * errors of their own (MURAL_EPEER, or a closed connection over TCP); those may be only
 * symptoms, so after any node error the master waits a moment (SL_GRACE) for the death
 * notice of a node that reported nothing, and names that one; if none comes it reports
 * the first error. */
#include "render/run/sl_master.h"
#include "core/clock.h"
#include "core/mem.h"
#include "core/prec.h"
#include "render/scene/load.h"
#include "render/scene/job.h"
#include "render/scene/loadvol.h"
#include "render/tet/tet.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define SL_BRICK 8           /* cells per brick side, as the volume renderer's grid */
#define SL_BUDGET_SLACK 0.10 /* a node owns at most 1.1 / P of the samples */
#define SL_GRACE 2.0         /* seconds to wait for the death behind a peer error */
#define SL_FAIL_WAIT 10.0    /* at most this long for the frames before a failed one */
#define SL_CPU_MAX 1e9       /* seconds: a frame report's CPU times beyond are refused */
/* Mixed scenes: one triangle costs about 1/64 of a non-empty brick (8^3 cells: about a
 * thousand samples when a voxel covers a pixel, against a triangle's set-up and few
 * fragments); doc/sort-last.md, "Mixed scenes" */
#define SL_MIXED_TRI_WEIGHT (1.0 / 64)

/* Mixed scene: the triangles of every mesh counted in the brick holding their centroid
 * (world point in the volume's index space, clamped to the grid: triangles outside the
 * volume count in the nearest edge brick, whose box reaches to infinity for fragments),
 * times SL_MIXED_TRI_WEIGHT.  The master loads the meshes whole for this (and frees them).
 * OUT: *out, one weight per brick (mem_free it). */
static int mixed_weights(run_master_ctx *m, const volume *info, const part_bricks *b,
                         double **out)
{
    const scene *s = &m->s;
    size_t nb = (size_t)b->n[0] * (size_t)b->n[1] * (size_t)b->n[2];
    double *w = mem_calloc(nb, sizeof *w);
    if (!w) return err_set(m->e, MURAL_ENOMEM, "out of memory");
    mesh *ms;
    int rc = load_meshes(s, &ms, m->e);
    if (rc) {
        mem_free(w);
        return rc;
    }
    for (int i = 0; i < s->nmeshes; i++)
        for (size_t t = 0; t < ms[i].ntris; t++) {
            vec3 c = v3(0, 0, 0);
            for (int k = 0; k < 3; k++) {
                const float *p = ms[i].pos + 3 * (size_t)ms[i].tri[3 * t + (size_t)k];
                c = v3_add(c, mat4_mul_point(s->mesh[i].xform, v3(p[0], p[1], p[2])));
            }
            double idx[3];
            part_world_to_index(info->origin, info->spacing, v3_scale(c, 1.0f / 3.0f), idx);
            size_t x = 0;
            for (int a = 2; a >= 0; a--) {
                double q = floor(idx[a] / b->brick);
                int bi = !(q > 0) ? 0 : q >= b->n[a] - 1 ? b->n[a] - 1 : (int)q;
                x = x * (size_t)b->n[a] + (size_t)bi;
            }
            w[x] += SL_MIXED_TRI_WEIGHT;
        }
    load_free_meshes(ms, s->nmeshes);
    *out = w;
    return 0;
}

/* Mesh scene: the vertex histogram on the cell grid, streamed (the master holds no mesh),
 * and the kd tree over it.  OUT: *g, *t. */
static int mesh_tree(run_master_ctx *m, int P, ms_grid *g, part_tree *t)
{
    double *w = NULL;
    int rc = ms_scan(&m->s, MS_GRID_MAX, g, &w, m->e);
    if (!rc) rc = part_kd_cells(g->n, w, P, t, m->e);
    mem_free(w);
    return rc;
}

/* Tetrahedral scene: the seed's partition over the mesh's vertices (render/tet/split.c),
 * world-space cuts; the master holds the mesh only while it cuts. */
static int tet_tree(run_master_ctx *m, int P, part_tree *t)
{
    tetmesh tm;
    int rc = job_load_tet(&m->s, 0, &tm, m->e);
    if (rc) return rc;
    double (*box)[6] = mem_alloc_array((size_t)P, sizeof *box);
    rc = box ? tr_partition(&tm, P, t, box, m->e) : err_set(m->e, MURAL_ENOMEM, "out of memory");
    mem_free(box);
    tetmesh_fini(&tm);
    return rc;
}

int run_master_sl_part(run_master_ctx *m, int P, wire_buf *w)
{
    const scene *s = &m->s;
    int is_mesh = run_piece_planes(m->p, s) != IMG_RGBAF;
    part_tree t;
    memset(&t, 0, sizeof t);
    ms_grid g;
    int rc = 0;
    if (s->nvolumes > 0 && s->vol[0].tet) {   /* doc/irregular.md, "Sort-last" */
        rc = tet_tree(m, P, &t);
        goto pack;
    }
    if (is_mesh) {
        rc = mesh_tree(m, P, &g, &t);
        goto pack;
    }
    volume info;
    if ((rc = load_volume_info(s, 0, &info, m->e)) != 0) return rc;
    part_bricks b;
    if ((rc = part_bricks_init(&b, info.dim, SL_BRICK)) != 0)
        return err_set(m->e, rc, "cannot make the brick grid of a %dx%dx%d volume", info.dim[0],
                       info.dim[1], info.dim[2]);
    /* slabs of whole bricks, about 1/(2P) of the volume each */
    int thick = info.dim[2] / (2 * P);
    thick -= thick % SL_BRICK;
    if (thick < SL_BRICK) thick = SL_BRICK;
    for (int z = 0; z < info.dim[2] && !rc; z += thick) {
        int lo[3] = { 0, 0, z }, hi[3] = { info.dim[0], info.dim[1], z + thick };
        if (hi[2] > info.dim[2]) hi[2] = info.dim[2];
        volume v;
        if ((rc = load_volume(s, 0, lo, hi, &v, m->e)) != 0) break;
        rc = part_bricks_add_volume(&b, &v);
        volume_fini(&v);
        if (rc) err_set(m->e, rc, "brick grid: slab %d..%d", lo[2], hi[2]);
    }
    if (!rc && run_is_mixed(m->p, s)) {
        double *tw = NULL;
        if ((rc = mixed_weights(m, &info, &b, &tw)) == 0)
            rc = part_kd_volume_weighted(&b, &s->vol[0].tf, tw, P, &t, m->e);
        mem_free(tw);
    } else if (!rc) {
        rc = part_kd_volume_budget(&b, &s->vol[0].tf, P, SL_BUDGET_SLACK, &t, m->e);
    }
    part_bricks_fini(&b);
pack:
    if (!rc) {
        rc = is_mesh ? run_sl_pack_mesh_part(w, &g, &t) : run_sl_pack_tree(w, &t);
        if (rc) err_set(m->e, rc, "cannot pack the kd tree");
    }
    part_tree_fini(&t);
    return rc;
}

int run_master_sl_setup(run_master_ctx *m)
{
    int is_mesh = run_piece_planes(m->p, &m->s) != IMG_RGBAF;
    wire_buf w;
    wire_buf_init(&w);
    proto_begin(&w, M_SLPART);
    int rc = run_master_sl_part(m, m->P, &w);   /* volume compositors get the tree too */
    /* mesh compositors order nothing (depth): only the render nodes need the partition */
    int upto = is_mesh ? RUN_FIRST_NODE + m->P : m->nranks;
    for (int r = RUN_FIRST_NODE; !rc && r < upto; r++)
        if ((rc = proto_send(m->c, r, &w)) != 0) err_set(m->e, rc, "cannot reach node %d", r);
    wire_buf_fini(&w);
    return rc;
}

static int declare(sl *x)
{
    run_master_ctx *m = x->m;
    if (x->own) return 0;          /* collecting itself: frames are begun as they come */
    while (x->declared < m->count && x->declared - x->nwritten < m->p->in_flight + 1) {
        proto_begin(&x->b, M_LAYOUT);
        wire_put_i32(&x->b, m->first + x->declared);
        wire_put_i32(&x->b, 1);
        img_rect all = { 0, 0, m->s.width, m->s.height };
        proto_put_rect(&x->b, all);
        int rc = proto_send(m->c, RUN_COLLECTOR, &x->b);
        if (rc == MURAL_EPEER && m->collector_lost_ok) return 0;   /* its death notice follows */
        if (rc) return err_set(m->e, rc, "cannot reach the collector");
        x->declared++;
    }
    return 0;
}

static void emit(sl *x, int i)
{
    run_master_ctx *m = x->m;
    sl_done *d = x->rec[i];
    double rmax = 0, rmin = -1;
    for (int k = 0; k < x->P; k++) {
        if (!d[k].have) continue;            /* a node lost before it reported */
        if (d[k].render_cpu > rmax) rmax = d[k].render_cpu;
        if (rmin < 0 || d[k].render_cpu < rmin) rmin = d[k].render_cpu;
    }
    double lb = rmax > 0 ? rmin / rmax : 1.0;
    double t_first = 0;               /* the earliest start of a node on this frame */
    for (int k = 0; k < x->W; k++) {
        double t0 = rtrace_to_master(&m->tr, RUN_FIRST_NODE + k, d[k].t[0]);
        if (d[k].t[0] > 0 && (t_first == 0 || t0 < t_first)) t_first = t0;
    }
    const run_frame_times *ft = &x->ft[i];
    m->res->lb_mean += lb;
    if (x->emitted == 0 || lb < m->res->lb_min) m->res->lb_min = lb;
    if (m->sink && m->sink->stats) {
        char js[16384];
        int k = snprintf(js, sizeof js,
                         "{\"frame\": %d, \"mode\": \"sort-last\", \"compose\": \"%s\", "
                         "\"precision\": \"%s\", \"lb\": %.4f, \"wall_s\": %.6f, \"latency_s\": %.6f",
                         m->first + i, m->p->compose,
                         prec_name(m->p->precision ? m->p->precision : PREC_FLOAT), lb, ft->interval,
                         t_first > 0 ? ft->delivered - t_first : 0.0);
        size_t kk = (size_t)k;
        run_stats_frame_times(m, ft, js, &kk, sizeof js);
        k = (int)kk;
        if (k < (int)sizeof js - 16) k += snprintf(js + k, sizeof js - (size_t)k, ", \"nodes\": [");
        /* an entry is at most ~450 characters with on_done's limits */
        int sep = 0;
        for (int r = 0; r < x->W && k < (int)sizeof js - 500; r++) {
            const double *t = d[r].t;
            if (!d[r].have) continue;
            int first_entry = !sep;
            sep = 1;
            k += snprintf(js + k, sizeof js - (size_t)k,
                          "%s{\"rank\": %d, %s\"render_cpu_s\": %.6f, \"compose_cpu_s\": %.6f, "
                          "\"bytes_sent\": %lld, \"data_bytes\": %lld, \"pixels\": %lld, "
                          "\"stages\": {\"wait\": %.6f, \"render\": %.6f, \"composite\": %.6f, "
                          "\"encode\": %.6f, \"send\": %.6f}}",
                          first_entry ? "" : ", ", RUN_FIRST_NODE + r,
                          r >= x->P ? "\"role\": \"compositor\", " : "", d[r].render_cpu,
                          d[r].compose_cpu, d[r].bytes, d[r].data_bytes, d[r].pixels,
                          t[1] - t[0], t[2] - t[1], t[3] - t[2], t[4] - t[3], t[5] - t[4]);
        }
        if (k > (int)sizeof js - 3) k = (int)sizeof js - 3;   /* never past the buffer */
        snprintf(js + k, sizeof js - (size_t)k, "]}");
        m->sink->stats(m->sink->ud, js);
    }
    mem_free(x->rec[i]);
    x->rec[i] = NULL;
    x->emitted++;
}

void run_sl_try_emit(sl *x)
{
    while (x->emitted < x->m->count && x->written[x->emitted] &&
           x->ndone[x->emitted] >= x->expect[x->emitted])
        emit(x, x->emitted);
}

static int on_done(sl *x, wire_reader *r, int from)
{
    run_master_ctx *m = x->m;
    int32_t f;
    sl_done d;
    memset(&d, 0, sizeof d);
    int64_t bytes = 0, data = 0, pix = 0;
    if (wire_get_i32(r, &f, NULL) || wire_get_double(r, &d.render_cpu, NULL) ||
        wire_get_double(r, &d.compose_cpu, NULL) || wire_get_i64(r, &bytes, NULL) ||
        wire_get_i64(r, &data, NULL) || wire_get_i64(r, &pix, NULL))
        return err_set(m->e, MURAL_EPROTO, "node %d sent a bad frame report", from);
    /* CPU seconds and counts are printed into emit's fixed buffer: plausible values only */
    if (!(fabs(d.render_cpu) <= SL_CPU_MAX) || !(fabs(d.compose_cpu) <= SL_CPU_MAX) ||
        bytes < 0 || data < 0 || pix < 0)
        return err_set(m->e, MURAL_EPROTO, "node %d sent a bad frame report (CPU %g, %g s)",
                       from, d.render_cpu, d.compose_cpu);
    int i = f - m->first;
    if (i < 0 || i >= m->count) return err_set(m->e, MURAL_EPROTO, "node %d reported frame %d", from, f);
    if (from - RUN_FIRST_NODE >= x->W)
        return err_set(m->e, MURAL_EPROTO, "rank %d is no node of this run", from);
    if (!run_sl_report_counts(x, from, i)) return 0;   /* of a frame being redone */
    if (!x->rec[i] && !(x->rec[i] = mem_calloc((size_t)x->W, sizeof(sl_done))))
        return err_set(m->e, MURAL_ENOMEM, "out of memory");
    sl_done *slot = &x->rec[i][from - RUN_FIRST_NODE];
    if (slot->have && x->epoch > 0) return 0;     /* a frame redone after a loss */
    if (slot->have) return err_set(m->e, MURAL_EPROTO, "node %d reported frame %d twice", from, f);
    double ts[7];
    if (proto_get_times(r, ts, 7) == 7) {
        int ok = 1;
        for (int k = 1; k < 6; k++) ok &= ts[k] >= ts[k - 1];
        if (ok) {
            memcpy(d.t, ts, sizeof d.t);
            rtrace_clock(&m->tr, from, ts[6], clock_now());
            rtrace_add(&m->tr, from, f, "wait", ts[0], ts[1]);
            rtrace_add(&m->tr, from, f, "render", ts[1], ts[2]);
            rtrace_add(&m->tr, from, f, "composite", ts[2], ts[3]);
            rtrace_add(&m->tr, from, f, "encode", ts[3], ts[4]);
            rtrace_add(&m->tr, from, f, "send", ts[4], ts[5]);
        }
    }
    d.have = 1;
    d.bytes = bytes;
    d.data_bytes = data;
    d.pixels = pix;
    *slot = d;
    x->ndone[i]++;
    if (f > x->last_done[from]) x->last_done[from] = f;
    m->res->bytes += (unsigned long long)bytes;
    m->last_progress = clock_now();
    run_sl_try_emit(x);
    return 0;
}

static int node_died(void *xv, int r)
{
    sl *x = xv;
    run_master_ctx *m = x->m;
    m->alive[r] = 0;
    /* taken for dead (its host lost, say) while it may still run cut off: out it goes */
    proto_send_type(m->c, r, M_QUIT);
    if (r == RUN_COLLECTOR) return run_sl_collector_lost(x);
    m->res->nodes_lost++;
    if (x->fail_frame < 0 && run_sl_can_recover(x, r)) return run_sl_recover_begin(x, r);
    if (x->complained[r]) return 0;        /* it gave up after a peer died: a symptom */
    if (x->fail_frame >= 0) return 0;        /* the first death is the one reported */
    int f = x->last_done[r] >= 0 ? x->last_done[r] + 1 : m->first;
    if (f >= m->first + m->count) f = m->first + m->count - 1;
    const char *what = r - RUN_FIRST_NODE >= x->P ? "compositor" : "node";
    run_event(m, "%s %d died during frame %d; stopping the run", what, r, f);
    /* frames before f may still be on their way from the collector: let them come */
    x->fail_frame = f;
    x->fail_until = clock_now() + (m->p->timeout < SL_FAIL_WAIT ? m->p->timeout : SL_FAIL_WAIT);
    snprintf(x->fail_text, sizeof x->fail_text, "%s %d died during frame %d", what, r, f);
    return 0;
}

/* 1 once every frame before the failed one is written (or it is too late for them). */
static int failure_settled(const sl *x)
{
    if (clock_now() > x->fail_until) return 1;
    for (int i = 0; i < x->fail_frame - x->m->first; i++)
        if (!x->written[i]) return 0;
    return 1;
}

static int handle(void *xv, int type, wire_reader *r, int from)
{
    sl *x = xv;
    run_master_ctx *m = x->m;
    if (type == M_READY && from >= RUN_FIRST_NODE) return run_sl_recover_ready(x, r, from);
    if (type == M_SLPONG && from >= RUN_FIRST_NODE) {
        run_sl_pong(x, r, from);
        return 0;
    }
    if (type == M_ERROR) {
        /* a node that was not yet ready in this epoch failed in the one before (a symptom
         * of the loss being recovered from): it is part of the new epoch already */
        if (from >= RUN_FIRST_NODE && x->epoch > 0 && x->ready_epoch[from] < x->epoch)
            return 0;
        if (from >= RUN_FIRST_NODE) {
            /* A node's error may only be the symptom of a partner's death (over TCP a send
             * to a dead node can fail before its death notice arrives here): note it and
             * give the real death a moment to be reported. */
            x->complained[from] = 1;
            if (!(x->grace_until > 0)) {
                mural_error tmp = { 0, "" };
                mural_error *saved = m->e;
                m->e = &tmp;
                x->grace_code = run_master_node_error(m, r, from);
                m->e = saved;
                snprintf(x->grace_text, sizeof x->grace_text, "%s", tmp.msg);
                x->grace_until = clock_now() + SL_GRACE;
            }
            return 0;
        }
        return run_master_node_error(m, r, from);
    }
    if (type == M_FRAME && from == RUN_COLLECTOR) {
        wire_reader peek = *r;
        int32_t fno = -1;
        wire_get_i32(&peek, &fno, NULL);
        if (x->fail_frame >= 0 && fno >= x->fail_frame) return 0;   /* never after a death */
        if (fno >= m->first && fno - m->first < m->count && x->written[fno - m->first])
            return 0;                                 /* taken already */
        /* (after a recovered loss a frame may come twice: any copy is whole and right, as a
         * frame is composited only when every node of its epoch gave its part) */
        int frame;
        run_frame_times ft;
        int rc = run_master_frame(m, r, &frame, &ft);
        if (rc) return rc;
        int i = frame - m->first;
        if (i >= 0 && i < m->count && !x->written[i]) {
            x->ft[i] = ft;
            x->written[i] = 1;
            x->nwritten++;
            run_sl_frame_written(x, ft.interval);
        }
        run_sl_try_emit(x);
        return declare(x);
    }
    if (type == M_SLDONE && from >= RUN_FIRST_NODE) return on_done(x, r, from);
    if (type == M_PIECE && from >= RUN_FIRST_NODE && x->own) return run_sl_own_piece(x, r, from);
    if (type == M_BAD && from == RUN_COLLECTOR) {
        int32_t f = -1, pc = -1, sender = -1;
        char why[300] = "";
        wire_get_i32(r, &f, NULL);
        wire_get_i32(r, &pc, NULL);
        wire_get_i32(r, &sender, NULL);
        wire_get_str(r, why, sizeof why, NULL);
        return err_set(m->e, MURAL_EPROTO, "collector rejected frame %d from node %d: %s", f,
                       sender, why);
    }
    return 0;                                   /* M_GOT and strays */
}

/* Rank r has not reported the oldest declared frame not yet written. */
static int owes_cb(void *xv, int r)
{
    const sl *x = xv;
    int w = r - RUN_FIRST_NODE;
    if (w < 0 || w >= x->W) return 0;
    for (int i = 0; i < x->declared && i < x->m->count; i++) {
        if (x->written[i]) continue;
        return !(x->rec[i] && x->rec[i][w].have);
    }
    return 0;
}

/* The sort-last loop's callbacks for run_master_turn (render/run/common.h). */
static const run_mode_ops sl_mode = { node_died, handle, owes_cb };

int run_master_sl(run_master_ctx *m)
{
    sl x;
    memset(&x, 0, sizeof x);
    x.m = m;
    x.P = m->P;
    x.W = m->P + m->C;
    wire_buf_init(&x.b);
    int rc = 0;
    x.rec = mem_calloc((size_t)m->count, sizeof *x.rec);
    x.ndone = mem_calloc((size_t)m->count, sizeof *x.ndone);
    x.expect = mem_alloc_array((size_t)m->count, sizeof *x.expect);
    x.ready_epoch = mem_calloc((size_t)m->nranks, sizeof *x.ready_epoch);
    x.member = mem_alloc((size_t)m->nranks);
    x.intervals = mem_alloc_array((size_t)m->count, sizeof *x.intervals);
    x.ponged = mem_calloc((size_t)m->nranks, 1);
    x.written = mem_calloc((size_t)m->count, 1);
    x.ft = mem_calloc((size_t)m->count, sizeof *x.ft);
    x.last_done = mem_alloc_array((size_t)m->nranks, sizeof *x.last_done);
    x.complained = mem_calloc((size_t)m->nranks, 1);
    if (!x.rec || !x.ndone || !x.written || !x.ft || !x.last_done || !x.complained ||
        !x.expect || !x.ready_epoch || !x.member || !x.intervals || !x.ponged) {
        rc = err_set(m->e, MURAL_ENOMEM, "out of memory");
        goto done;
    }
    for (int r = 0; r < m->nranks; r++) x.last_done[r] = -1;
    for (int i = 0; i < m->count; i++) x.expect[i] = x.W;
    m->collector_lost_ok = m->C == 0;
    for (int r = 0; r < m->nranks; r++) x.member[r] = r >= RUN_FIRST_NODE;
    rc = declare(&x);
    /* the nodes start together, so no report can come while the master still waits for
     * the others' M_READY */
    for (int r = RUN_FIRST_NODE; !rc && r < m->nranks; r++)
        if ((rc = proto_send_type(m->c, r, M_SLGO)) != 0) err_set(m->e, rc, "cannot reach node %d", r);
    x.fail_frame = -1;
    x.last_written = clock_now();
    while (!rc && x.emitted < m->count) {
        if (x.fail_frame >= 0 && failure_settled(&x)) {
            rc = err_set(m->e, MURAL_EPEER, "%s", x.fail_text);
            break;
        }
        if (x.grace_until > 0 && x.fail_frame < 0 && clock_now() > x.grace_until) {
            rc = err_set(m->e, x.grace_code, "%s", x.grace_text);
            break;
        }
        rc = run_sl_hang_check(&x);
        if (!rc) rc = run_master_turn(m, x.nwritten, &sl_mode, &x);
    }
    if (x.emitted > 0) m->res->lb_mean /= x.emitted;
done:
    for (int i = 0; x.rec && i < m->count; i++) mem_free(x.rec[i]);
    mem_free(x.rec);
    mem_free(x.ndone);
    mem_free(x.written);
    mem_free(x.ft);
    mem_free(x.last_done);
    mem_free(x.complained);
    mem_free(x.expect);
    mem_free(x.ready_epoch);
    mem_free(x.member);
    mem_free(x.intervals);
    mem_free(x.ponged);
    run_sl_own_fini(&x);
    wire_buf_fini(&x.b);
    return rc;
}
