/* A sort-last render node (doc/sort-last.md).
 *
 * Share: for a volume scene the node waits for the master's kd tree (M_SLPART) and opens
 * its job on its leaf's need, the tight box of the leaf's non-empty bricks (render/scene/job.h
 * loads that plus the one-voxel ghost layer and nothing else; a leaf with no content opens
 * no job at all and contributes nothing).  For a mesh scene it waits for the master's cell
 * grid and kd tree (M_SLPART) and streams the meshes keeping only the triangles whose first
 * vertex lies in its leaf's cells (render/scene/meshshare.h: bit sets over the vertices plus the
 * share, never the whole mesh), then opens its job on those meshes; what it holds from then
 * on is its share (M_READY reports the bytes).  Meshes inside a volume: the volume's tree;
 * the node loads its leaf's need as for a volume (none without content) and the meshes cut
 * down to the triangles meeting the leaf box's region, and its mixed renderer clips
 * fragments to that region (open_mixed; doc/sort-last.md "Mixed scenes").  For a
 * tetrahedral scene it waits for the master's world-space tree and opens its job with it: the
 * job loads the mesh, keeps the leaf's cells plus the ghosts reaching into its region and
 * renders rays clipped to the region (doc/irregular.md, "Sort-last").
 *
 * Frames: the node goes through every frame of the range by itself: it renders only the
 * screen rectangle its share can cover (vr_box_rect for a box; the projected bounds of its
 * triangles for a mesh), composites with the other nodes over a sub communicator of parent
 * ranks 2.. (net/comm_sub.h, tags from RUN_SL_TAG_BASE, a different tag range for
 * consecutive frames), in visibility order from the kd tree and the eye for volumes (depth
 * for meshes needs none); sub rank 0 receives the frame and streams it to the collector as
 * the frame's one piece; every node reports the frame to the master (M_SLDONE).  Between
 * frames it checks for the master's M_QUIT, so a stopped run stops its nodes; a node starts
 * frame i only once sub rank 0 has finished frame i - W (lead_wait), so no node runs ahead
 * without bound.
 *
 * With run_params.compositors (sl_comp.c) the node instead hands each frame's sub-image to
 * the pipelined tree (comp_pipe_submit) and goes on; the compositing tasks do the rest.
 *
 * Without them a lost node is recovered from (sl_epoch.c, doc/sort-last.md "Losing a
 * node"): the master's M_SLREPART ends the epoch wherever the node waits; it loads its new
 * share, joins the survivors' communicator (the epoch's own tags) and redoes the frames from
 * the one the master names.  It answers the master's M_SLPING while it waits. */
#include "render/run/common.h"
#include "core/clock.h"
#include "core/log.h"
#include "core/mem.h"
#include "core/prec.h"
#include "net/comm_sub.h"
#include "render/compose/compose.h"
#include "render/scene/job.h"
#include "render/scene/load.h"
#include "render/volume/mixed.h"
#include "render/volume/volume.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

typedef struct node {
    comm             *c, *sub;
    const run_params *p;
    const scene      *s;
    int               P, leaf, is_volume, is_tet;
    int               is_mixed;      /* meshes inside the volume (is_volume is set too) */
    box3              mesh_bounds;   /* mixed: world bounds of the kept triangles in the box */
    int               empty;         /* volumes: the leaf has no content; j is NULL */
    part_tree         tree;          /* volumes: the master's tree */
    volume            info;          /* volumes: the grid (no samples) */
    job              *j;
    run_cache        *k;             /* data kept between runs (a session), or NULL */
    void             *share;         /* meshes: the key of the share (leaf, parts, partition) */
    size_t            share_len;
    comp_pipe        *pipe;          /* run_params.compositors > 0: the pipelined tree */
    int               stopped;       /* the master said stop while this node waited */
    int               P0, epoch;     /* render nodes at the start; re-partitions so far */
    int               resume_i;      /* this epoch renders the range from this index */
    run_sl_stash      st;            /* the master's M_SLREPART, once it came */
    int               collector;     /* where finished frames go: RUN_COLLECTOR, or the
                                      * master once the collector was lost */
    mural_error      *e;
} node;

