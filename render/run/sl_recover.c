/* Sort-last recovery, the master's side (doc/sort-last.md, "Losing a node").
 *
 * When a render node is lost mid-run the master begins a new epoch: it builds the partition
 * again for the survivors (the same builder as at the start, so the shares are what a run on
 * that many nodes would have), sends it to each with the first frame not yet written
 * (M_SLREPART), and forgets the reports of that frame and the later ones.  Each survivor
 * drops what it was doing, loads its new share from the data file, makes a communicator of
 * the survivors with the epoch's own tags and reports M_READY with the epoch; when all have,
 * the master sends M_SLGO and the frames are redone from there.  A frame reaches the
 * collector only once every node of its epoch gave its part to the compositing, so every
 * frame written is whole and right; one written twice (it was on its way when the node was
 * lost) is taken once.  Reports a survivor sent before it was ready again are of the old
 * epoch: they count for frames before the redone ones and are dropped for the rest (each
 * node's messages arrive in order, so after its M_READY only new ones come).  Another loss
 * while the survivors get ready begins the next epoch the same way. */
#include "render/run/sl_master.h"
#include "core/clock.h"
#include "core/mem.h"

#include <stdlib.h>
#include <string.h>

int run_sl_can_recover(const sl *x, int dead)
{
    const run_master_ctx *m = x->m;
    if (m->C > 0 || dead < RUN_FIRST_NODE || dead >= RUN_FIRST_NODE + x->P) return 0;
    for (int r = RUN_FIRST_NODE; r < RUN_FIRST_NODE + x->P; r++)
        if (m->alive[r]) return 1;
    return 0;
}

int run_sl_recover_begin(sl *x, int dead)
{
    run_master_ctx *m = x->m;
    int resume = 0;
    while (resume < m->count && x->written[resume]) resume++;
    int ranks[PART_MAX_PARTS], n = 0;
    for (int r = RUN_FIRST_NODE; r < RUN_FIRST_NODE + x->P; r++) {
        x->member[r] = m->alive[r];
        if (m->alive[r]) ranks[n++] = r;
    }
    int f = x->last_done[dead] >= 0 ? x->last_done[dead] + 1 : m->first;
    if (f >= m->first + m->count) f = m->first + m->count - 1;
    x->epoch++;
    x->resume = resume;
    if (dead == RUN_COLLECTOR)
        run_event(m, "the collector (rank 1) died; the master collects the frames itself, "
                  "frames redone from %d", m->first + resume);
    else
        run_event(m, "node %d died during frame %d; its share re-partitioned over %d node%s, "
                  "frames redone from %d", dead, f, n, n == 1 ? "" : "s", m->first + resume);
    wire_buf w;
    wire_buf_init(&w);
    proto_begin(&w, M_SLREPART);
    wire_put_i32(&w, x->epoch);
    wire_put_i32(&w, m->first + resume);
    wire_put_i32(&w, x->own ? RUN_MASTER : RUN_COLLECTOR);
    wire_put_i32(&w, n);
    for (int i = 0; i < n; i++) wire_put_i32(&w, ranks[i]);
    int rc = run_master_sl_part(m, n, &w);
    if (rc) err_prefix(m->e, "re-partitioning after a lost node");
    /* a survivor that cannot be reached is lost too: that shows as its death */
    for (int i = 0; !rc && i < n; i++) proto_send(m->c, ranks[i], &w);
    wire_buf_fini(&w);
    for (int i = resume; i < m->count; i++) {
        mem_free(x->rec[i]);
        x->rec[i] = NULL;
        x->ndone[i] = 0;
        x->expect[i] = n;
    }
    x->nready = n;
    x->grace_until = 0;               /* the errors so far were this loss's symptoms */
    memset(x->complained, 0, (size_t)m->nranks);
    m->last_progress = clock_now();
    return rc;
}

