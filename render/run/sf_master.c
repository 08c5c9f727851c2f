/* Sort-first scheduling on the master.
 *
 * Each frame in flight has a plan from the load balancer: a list of tasks (screen
 * rectangles) that tile the frame.  Task i of a frame is piece i at the collector.  Assigned
 * plans go out as one M_ASSIGN per node; on-demand plans feed a queue from which every node
 * keeps SF_PREFETCH tasks outstanding, topped up as its M_TDONEs come back.
 *
 * Invariants: a task is owned by at most one living node at a time; the collector's M_GOT
 * is the only proof a piece arrived.  When a node dies, every task it owned whose piece is
 * not yet GOT goes back to work (queue front, or round robin over the survivors), so every
 * frame completes; a copy that still arrives from the dead node is a duplicate the collector
 * ignores.  A frame's record is retired once it is written and every task is accounted for
 * (TDONE from a living owner, or GOT). */
#include "render/run/common.h"
#include "core/clock.h"
#include "core/mem.h"
#include "render/balance/balance.h"
#include "render/run/estimate.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SF_PREFETCH 2
#define SF_MAX_TRIES 3

typedef struct sf_task {
    img_rect rect;
    int      owner;          /* rank, or -1 queued */
    unsigned char done, got;
    int      tries;          /* collector rejections */
    double   cpu;            /* measured by the node (render + encode) */
    double   render, encode; /* the two parts */
    long long bytes;         /* piece bytes sent */
    double   wait, wrender, wencode, wsend;   /* wall seconds of the node's stages */
    double   collect;        /* the collector's wall seconds taking the piece in */
} sf_task;

typedef struct sf_frame {
    int       used, frame, written;
    int       ntasks, ngot;
    sf_task  *t;
    double    t_start;       /* first task out */
    long long bytes;         /* piece bytes the nodes sent for this frame */
    run_frame_times ft;      /* once written */
} sf_frame;

typedef struct qitem { int frame, task; } qitem;

typedef struct sf {
    run_master_ctx   *m;
    const lb_strategy *lb;
    lb_state          st;
    int               st_nodes;
    lb_costmap        cost;
    int               have_cost;
    mesh             *meshes;         /* adaptive estimate only */
    int               nmeshes;
    int               nslots;
    sf_frame         *fr;
    int               next_issue, written, retired;
    qitem            *q;               /* on-demand queue (ring) */
    int               qhead, qlen, qcap;
    int              *outstanding;     /* per rank */
    double           *feedback;        /* last retired frame's task times (reactive) */
    int               nfeedback;
    wire_buf          b;
    double            lb_sum;
    int               rr;              /* round robin for reassigned tasks */
    double            lbd_sum;
} sf;

static int nalive_nodes(const sf *x)
{
    int n = 0;
    for (int r = RUN_FIRST_NODE; r < x->m->nranks; r++) n += x->m->alive[r];
    return n;
}

static int alive_node(const sf *x, int k)       /* k-th living node's rank */
{
    for (int r = RUN_FIRST_NODE; r < x->m->nranks; r++)
        if (x->m->alive[r] && k-- == 0) return r;
    return -1;
}

static sf_frame *find_frame(sf *x, int frame)
{
    for (int i = 0; i < x->nslots; i++)
        if (x->fr[i].used && x->fr[i].frame == frame) return &x->fr[i];
    return NULL;
}

static int q_push(sf *x, int frame, int task, int front)
{
    if (x->qlen == x->qcap) {
        int ncap = x->qcap ? 2 * x->qcap : 256;
        qitem *nq = mem_alloc_array((size_t)ncap, sizeof *nq);
        if (!nq) return err_set(x->m->e, MURAL_ENOMEM, "out of memory");
        for (int i = 0; i < x->qlen; i++) nq[i] = x->q[(x->qhead + i) % x->qcap];
        mem_free(x->q);
        x->q = nq; x->qcap = ncap; x->qhead = 0;
    }
    qitem it = { frame, task };
    if (front) {
        x->qhead = (x->qhead + x->qcap - 1) % x->qcap;
        x->q[x->qhead] = it;
    } else {
        x->q[(x->qhead + x->qlen) % x->qcap] = it;
    }
    x->qlen++;
    return 0;
}