/* Waits for a message of `want` from the master.  1: M_QUIT came instead. */
static int wait_master(node *n, int want, void **buf, size_t *len)
{
    return run_sl_wait_master(n->c, n->p->timeout, want, buf, len, n->e);
}

/* Mesh share: the master's cell grid and kd tree, then the filtering load of the
 * triangles whose first vertex lies in this node's cells (render/scene/meshshare.h): the node
 * never holds more than bit sets over the vertices plus its share.  OUT: *out, ready
 * meshes for job_open.  With a kept job of the same partition and leaf (n->k) nothing is
 * loaded: *out stays NULL and n->j is that job. */
static int mesh_share(node *n, wire_reader *part, const job_opts *o, mesh **out)
{
    ms_grid g;
    size_t plen = wire_remaining(part);
    mem_free(n->share);                      /* the share's key: leaf, parts, partition */
    n->share_len = 2 * sizeof(int) + plen;
    n->share = mem_alloc(n->share_len);
    if (!n->share) return err_set(n->e, MURAL_ENOMEM, "out of memory");
    int head[2] = { n->leaf, n->P };
    memcpy(n->share, head, sizeof head);
    memcpy((char *)n->share + sizeof head, part->p, plen);
    int rc = run_sl_unpack_mesh_part(part, n->P, &g, &n->tree, n->e);
    if (rc) return rc;
    rc = run_cache_find(n->k, n->s, o, n->share, n->share_len, &n->j, n->e);
    if (rc) return rc < 0 ? rc : 0;
    ms_stats st;
    if ((rc = ms_load_share(n->s, &g, n->tree.box[n->leaf], out, &st, n->e)) != 0) {
        char pre[64];
        snprintf(pre, sizeof pre, "node %d loading its share", RUN_FIRST_NODE + n->leaf);
        err_prefix(n->e, pre);
        return rc;
    }
    log_debug("sort-last node %d: %zu triangles, %zu vertices (+%zu ring), peak transient "
              "%zu bytes", RUN_FIRST_NODE + n->leaf, st.tris, st.verts, st.ring, st.peak_bytes);
    return 0;
}

/* Mixed share (doc/sort-last.md, "Mixed scenes"): the volume's need as for a volume scene
 * (none when the leaf has no content), the leaf box's region for clipping fragments, and
 * the triangles whose bounds meet that region (mixed_keep_region; the meshes are loaded
 * whole first, then cut down). */
static int open_mixed(node *n, job_opts *o)
{
    const int *box = n->tree.box[n->leaf], *need = n->tree.need[n->leaf];
    if (need[3] == 0) {
        o->no_volume = 1;
    } else {
        o->has_box = 1;
        for (int a = 0; a < 3; a++) {
            o->box_lo[a] = need[a];
            o->box_hi[a] = need[3 + a];
        }
    }
    int rc = load_meshes(n->s, &o->meshes, n->e);
    if (rc) return rc;
    o->has_clip = 1;
    mixed_box_region(&n->info, box, box + 3, o->clip_lo, o->clip_hi);
    mixed_keep_region(n->s, o->meshes, n->s->nmeshes, o->clip_lo, o->clip_hi, &n->mesh_bounds);
    return job_open(n->s, o, &n->j, n->e);     /* takes o->meshes over */
}

/* The frame rectangle of world box b in frame f: its corners projected, widened by two
 * pixels; the whole frame when a corner is at or behind the eye; empty if b is. */