int run_sl_recover_ready(sl *x, wire_reader *r, int from)
{
    run_master_ctx *m = x->m;
    int64_t skip;
    double t[1];
    int32_t ep = -1;
    if (wire_get_i64(r, &skip, NULL) || wire_get_i64(r, &skip, NULL) ||
        proto_get_times(r, t, 1) != 1 || wire_get_i32(r, &ep, NULL))
        return 0;                                   /* not an epoch's: a stray */
    if (ep != x->epoch || !x->member[from] || x->ready_epoch[from] == ep) return 0;
    x->ready_epoch[from] = ep;
    m->last_progress = clock_now();
    if (--x->nready > 0) return 0;
    for (int k = RUN_FIRST_NODE; k < RUN_FIRST_NODE + x->P; k++)
        if (x->member[k] && m->alive[k]) proto_send_type(m->c, k, M_SLGO);
    /* every old report is in: the frames before the redone ones wait for no more */
    for (int i = x->emitted; i < x->resume; i++) {
        if (!x->rec[i] && !(x->rec[i] = mem_calloc((size_t)x->W, sizeof(sl_done))))
            return err_set(m->e, MURAL_ENOMEM, "out of memory");
        x->expect[i] = x->ndone[i];
    }
    run_sl_try_emit(x);
    return 0;
}

int run_sl_report_counts(const sl *x, int from, int i)
{
    if (x->epoch == 0 || i < x->resume) return 1;
    return x->member[from] && x->ready_epoch[from] == x->epoch;
}

/* ---- hung nodes: a deadline from measured frame times, then a ping ------------------------ */

void run_sl_frame_written(sl *x, double interval)
{
    x->last_written = clock_now();
    if (interval > 0 && x->nint < x->m->count) x->intervals[x->nint++] = interval;
}

static int cmp_double(const void *a, const void *b)
{
    double u = *(const double *)a, v = *(const double *)b;
    return (u > v) - (u < v);
}

double run_sl_hang_deadline(const sl *x)
{
    if (x->nint < SL_HANG_SAMPLES) return -1;
    double *t = mem_alloc_array((size_t)x->nint, sizeof *t);
    if (!t) return -1;
    memcpy(t, x->intervals, (size_t)x->nint * sizeof *t);
    qsort(t, (size_t)x->nint, sizeof *t, cmp_double);
    double med = t[x->nint / 2];
    mem_free(t);
    return SL_HANG_FACTOR * med > SL_HANG_FLOOR ? SL_HANG_FACTOR * med : SL_HANG_FLOOR;
}

void run_sl_pong(sl *x, wire_reader *r, int from)
{
    int32_t id;
    if (wire_get_i32(r, &id, NULL) == 0 && id == x->ping_id && x->ping_until > 0)
        x->ponged[from] = 1;
}

int run_sl_hang_check(sl *x)
{
    run_master_ctx *m = x->m;
    /* not while survivors load their shares (they answer nothing then), nor once every
     * frame is written, nor with compositing tasks (no recovery there) */
    if (m->C > 0 || x->nready > 0 || x->fail_frame >= 0 || x->nwritten >= m->count) return 0;
    double now = clock_now();
    if (x->ping_until > 0) {
        if (now < x->ping_until) return 0;
        x->ping_until = 0;
        x->last_written = now;
        int first = -1;
        for (int r = RUN_FIRST_NODE; r < RUN_FIRST_NODE + x->P; r++) {
            if (!m->alive[r] || !x->member[r] || x->ponged[r]) continue;
            m->alive[r] = 0;
            m->res->nodes_lost++;
            proto_send_type(m->c, r, M_QUIT);      /* if it ever wakes: it is out */
            run_event(m, "node %d did not answer within %.1f s (no frame for as long: %g x "
                      "the median frame time, at least %g s): taken for lost", r,
                      run_sl_hang_deadline(x), SL_HANG_FACTOR, SL_HANG_FLOOR);
            if (first < 0) first = r;
        }
        if (first < 0) return 0;                  /* all answered: the stall is elsewhere */
        for (int r = RUN_FIRST_NODE; r < RUN_FIRST_NODE + x->P; r++)
            if (m->alive[r]) return run_sl_recover_begin(x, first);
        return err_set(m->e, MURAL_ETIMEDOUT, "no render node answers any more");
    }
    double d = run_sl_hang_deadline(x);
    if (d < 0 || now - x->last_written < d) return 0;
    x->ping_id++;
    memset(x->ponged, 0, (size_t)m->nranks);
    wire_buf w;
    wire_buf_init(&w);
    proto_begin(&w, M_SLPING);
    wire_put_i32(&w, x->ping_id);
    for (int r = RUN_FIRST_NODE; r < RUN_FIRST_NODE + x->P; r++)
        if (m->alive[r] && x->member[r]) proto_send(m->c, r, &w);
    wire_buf_fini(&w);
    x->ping_until = now + d;
    return 0;
}
