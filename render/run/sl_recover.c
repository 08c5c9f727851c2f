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
    run_event(m, "node %d died during frame %d; its share re-partitioned over %d node%s, "
              "frames redone from %d", dead, f, n, n == 1 ? "" : "s", m->first + resume);
    wire_buf w;
    wire_buf_init(&w);
    proto_begin(&w, M_SLREPART);
    wire_put_i32(&w, x->epoch);
    wire_put_i32(&w, m->first + resume);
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