static img_rect world_rect(const scene *s, int f, box3 b)
{
    img_rect none = { 0, 0, 0, 0 }, all = { 0, 0, s->width, s->height };
    if (!(b.lo.x <= b.hi.x && b.lo.y <= b.hi.y && b.lo.z <= b.hi.z)) return none;
    camera cam = scene_camera(s, f);
    mat4 vp = mat4_mul(camera_proj(&cam, s->width, s->height), camera_view(&cam));
    float x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
    for (int i = 0; i < 8; i++) {
        vec4 c = mat4_mul_v4(vp, v4(i & 1 ? b.hi.x : b.lo.x, i & 2 ? b.hi.y : b.lo.y,
                                    i & 4 ? b.hi.z : b.lo.z, 1.0f));
        if (!(c.w > 1e-6f)) return all;
        float sx = (c.x / c.w + 1.0f) * 0.5f * (float)s->width;
        float sy = (1.0f - c.y / c.w) * 0.5f * (float)s->height;
        x0 = fminf(x0, sx); x1 = fmaxf(x1, sx);
        y0 = fminf(y0, sy); y1 = fmaxf(y1, sy);
    }
    if (!(x1 >= -2.0f && y1 >= -2.0f && x0 <= (float)s->width + 2 && y0 <= (float)s->height + 2))
        return none;
    float fx0 = floorf(x0) - 2, fy0 = floorf(y0) - 2, fx1 = floorf(x1) + 3, fy1 = floorf(y1) + 3;
    img_rect r;
    r.x = fx0 < 0 ? 0 : (int)fx0;
    r.y = fy0 < 0 ? 0 : (int)fy0;
    r.w = (fx1 > (float)s->width ? s->width : (int)fx1) - r.x;
    r.h = (fy1 > (float)s->height ? s->height : (int)fy1) - r.y;
    return rect_empty(r) ? none : r;
}

/* The bounding rectangle of a and b (either may be empty). */
static img_rect rect_union(img_rect a, img_rect b)
{
    if (rect_empty(a)) return b;
    if (rect_empty(b)) return a;
    int x0 = a.x < b.x ? a.x : b.x, y0 = a.y < b.y ? a.y : b.y;
    int x1 = a.x + a.w > b.x + b.w ? a.x + a.w : b.x + b.w;
    int y1 = a.y + a.h > b.y + b.h ? a.y + a.h : b.y + b.h;
    img_rect r = { x0, y0, x1 - x0, y1 - y0 };
    return r;
}

/* Opens this node's share of the partition `part` (M_SLPART's payload). */
static int open_share(node *n, wire_reader *part)
{
    job_opts o;
    memset(&o, 0, sizeof o);
    o.renderer = n->p->renderer[0] ? n->p->renderer : NULL;
    o.threads = n->p->threads;
    int rc;
    if (n->is_tet) {   /* the master's world-space tree; the job takes the share */
        if ((rc = run_sl_unpack_tree(part, n->P, NULL, &n->tree, n->e)) != 0) return rc;
        o.tet_tree = &n->tree;
        o.tet_leaf = n->leaf;
    } else if (n->is_volume) {
        if ((rc = run_cache_volume_info(n->k, n->s, &n->info, n->e)) != 0) return rc;
        if ((rc = run_sl_unpack_tree(part, n->P, n->info.dim, &n->tree, n->e)) != 0) return rc;
        if (n->is_mixed) return open_mixed(n, &o);
        /* load and render only the part of the box with content: the rest is transparent
         * under the transfer function, so leaving it out changes no pixel */
        const int *need = n->tree.need[n->leaf];
        if (need[3] == 0) {
            n->empty = 1;                     /* nothing to hold or draw: no job */
            return 0;
        }
        o.has_box = 1;
        for (int a = 0; a < 3; a++) {
            o.box_lo[a] = need[a];
            o.box_hi[a] = need[3 + a];
        }
        rc = run_cache_find(n->k, n->s, &o, NULL, 0, &n->j, n->e);   /* kept: same box */
        if (rc) return rc < 0 ? rc : 0;
    } else {
        if ((rc = mesh_share(n, part, &o, &o.meshes)) != 0) return rc;
        if (n->j) return 0;                                  /* kept from the last run */
    }
    /* takes o.meshes over */
    return run_cache_open(n->k, n->s, &o, n->is_volume ? NULL : n->share,
                          n->is_volume ? 0 : n->share_len, &n->j, n->e);
}