/* Sends tasks idx[0..n) of frame f to rank r (one M_ASSIGN). */
static int send_assign(sf *x, sf_frame *f, int r, const int *idx, int n)
{
    proto_begin(&x->b, M_ASSIGN);
    wire_put_i32(&x->b, f->frame);
    wire_put_i32(&x->b, n);
    for (int i = 0; i < n; i++) {
        wire_put_i32(&x->b, idx[i]);
        proto_put_rect(&x->b, f->t[idx[i]].rect);
        f->t[idx[i]].owner = r;
        f->t[idx[i]].done = 0;
    }
    x->outstanding[r] += n;
    int rc = proto_send(x->m->c, r, &x->b);
    return rc == MURAL_EPEER ? 0 : rc;   /* a death is handled when its notice arrives */
}

/* Tops up every living node's outstanding on-demand tasks from the queue. */
static int feed(sf *x)
{
    for (int k = 0; x->qlen > 0; k++) {
        int progress = 0;
        for (int r = RUN_FIRST_NODE; r < x->m->nranks && x->qlen > 0; r++) {
            if (!x->m->alive[r] || x->outstanding[r] >= SF_PREFETCH) continue;
            qitem it = x->q[x->qhead];
            x->qhead = (x->qhead + 1) % x->qcap;
            x->qlen--;
            sf_frame *f = find_frame(x, it.frame);
            if (!f || f->t[it.task].got) continue;
            int rc = send_assign(x, f, r, &it.task, 1);
            if (rc) return err_set(x->m->e, rc, "cannot send work to node %d", r);
            progress = 1;
        }
        if (!progress) break;
    }
    return 0;
}

static int plan_frame(sf *x, int frame, lb_plan *plan)
{
    run_master_ctx *m = x->m;
    int nodes = nalive_nodes(x);
    if (x->st_nodes != nodes) {          /* reactive state is per node count */
        lb_state_fini(&x->st);
        memset(&x->st, 0, sizeof x->st);
        x->st_nodes = nodes;
        x->nfeedback = 0;
    }
    lb_input in;
    memset(&in, 0, sizeof in);
    in.width = m->s.width;
    in.height = m->s.height;
    in.nodes = nodes;
    in.tile_w = m->p->tile_w;
    in.tile_h = m->p->tile_h;
    in.granularity = m->p->granularity;
    if (x->have_cost) {
        int rc = est_costmap(&m->s, x->meshes, x->nmeshes, frame, &x->cost);
        if (rc) return err_set(m->e, rc, "cannot estimate frame %d's cost", frame);
        in.cost = &x->cost;
    }
    lb_feedback fb = { x->nfeedback, x->feedback };
    if (x->nfeedback > 0) in.feedback = &fb;
    return lb_run(x->lb, &in, &x->st, plan, m->e);
}

static int issue_frame(sf *x)
{
    run_master_ctx *m = x->m;
    sf_frame *f = NULL;
    for (int i = 0; i < x->nslots && !f; i++)
        if (!x->fr[i].used) f = &x->fr[i];
    if (!f) return 0;
    int frame = m->first + x->next_issue;
    lb_plan plan;
    double t_plan = clock_now();
    int rc = plan_frame(x, frame, &plan);
    if (rc) return rc;
    rtrace_add(&m->tr, RUN_MASTER, frame, "plan", t_plan, clock_now());
    memset(f, 0, sizeof *f);
    f->t = mem_calloc((size_t)plan.ntasks, sizeof *f->t);
    int *idx = mem_alloc_array((size_t)plan.ntasks, sizeof *idx);
    if (!f->t || !idx) {
        mem_free(f->t); mem_free(idx); lb_plan_fini(&plan);
        return err_set(m->e, MURAL_ENOMEM, "out of memory");
    }
    f->used = 1; f->frame = frame; f->ntasks = plan.ntasks; f->t_start = clock_now();
    proto_begin(&x->b, M_LAYOUT);
    wire_put_i32(&x->b, frame);
    wire_put_i32(&x->b, plan.ntasks);
    for (int i = 0; i < plan.ntasks; i++) {
        f->t[i].rect = plan.tasks[i].rect;
        f->t[i].owner = -1;
        proto_put_rect(&x->b, plan.tasks[i].rect);
    }
    rc = proto_send(m->c, RUN_COLLECTOR, &x->b);
    if (rc) err_set(m->e, rc, "cannot reach the collector");
    for (int k = 0; !rc && !plan.on_demand && k < nalive_nodes(x); k++) {
        int n = 0;
        for (int i = 0; i < plan.ntasks; i++)
            if (plan.tasks[i].node == k) idx[n++] = i;
        if (n) rc = send_assign(x, f, alive_node(x, k), idx, n);
    }
    for (int i = 0; !rc && plan.on_demand && i < plan.ntasks; i++) rc = q_push(x, frame, i, 0);
    mem_free(idx);
    lb_plan_fini(&plan);
    if (rc) return rc;
    x->next_issue++;
    return feed(x);
}

