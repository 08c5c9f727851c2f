/* Reactive sort-first balancing (after Ellsworth's frame-to-frame greedy packing): a fixed
 * grid of tiles whose previous-frame render times are known is packed onto the nodes
 * largest first, each tile onto the node with the least load so far.
 *
 * Damping, so a slowly moving camera does not make tiles hop between nodes every frame
 * (which would also defeat any per-node caching): the times are smoothed exponentially
 * (s = a * t + (1 - a) * s, a = in->smoothing, default 0.5), and a new packing replaces the
 * current assignment only when it lowers the estimated slowest node by more than the
 * hysteresis fraction (default 10%).  Before any time is measured the estimate is the
 * cost map's (or the pixel count). */
#include "render/balance/balance_int.h"

#include "core/mem.h"

#include <stdlib.h>
#include <string.h>


static double max_load(const double *est, const int *assign, int n, int nodes, double *loads)
{
    for (int k = 0; k < nodes; k++) loads[k] = 0;
    for (int i = 0; i < n; i++) loads[assign[i]] += est[i];
    double m = 0;
    for (int k = 0; k < nodes; k++)
        if (loads[k] > m) m = loads[k];
    return m;
}

typedef struct keyed { double est; int idx; } keyed;

static int by_est_desc(const void *pa, const void *pb)
{
    const keyed *a = pa, *b = pb;
    if (a->est > b->est) return -1;
    if (a->est < b->est) return 1;
    return (a->idx > b->idx) - (a->idx < b->idx);
}

/* Greedy largest-first packing; ties: lower tile index first, lower node first. */
static void pack(const double *est, int n, int nodes, keyed *order, double *loads, int *assign)
{
    for (int i = 0; i < n; i++) order[i] = (keyed){ est[i], i };
    qsort(order, (size_t)n, sizeof *order, by_est_desc);
    for (int k = 0; k < nodes; k++) loads[k] = 0;
    for (int i = 0; i < n; i++) {
        int t = order[i].idx, best = 0;
        for (int k = 1; k < nodes; k++)
            if (loads[k] < loads[best]) best = k;
        assign[t] = best;
        loads[best] += est[t];
    }
}

int lb_reactive_plan(const lb_input *in, lb_state *st, lb_plan *plan, mural_error *e)
{
    int nx, ny;
    int rc = lb_tiles_for_input(in, 4.0, plan, &nx, &ny);
    if (rc) return err_set(e, rc, "reactive: cannot make tiles: %s", err_str(rc));
    int n = plan->ntasks, P = in->nodes;
    if (st->ntasks != n || st->nodes != P || !st->smooth || !st->assign) {
        lb_state_fini(st);
        st->smooth = mem_alloc_array((size_t)n, sizeof *st->smooth);
        st->assign = mem_alloc_array((size_t)n, sizeof *st->assign);
        if (!st->smooth || !st->assign) {
            lb_state_fini(st);
            lb_plan_fini(plan);
            return err_set(e, MURAL_ENOMEM, "reactive: out of memory");
        }
        st->ntasks = n;
        st->nodes = P;
        for (int i = 0; i < n; i++) {
            st->smooth[i] = plan->tasks[i].est;
            st->assign[i] = -1;
        }
    }
    double a = in->smoothing > 0 && in->smoothing <= 1 ? in->smoothing : 0.5;
    double h = in->hysteresis > 0 && in->hysteresis < 1 ? in->hysteresis : 0.1;
    if (in->feedback && in->feedback->ntasks == n && in->feedback->times) {
        for (int i = 0; i < n; i++) {
            double t = in->feedback->times[i];
            if (!(t >= 0)) t = st->smooth[i];          /* NaN or negative: keep the estimate */
            st->smooth[i] = st->measured ? a * t + (1 - a) * st->smooth[i] : t;
        }
        st->measured = 1;
    }
    keyed *order = mem_alloc_array((size_t)n, sizeof *order);
    int *cand = mem_alloc_array((size_t)n, sizeof *cand);
    double *loads = mem_alloc_array((size_t)P, sizeof *loads);
    if (!order || !cand || !loads) {
        mem_free(order);
        mem_free(cand);
        mem_free(loads);
        lb_plan_fini(plan);
        return err_set(e, MURAL_ENOMEM, "reactive: out of memory");
    }
    pack(st->smooth, n, P, order, loads, cand);
    double l_new = max_load(st->smooth, cand, n, P, loads);
    int adopt = st->assign[0] < 0;
    if (!adopt) {
        double l_old = max_load(st->smooth, st->assign, n, P, loads);
        adopt = l_new < (1 - h) * l_old;
    }
    if (adopt) {
        memcpy(st->assign, cand, (size_t)n * sizeof *cand);
        st->changes++;
    }
    for (int i = 0; i < n; i++) {
        plan->tasks[i].node = st->assign[i];
        plan->tasks[i].est = st->smooth[i];
    }
    plan->on_demand = 0;
    mem_free(order);
    mem_free(cand);
    mem_free(loads);
    return 0;
}