/* The frame rectangle this node's share can cover in frame f (empty: nothing). */
static img_rect share_rect(node *n, int f)
{
    const scene *s = n->s;
    img_rect none = { 0, 0, 0, 0 }, all = { 0, 0, s->width, s->height };
    if (n->is_tet) return all;   /* a share's rays can cover any pixel (ghost cells) */
    if (n->is_volume) {
        vr_view view;
        vr_view_from_scene(s, f, &view);
        if (n->empty) return none;
        const int *need = n->tree.need[n->leaf];
        img_rect r = none;
        if (need[3] > 0) r = vr_box_rect(&n->info, need, need + 3, &view);
        if (n->is_mixed) r = rect_union(r, world_rect(s, f, n->mesh_bounds));
        return r;
    }
    camera cam = scene_camera(s, f);
    mat4 vp = mat4_mul(camera_proj(&cam, s->width, s->height), camera_view(&cam));
    const mesh *ms = job_meshes(n->j);
    float x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
    for (int i = 0; i < job_nmeshes(n->j); i++) {
        mat4 mvp = mat4_mul(vp, s->mesh[i].xform);
        for (size_t v = 0; v < ms[i].nverts; v++) {
            const float *p = ms[i].pos + 3 * v;
            vec4 c = mat4_mul_v4(mvp, v4(p[0], p[1], p[2], 1.0f));
            if (!(c.w > 1e-6f)) return all;        /* at or behind the eye: be safe */
            float sx = (c.x / c.w + 1.0f) * 0.5f * (float)s->width;
            float sy = (1.0f - c.y / c.w) * 0.5f * (float)s->height;
            x0 = fminf(x0, sx); x1 = fmaxf(x1, sx);
            y0 = fminf(y0, sy); y1 = fmaxf(y1, sy);
        }
    }
    if (!(x1 >= -1.0f && y1 >= -1.0f && x0 <= (float)s->width + 1 && y0 <= (float)s->height + 1))
        return none;                                 /* nothing, off screen or NaN */
    /* pixels whose centres the triangles can cover, plus one for rounding */
    float fx0 = floorf(x0) - 1, fy0 = floorf(y0) - 1, fx1 = floorf(x1) + 2, fy1 = floorf(y1) + 2;
    img_rect r;
    r.x = fx0 < 0 ? 0 : (int)fx0;
    r.y = fy0 < 0 ? 0 : (int)fy0;
    int xe = fx1 > (float)s->width ? s->width : (int)fx1;
    int ye = fy1 > (float)s->height ? s->height : (int)fy1;
    r.w = xe - r.x;
    r.h = ye - r.y;
    return rect_empty(r) ? none : r;
}

/* 1 if the master said stop, 2 if it re-partitioned (checked without waiting). */
static int master_quit(node *n)
{
    return n->pipe ? run_sl_master_quit(n->c) : run_sl_poll_master(n->c, &n->st);
}

/* M_SLDONE for frame f. */
static int report(node *n, wire_buf *b, int f, double render_cpu, double compose_cpu,
                  uint64_t sent, img_rect rect, double *t)
{
    proto_begin(b, M_SLDONE);
    wire_put_i32(b, f);
    wire_put_double(b, render_cpu);
    wire_put_double(b, compose_cpu);
    wire_put_i64(b, (int64_t)sent);
    wire_put_i64(b, (int64_t)job_data_bytes(n->j));
    wire_put_i64(b, (int64_t)rect.w * rect.h);
    t[6] = clock_now();
    proto_put_times(b, t, 7);
    int rc = proto_send(n->c, RUN_MASTER, b);
    return rc ? err_set(n->e, rc, "node %d: cannot report frame %d to the master", comm_rank(n->c), f)
              : 0;
}

/* t: stamps of the frame's stages (t[0] start, t[1] end of the wait for the lead, filled
 * by the caller; here t[2] rendered, t[3] composited, t[4] encoded, t[5] sent, t[6] now). */
