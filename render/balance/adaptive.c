/* Adaptive sort-first balancing: one screen region per node from a kd split of the cost
 * map.  A region with k nodes is cut on a cell boundary so its low side's estimated cost
 * is as close as possible to floor(k/2)/k of the region's (each side must keep at least
 * as many cells as nodes); both axes are tried and the better balance wins, ties to the
 * longer side, then to the cut nearest the spatially proportional position.  Sums come
 * from the summed-area table, O(1) each, so a split costs O(cells along the side).
 * Regions without any estimated cost are split by pixel area instead. */
#include "render/balance/balance_int.h"

#include "core/mem.h"

#include <math.h>
#include <string.h>

typedef struct actx {
    const lb_input *in;
    lb_plan        *plan;
    int             next;
} actx;

static img_rect px_rect(const lb_costmap *m, int i0, int j0, int i1, int j1)
{
    int c = m->cell;
    int x1 = i1 * c < m->width ? i1 * c : m->width, y1 = j1 * c < m->height ? j1 * c : m->height;
    return (img_rect){ i0 * c, j0 * c, x1 - i0 * c, y1 - j0 * c };
}

static double weight(const lb_costmap *m, int i0, int j0, int i1, int j1, int by_area)
{
    img_rect r = px_rect(m, i0, j0, i1, j1);
    return by_area ? (double)r.w * r.h : lb_costmap_sum(m, r);
}

static void split(actx *a, int i0, int j0, int i1, int j1, int parts)
{
    const lb_costmap *m = a->in->cost;
    if (parts == 1) {
        lb_task *t = &a->plan->tasks[a->next];
        t->rect = px_rect(m, i0, j0, i1, j1);
        t->node = a->next++;
        t->est = lb_costmap_sum(m, t->rect);
        return;
    }
    int pl = parts / 2, by_area = !(weight(m, i0, j0, i1, j1, 0) > 0);
    double total = weight(m, i0, j0, i1, j1, by_area), target = total * pl / parts;
    int best_axis = -1, best_cut = 0;
    double best = INFINITY, best_d = INFINITY, best_len = -1;
    for (int axis = 0; axis < 2; axis++) {
        int lo = axis ? j0 : i0, hi = axis ? j1 : i1;
        long cross = axis ? i1 - i0 : j1 - j0;
        img_rect whole = px_rect(m, i0, j0, i1, j1);
        double len = axis ? whole.h : whole.w, spatial = lo + (double)(hi - lo) * pl / parts;
        for (int c = lo + 1; c < hi; c++) {
            if ((long)(c - lo) * cross < pl || (long)(hi - c) * cross < parts - pl) continue;
            double left = axis ? weight(m, i0, j0, i1, c, by_area) : weight(m, i0, j0, c, j1, by_area);
            double sc = fabs(left - target), d = fabs(c - spatial);
            int better = sc < best ||
                         (sc == best && (len > best_len || (len == best_len && d < best_d)));
            if (better) {
                best = sc;
                best_d = d;
                best_len = len;
                best_axis = axis;
                best_cut = c;
            }
        }
    }
    /* lb_run checked nodes <= cells, and a region with k parts has >= k cells, so a
     * feasible cut always exists */
    if (NEVER(best_axis < 0)) best_axis = i1 - i0 > 1 ? 0 : 1, best_cut = best_axis ? j0 + 1 : i0 + 1;
    if (best_axis == 0) {
        split(a, i0, j0, best_cut, j1, pl);
        split(a, best_cut, j0, i1, j1, parts - pl);
    } else {
        split(a, i0, j0, i1, best_cut, pl);
        split(a, i0, best_cut, i1, j1, parts - pl);
    }
}

int lb_adaptive_plan(const lb_input *in, lb_state *st, lb_plan *plan, mural_error *e)
{
    (void)st;
    memset(plan, 0, sizeof *plan);
    const lb_costmap *m = in->cost;
    if ((long)m->cw * m->ch < in->nodes)
        return err_set(e, MURAL_ERANGE, "adaptive: %d nodes but only %dx%d cells", in->nodes,
                       m->cw, m->ch);
    plan->tasks = mem_calloc((size_t)in->nodes, sizeof *plan->tasks);
    if (!plan->tasks) return err_set(e, MURAL_ENOMEM, "adaptive: out of memory");
    plan->ntasks = in->nodes;
    actx a = { in, plan, 0 };
    split(&a, 0, 0, m->cw, m->ch, in->nodes);
    return 0;
}