/* Gives the unfinished work of dead rank r (or one rejected task) to the living. */
static int reassign(sf *x, sf_frame *f, int task)
{
    int nodes = nalive_nodes(x);
    if (nodes == 0) return err_set(x->m->e, MURAL_EPEER, "every render node died");
    if (x->lb->caps & LB_CAP_ON_DEMAND) {
        f->t[task].owner = -1;
        return q_push(x, f->frame, task, 1);
    }
    int r = alive_node(x, x->rr++ % nodes);
    return send_assign(x, f, r, &task, 1);
}

static int node_died(void *xv, int r)
{
    sf *x = xv;
    run_master_ctx *m = x->m;
    m->alive[r] = 0;
    m->res->nodes_lost++;
    int moved = 0, rc = 0;
    for (int i = 0; i < x->nslots && !rc; i++) {
        sf_frame *f = &x->fr[i];
        if (!f->used) continue;
        for (int t = 0; t < f->ntasks && !rc; t++)
            if (f->t[t].owner == r && !f->t[t].got) {
                rc = reassign(x, f, t);
                moved++;
            }
    }
    x->outstanding[r] = 0;
    run_event(m, "node %d died; %d unfinished tasks moved to the %d surviving nodes", r, moved,
              nalive_nodes(x));
    if (!rc) rc = feed(x);
    return rc;
}

/* The load balance the frame's plan would have had on dedicated nodes: on-demand tasks
 * replayed in plan order, each to the node that is free first, with the CPU times the
 * nodes measured.  On a shared machine the real on-demand assignment follows the OS
 * scheduler (a node that is not running asks for no work), so this is the figure that
 * says how good the strategy is; for assigned plans it equals the measured one. */
static double dedicated_lb(sf *x, const sf_frame *f, double measured)
{
    int nodes = nalive_nodes(x);
    if (!(x->lb->caps & LB_CAP_ON_DEMAND) || nodes < 1) return measured;
    lb_plan p = { f->ntasks, mem_calloc((size_t)f->ntasks, sizeof(lb_task)), 1 };
    double *cost = mem_alloc_array((size_t)f->ntasks, sizeof *cost);
    double *fin = mem_alloc_array((size_t)nodes, sizeof *fin);
    double v = measured;
    if (p.tasks && cost && fin) {
        for (int t = 0; t < f->ntasks; t++) { p.tasks[t].node = -1; cost[t] = f->t[t].cpu; }
        lb_simulate(&p, cost, nodes, fin);
        v = lb_ratio(fin, nodes);
    }
    mem_free(p.tasks);
    mem_free(cost);
    mem_free(fin);
    return v;
}