static int frame(node *n, int f, int nth, wire_buf *b, double *t)
{
    const run_params *p = n->p;
    const comp_strategy *cs = comp_strategy_find(p->compose);
    run_straggle(p, comm_rank(n->c), nth);               /* test knob: slow, hang */
    double c0 = run_cpu_now(p);
    img_rect rect = share_rect(n, f);
    image in = { 0 }, out = { 0 };
    int rc = 0;
    if (!rect_empty(rect)) rc = job_render(n->j, f, rect, &in, n->e);
    double c1 = run_cpu_now(p);
    t[2] = clock_now();
    if (rc) return rc;
    int inject = run_fail_here(p, comm_rank(n->c), nth);
    /* fail_mode 1 on the rank that streams the frame truncates that piece (below) */
    if (inject && (p->fail_mode != 1 || n->pipe || comm_rank(n->sub) != 0)) {
        image_fini(&in);
        return err_set(n->e, p->fail_mode == 1 ? MURAL_EPROTO : MURAL_EPEER,
                       "node %d: injected %s in frame %d", comm_rank(n->c),
                       p->fail_mode == 1 ? "error" : "failure", f);
    }
    if (n->pipe) {                     /* hand it to the compositors and go on */
        uint64_t sent0 = comm_bytes_sent(n->c);
        rc = comp_pipe_submit(n->pipe, nth - 1, &in, n->e);
        image_fini(&in);
        double c2 = run_cpu_now(p);
        t[3] = t[4] = t[5] = clock_now();
        if (rc) {
            char pre[96];
            snprintf(pre, sizeof pre, "node %d handing frame %d to the compositors",
                     comm_rank(n->c), f);
            err_prefix(n->e, pre);
            return rc;
        }
        return report(n, b, f, c1 - c0, c2 - c1, comm_bytes_sent(n->c) - sent0, rect, t);
    }
    int order[PART_MAX_PARTS];
    comp_params cp;
    memset(&cp, 0, sizeof cp);
    cp.op = n->is_volume ? COMP_OVER : COMP_DEPTH;
    cp.width = n->s->width;
    cp.height = n->s->height;
    cp.root = 0;
    cp.tag = (f % RUN_SL_TAG_RANGES) * COMP_TAG_SPAN(n->P);
    cp.precision = p->precision ? p->precision : PREC_FLOAT;
    cp.zlib = p->zlib > 0 ? p->zlib : 0;   /* --zlib 1..9 on the pieces too (0: stored, off) */
    if (n->is_volume) {
        run_sl_frame_order(&n->tree, n->is_tet ? NULL : &n->info, n->s, f, order);
        cp.order = order;
    }
    comp_stats st;
    uint64_t sent0 = comm_bytes_sent(n->c);
    rc = comp_run(cs, n->sub, &cp, &in, &out, &st, n->e);
    image_fini(&in);
    if (rc) {
        char pre[96];
        snprintf(pre, sizeof pre, "node %d compositing frame %d (compose rank = node - %d)",
                 comm_rank(n->c), f, RUN_FIRST_NODE);
        err_prefix(n->e, pre);
    }
    t[3] = t[4] = t[5] = clock_now();
    if (!rc && comm_rank(n->sub) == 0) {
        proto_begin(b, M_PIECE);
        wire_put_i32(b, f);
        wire_put_i32(b, 0);
        rc = proto_put_image(b, &out, p->zlib, n->e);
        t[4] = clock_now();
        if (!rc && inject) b->len -= (b->len - 9) / 2;  /* fail_mode 1: truncated */
        if (!rc && (rc = proto_send(n->c, n->collector, b)) != 0)
            err_set(n->e, rc, "cannot reach the collector");
        t[5] = clock_now();
    }
    image_fini(&out);
    double c2 = run_cpu_now(p);
    if (rc) return rc;
    return report(n, b, f, c1 - c0, c2 - c1, comm_bytes_sent(n->c) - sent0, rect, t);
}

/* Lockstep path: a node that only sends (a tree leaf, direct's senders) would run ahead of
 * the compositing root without bound, its pieces piling up there.  The root tells every
 * node when it has finished a frame; a node starts frame i only after the root finished
 * frame i - W, W = in_flight capped below the tag ranges. */
static int lead_window(const node *n)
{
    int w = n->p->in_flight;
    return w < RUN_SL_TAG_RANGES - 1 ? w : RUN_SL_TAG_RANGES - 1;
}

static int lead_tag(const node *n) { return RUN_SL_TAG_RANGES * COMP_TAG_SPAN(n->P); }

static int lead_wait(node *n, int i)
{
    int w = lead_window(n);
    if (n->pipe || comm_rank(n->sub) == 0 || i - n->resume_i < w) return 0;
    uint8_t t[4];
    int rc = comm_recv_exact(n->sub, 0, lead_tag(n), t, 4, NULL);
    int got = (int)((uint32_t)t[0] << 24 | (uint32_t)t[1] << 16 | (uint32_t)t[2] << 8 | t[3]);
    if (rc) return err_set(n->e, rc, "node %d waiting for node %d to finish frame %d: %s",
                           comm_rank(n->c), RUN_FIRST_NODE, i - w, err_str(rc));
    if (got != i - w)
        return err_set(n->e, MURAL_EPROTO, "node %d: frame %d finished, expected %d",
                       comm_rank(n->c), got, i - w);
    return 0;
}

static int lead_release(node *n, int i)
{
    if (n->pipe || comm_rank(n->sub) != 0) return 0;
    uint8_t t[4] = { (uint8_t)(i >> 24), (uint8_t)(i >> 16), (uint8_t)(i >> 8), (uint8_t)i };
    for (int r = 1; r < n->P; r++) {
        int rc = comm_send(n->sub, r, lead_tag(n), t, 4);
        if (rc && rc != MURAL_EPEER)        /* a dead node shows elsewhere */
            return err_set(n->e, rc, "node %d: cannot reach node %d", comm_rank(n->c),
                           RUN_FIRST_NODE + r);
    }
    return 0;
}

/* Frames resume_i.. of the range in this epoch, then the wait for the master's stop.  0:
 * stopped cleanly; 2: the master re-partitioned (n->st holds it); else an error. */
static int epoch_frames(node *n, wire_buf *b)
{
    const run_params *p = n->p;
    int first, count, rc = 0;
    run_frame_range(p, n->s, &first, &count);
    for (int i = n->resume_i; i < count; i++) {
        int q = master_quit(n);
        if (q) return q == 2 ? 2 : 0;
        double t[7] = { clock_now(), 0, 0, 0, 0, 0, 0 };
        rc = lead_wait(n, i);
        t[1] = clock_now();
        if (!rc) rc = frame(n, first + i, i + 1, b, t);
        if (!rc) rc = lead_release(n, i);
        if (!rc) continue;
        if (n->stopped) return 0;                       /* the run stopped elsewhere */
        if (n->st.buf) return 2;                        /* a node was lost: start over */
        run_sl_frame_failed(n->c, p, i + 1, rc, n->e);
        if (n->pipe || (run_fail_here(p, comm_rank(n->c), i + 1) && p->fail_mode != 1))
            return rc;                                  /* no recovery; an injected death */
        /* the master re-partitions if a node was lost, else stops the run */
        mural_error tmp = { 0, "" };
        void *buf;
        size_t len;
        return run_sl_await_master(n->c, p->timeout, 0, &buf, &len, &n->st, &tmp) == 2 ? 2 : rc;
    }
    void *buf;
    size_t len;
    if (n->pipe) rc = wait_master(n, M_QUIT, &buf, &len);
    else rc = run_sl_await_master(n->c, p->timeout, 0, &buf, &len, &n->st, n->e);
    return rc == 1 ? 0 : rc;
}

/* The next epoch from the M_SLREPART in n->st: the new share, the survivors' communicator,
 * ready, then its frames (epoch_frames' codes). */