static void retire(sf *x, sf_frame *f)
{
    run_master_ctx *m = x->m;
    int n = m->nranks;
    double *cpu = mem_calloc((size_t)n * 8, sizeof *cpu);   /* cpu, render, encode, walls */
    long long *bytes = mem_calloc((size_t)n, sizeof *bytes);
    int *tiles = mem_calloc((size_t)n, sizeof *tiles);
    size_t jcap = 1024 + (size_t)n * 384;
    char *js = mem_alloc(jcap);
    if (cpu && tiles && bytes && js) {
        double *ren = cpu + n, *enc = cpu + 2 * n, *wt = cpu + 3 * n, *wr = cpu + 4 * n;
        double *we = cpu + 5 * n, *ws = cpu + 6 * n, *wc = cpu + 7 * n;
        for (int t = 0; t < f->ntasks; t++)
            if (f->t[t].owner >= 0 && f->t[t].done) {
                int o = f->t[t].owner;
                cpu[o] += f->t[t].cpu;
                ren[o] += f->t[t].render;
                enc[o] += f->t[t].encode;
                bytes[o] += f->t[t].bytes;
                wt[o] += f->t[t].wait;
                wr[o] += f->t[t].wrender;
                we[o] += f->t[t].wencode;
                ws[o] += f->t[t].wsend;
                wc[o] += f->t[t].collect;
                tiles[o]++;
            }
        double lo = -1, hi = 0;
        for (int r = RUN_FIRST_NODE; r < n; r++) {
            if (!m->alive[r]) continue;
            if (lo < 0 || cpu[r] < lo) lo = cpu[r];
            if (cpu[r] > hi) hi = cpu[r];
        }
        double lbv = hi > 0 ? lo / hi : 1.0;
        double lbd = dedicated_lb(x, f, lbv);
        x->lb_sum += lbv;
        x->lbd_sum += lbd;
        if (x->retired == 0 || lbv < m->res->lb_min) m->res->lb_min = lbv;
        if (m->sink && m->sink->stats) {
            size_t k = (size_t)snprintf(js, jcap,
                             "{\"frame\": %d, \"mode\": \"sort-first\", \"balance\": \"%s\", "
                             "\"tasks\": %d, \"lb\": %.4f, \"lb_dedicated\": %.4f, \"wall_s\": %.6f, "
                             "\"latency_s\": %.6f, \"bytes\": %lld",
                             f->frame, x->lb->name, f->ntasks, lbv, lbd, f->ft.interval,
                             f->ft.delivered - f->t_start, f->bytes);
            run_stats_frame_times(m, &f->ft, js, &k, jcap);
            if (k + 16 < jcap) k += (size_t)snprintf(js + k, jcap - k, ", \"nodes\": [");
            int first = 1;
            for (int r = RUN_FIRST_NODE; r < n && k + 384 < jcap; r++) {
                if (!m->alive[r]) continue;
                k += (size_t)snprintf(js + k, jcap - k,
                                      "%s{\"rank\": %d, \"tiles\": %d, \"cpu_s\": %.6f, "
                                      "\"render_s\": %.6f, \"encode_s\": %.6f, \"bytes\": %lld, "
                                      "\"stages\": {\"wait\": %.6f, \"render\": %.6f, \"encode\": %.6f, "
                                      "\"send\": %.6f, \"collect\": %.6f}}",
                                      first ? "" : ", ", r, tiles[r], cpu[r], ren[r], enc[r], bytes[r],
                                      wt[r], wr[r], we[r], ws[r], wc[r]);
                first = 0;
            }
            snprintf(js + k, jcap - k, "]}");
            m->sink->stats(m->sink->ud, js);
        }
        /* reactive feedback: the times of this frame's tasks, in plan order */
        if (x->lb->caps & LB_CAP_FEEDBACK) {
            double *fb = mem_realloc(x->feedback, (size_t)f->ntasks * sizeof *fb);
            if (fb) {
                x->feedback = fb;
                for (int t = 0; t < f->ntasks; t++) fb[t] = f->t[t].cpu;
                x->nfeedback = f->ntasks;
            }
        }
    }
    mem_free(cpu);
    mem_free(bytes);
    mem_free(js);
    mem_free(tiles);
    mem_free(f->t);
    memset(f, 0, sizeof *f);
    x->retired++;
}

static int frame_settled(const sf *x, const sf_frame *f)
{
    if (!f->written) return 0;
    for (int t = 0; t < f->ntasks; t++)
        if (!f->t[t].got || (!f->t[t].done && f->t[t].owner >= 0 && x->m->alive[f->t[t].owner]))
            return 0;
    return 1;
}

static void try_retire(sf *x, sf_frame *f)
{
    if (f && f->used && frame_settled(x, f)) retire(x, f);
}