static int next_epoch(node *n, wire_buf *b)
{
    run_sl_repart h;
    wire_reader r;
    int rc = run_sl_repart_open(&n->st, &h, &r, n->e), k = -1;
    for (int i = 0; !rc && i < h.n; i++)
        if (h.rank[i] == comm_rank(n->c)) k = i;
    int first, count;
    run_frame_range(n->p, n->s, &first, &count);
    if (!rc && (h.resume < first || h.resume > first + count))
        rc = err_set(n->e, MURAL_EPROTO, "re-partition from the master: frame %d", h.resume);
    comm_destroy(n->sub);
    n->sub = NULL;
    run_cache_release(n->k, n->j);        /* a kept job stays kept: open_share decides */
    n->j = NULL;
    part_tree_fini(&n->tree);
    n->empty = 0;
    if (!rc && k >= 0) {
        n->P = h.n;
        n->leaf = k;
        n->epoch = h.epoch;
        n->resume_i = h.resume - first;
        n->collector = h.collector;
        rc = open_share(n, &r);
    }
    run_sl_stash_clear(&n->st);                     /* r pointed into it */
    if (rc || k < 0) return rc;                     /* k < 0: taken for lost, nothing to do */
    rc = run_sl_sub_create_map(n->c, h.rank, h.n, run_sl_epoch_tag(n->P0, h.epoch), n->p,
                               &n->stopped, &n->st, &n->sub, n->e);
    if (!rc)
        rc = run_sl_ready_epoch(n->c, n->p, b, h.epoch, (int64_t)job_data_bytes(n->j),
                                (int64_t)job_triangles(n->j), &n->st, n->e);
    if (rc == 1) return 0;
    return rc ? rc : epoch_frames(n, b);
}

int run_node_sl(comm *c, const run_params *p, const scene *s, run_cache *k, mural_error *e)
{
    node n;
    memset(&n, 0, sizeof n);
    n.c = c; n.p = p; n.s = s; n.k = k; n.e = e;
    n.P = comm_size(c) - RUN_FIRST_NODE - p->compositors;
    n.P0 = n.P;
    n.collector = RUN_COLLECTOR;
    n.leaf = comm_rank(c) - RUN_FIRST_NODE;
    if (n.leaf >= n.P) return run_comp_sl(c, p, s, e);   /* a compositing task */
    n.is_volume = run_piece_planes(p, s) == IMG_RGBAF;
    n.is_mixed = run_is_mixed(p, s);
    n.is_tet = s->nvolumes > 0 && s->vol[0].tet;
    int rc = run_sl_compositors_check(p, n.P, e);
    if (rc) {
        proto_send_error(c, RUN_MASTER, rc, e);
        return rc;
    }
    void *pbuf;
    size_t plen;
    if ((rc = wait_master(&n, M_SLPART, &pbuf, &plen)) == 0) {
        wire_reader pr;
        int type;
        proto_open(pbuf, plen, &pr, &type);
        rc = open_share(&n, &pr);
        mem_free(pbuf);
    }
    if (rc == 1) goto done;                            /* stopped before it began */
    wire_buf b;
    wire_buf_init(&b);
    int map[PART_MAX_PARTS];
    for (int i = 0; i < n.P && i < PART_MAX_PARTS; i++) map[i] = RUN_FIRST_NODE + i;
    if (!rc && p->compositors > 0)
        rc = run_sl_sub_create(c, n.P + p->compositors, p, &n.stopped, &n.sub, e);
    else if (!rc)          /* without compositors a lost node is recovered from (sl_epoch.c) */
        rc = run_sl_sub_create_map(c, map, n.P, RUN_SL_TAG_BASE, p, &n.stopped, &n.st, &n.sub, e);
    if (!rc && p->compositors > 0) {
        comp_params cp;
        run_sl_pipe_params(p, s, n.P, n.is_volume, &cp);
        rc = comp_pipe_create(n.sub, &cp, p->in_flight, &n.pipe, e);
    }
    if (rc) proto_send_error(c, RUN_MASTER, rc, e);
    else if ((rc = run_sl_ready_go(c, p, &b, (int64_t)job_data_bytes(n.j),
                                   (int64_t)job_triangles(n.j), e)) == 1) goto stopped;
    if (!rc) rc = epoch_frames(&n, &b);
    while (rc == 2) rc = next_epoch(&n, &b);
stopped:
    if (n.stopped) rc = 0;
    wire_buf_fini(&b);
    comp_pipe_destroy(n.pipe);
    comm_destroy(n.sub);
    run_sl_stash_clear(&n.st);
done:
    run_cache_release(k, n.j);
    mem_free(n.share);
    part_tree_fini(&n.tree);
    return rc == 1 ? 0 : rc;
}