/* One message from rank `from`. */
static int handle(void *xv, int type, wire_reader *r, int from)
{
    sf *x = xv;
    run_master_ctx *m = x->m;
    int32_t fr = 0, task = 0;
    if (type == M_ERROR) return run_master_node_error(m, r, from);
    if (type == M_FRAME) {
        int frame;
        run_frame_times ft;
        int rc = run_master_frame(m, r, &frame, &ft);
        if (rc) return rc;
        sf_frame *f = find_frame(x, frame);
        if (f) { f->written = 1; f->ft = ft; x->written++; try_retire(x, f); }
        return 0;
    }
    if (wire_get_i32(r, &fr, NULL) || wire_get_i32(r, &task, NULL)) return 0;
    sf_frame *f = find_frame(x, fr);
    if (!f || task < 0 || task >= f->ntasks) return 0;     /* stale: a retired frame */
    sf_task *t = &f->t[task];
    if (type == M_TDONE && from >= RUN_FIRST_NODE) {
        double rcpu = 0, ecpu = 0;
        int64_t bytes = 0;
        wire_get_double(r, &rcpu, NULL);
        wire_get_double(r, &ecpu, NULL);
        wire_get_i64(r, &bytes, NULL);
        double ts[6];
        if (proto_get_times(r, ts, 6) == 6) {
            rtrace_clock(&m->tr, from, ts[5], clock_now());
            rtrace_add(&m->tr, from, fr, "wait", ts[0], ts[1]);
            rtrace_add(&m->tr, from, fr, "render", ts[1], ts[2]);
            rtrace_add(&m->tr, from, fr, "encode", ts[2], ts[3]);
            rtrace_add(&m->tr, from, fr, "send", ts[3], ts[4]);
        }
        if (t->owner == from) {
            t->wait = ts[1] - ts[0];
            t->wrender = ts[2] - ts[1];
            t->wencode = ts[3] - ts[2];
            t->wsend = ts[4] - ts[3];
            t->done = 1;
            t->cpu = rcpu + ecpu;
            t->render = rcpu;
            t->encode = ecpu;
            t->bytes = bytes;
        }
        m->res->bytes += (unsigned long long)bytes;
        f->bytes += (long long)bytes;
        if (x->outstanding[from] > 0) x->outstanding[from]--;
        m->last_progress = clock_now();
        int rc = feed(x);
        try_retire(x, f);
        return rc;
    }
    if (type == M_GOT && from == RUN_COLLECTOR) {
        double ts[3];
        if (proto_get_times(r, ts, 3) == 3) {
            rtrace_clock(&m->tr, RUN_COLLECTOR, ts[2], clock_now());
            rtrace_add(&m->tr, RUN_COLLECTOR, fr, "collect", ts[0], ts[1]);
            if (!t->got) t->collect = ts[1] - ts[0];
        }
        if (!t->got) { t->got = 1; f->ngot++; }
        m->last_progress = clock_now();
        try_retire(x, f);
        return 0;
    }
    if (type == M_BAD && from == RUN_COLLECTOR) {
        int32_t sender = -1;
        char why[300] = "";
        wire_get_i32(r, &sender, NULL);
        wire_get_str(r, why, sizeof why, NULL);
        if (++t->tries > SF_MAX_TRIES)
            return err_set(m->e, MURAL_EPROTO, "frame %d tile %d rejected %d times (last from node %d: %s)",
                           fr, task, t->tries, sender, why);
        run_event(m, "collector rejected frame %d tile %d from node %d (%s); rendering it again", fr,
                  task, sender, why);
        if (t->owner >= 0 && x->outstanding[t->owner] > 0 && !t->done) x->outstanding[t->owner]--;
        return reassign(x, f, task);
    }
    return 0;
}

/* Rank r owns a task of a frame in flight that it has not finished. */
static int owes_cb(void *xv, int r)
{
    const sf *x = xv;
    for (int i = 0; i < x->nslots; i++) {
        const sf_frame *f = &x->fr[i];
        if (!f->used || !f->t) continue;
        for (int t = 0; t < f->ntasks; t++)
            if (f->t[t].owner == r && !f->t[t].done) return 1;
    }
    return 0;
}

/* The sort-first loop's callbacks for run_master_turn (render/run/common.h). */
static const run_mode_ops sf_mode = { node_died, handle, owes_cb };

int run_master_sf(run_master_ctx *m)
{
    sf x;
    memset(&x, 0, sizeof x);
    x.m = m;
    wire_buf_init(&x.b);
    x.lb = lb_strategy_find(m->p->balance);
    int rc = 0;
    x.nslots = 2 * m->p->in_flight + 2;
    x.fr = mem_calloc((size_t)x.nslots, sizeof *x.fr);
    x.outstanding = mem_calloc((size_t)m->nranks, sizeof *x.outstanding);
    if (!x.fr || !x.outstanding) { rc = err_set(m->e, MURAL_ENOMEM, "out of memory"); goto done; }
    if (x.lb->caps & LB_CAP_COST) {
        if ((rc = est_open(&m->s, &x.meshes, &x.nmeshes, &x.cost, m->e)) != 0) goto done;
        x.have_cost = 1;
    }
    while (!rc && x.retired < m->count) {
        while (!rc && x.next_issue < m->count && x.next_issue - x.written < m->p->in_flight) {
            int before = x.next_issue;
            rc = issue_frame(&x);
            if (x.next_issue == before) break;             /* no free slot yet */
        }
        if (rc) break;
        rc = run_master_turn(m, x.written, &sf_mode, &x);
    }
    if (x.retired > 0) {
        m->res->lb_mean = x.lb_sum / x.retired;
        m->res->lb_dedicated = x.lbd_sum / x.retired;
    }
done:
    for (int i = 0; x.fr && i < x.nslots; i++) mem_free(x.fr[i].t);
    mem_free(x.fr);
    mem_free(x.outstanding);
    mem_free(x.q);
    mem_free(x.feedback);
    lb_state_fini(&x.st);
    if (x.have_cost) est_close(x.meshes, x.nmeshes, &x.cost);
    wire_buf_fini(&x.b);
    return rc;
}
