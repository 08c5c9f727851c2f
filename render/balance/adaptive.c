/* Adaptive sort-first balancing: one screen region per node from a kd split of the cost
 * map.  A region with k nodes is cut so its low side's estimated cost is as close as
 * possible to floor(k/2)/k of the region's; both axes are tried and the better balance
 * wins, ties to the longer side, then to the cut nearest the spatially proportional
 * position.  Cuts are first chosen among cell boundaries (sums from the summed-area table)
 * and then refined to the pixel within one cell either side, taking each cell's cost as
 * spread evenly over its pixels: with 16-pixel cells a hot spot a few cells wide would
 * otherwise be split only in 16-pixel steps.  Each side keeps at least as many pixels as
 * nodes.  Regions without any estimated cost are split by pixel area instead. */
#include "render/balance/balance_int.h"

#include "core/mem.h"

#include <math.h>
#include <string.h>

typedef struct actx {
    const lb_input *in;
    lb_plan        *plan;
    int             next;
} actx;

static double weight(const lb_costmap *m, img_rect r, int by_area)
{
    return by_area ? (double)r.w * r.h : lb_costmap_sum(m, r);
}

/* The two sides of r cut at coordinate c on axis (0: x, 1: y). */
static void sides(img_rect r, int axis, int c, img_rect *lo, img_rect *hi)
{
    *lo = *hi = r;
    if (axis == 0) {
        lo->w = c - r.x;
        hi->x = c;
        hi->w = r.x + r.w - c;
    } else {
        lo->h = c - r.y;
        hi->y = c;
        hi->h = r.y + r.h - c;
    }
}

typedef struct best { int axis, cut; double score, d, len; } best;

static void consider(const lb_costmap *m, img_rect r, int axis, int c, int pl, int parts,
                     double target, double spatial, int by_area, best *b)
{
    img_rect lo, hi;
    sides(r, axis, c, &lo, &hi);
    if ((long)lo.w * lo.h < pl || (long)hi.w * hi.h < parts - pl) return;
    double sc = fabs(weight(m, lo, by_area) - target), d = fabs(c - spatial);
    double len = axis ? r.h : r.w;
    if (sc < b->score || (sc == b->score && (len > b->len || (len == b->len && d < b->d)))) {
        b->axis = axis;
        b->cut = c;
        b->score = sc;
        b->d = d;
        b->len = len;
    }
}

static void split(actx *a, img_rect r, int parts)
{
    const lb_costmap *m = a->in->cost;
    if (parts == 1) {
        lb_task *t = &a->plan->tasks[a->next];
        t->rect = r;
        t->node = a->next++;
        t->est = lb_costmap_sum(m, r);
        return;
    }
    int pl = parts / 2, by_area = !(weight(m, r, 0) > 0), cell = m->cell;
    double target = weight(m, r, by_area) * pl / parts;
    best b = { -1, 0, INFINITY, INFINITY, -1 };
    for (int axis = 0; axis < 2; axis++) {
        int lo = axis ? r.y : r.x, hi = lo + (axis ? r.h : r.w);
        double spatial = lo + (double)(hi - lo) * pl / parts;
        for (int c = (lo / cell + 1) * cell; c < hi; c += cell)
            consider(m, r, axis, c, pl, parts, target, spatial, by_area, &b);
    }
    if (b.axis >= 0) {
        /* refine to the pixel within a cell either side; only strict gains move the cut */
        int axis = b.axis, lo = axis ? r.y : r.x, hi = lo + (axis ? r.h : r.w);
        double spatial = lo + (double)(hi - lo) * pl / parts;
        int c0 = b.cut - cell + 1 > lo + 1 ? b.cut - cell + 1 : lo + 1;
        int c1 = b.cut + cell - 1 < hi - 1 ? b.cut + cell - 1 : hi - 1;
        best fine = b;
        for (int c = c0; c <= c1; c++)
            if (c != b.cut) {
                best t = { -1, 0, b.score, INFINITY, -1 };
                consider(m, r, axis, c, pl, parts, target, spatial, by_area, &t);
                if (t.axis >= 0 && t.score < fine.score) fine = t;
            }
        b = fine;
    } else {
        /* no cell boundary inside the region leaves both sides enough pixels: any pixel */
        for (int axis = 0; axis < 2; axis++) {
            int lo = axis ? r.y : r.x, hi = lo + (axis ? r.h : r.w);
            double spatial = lo + (double)(hi - lo) * pl / parts;
            for (int c = lo + 1; c < hi; c++)
                consider(m, r, axis, c, pl, parts, target, spatial, by_area, &b);
        }
    }
    /* lb_run checked nodes <= pixels and every side keeps >= its parts in pixels, so a
     * feasible cut exists; should it not, cut off one pixel column or row */
    if (NEVER(b.axis < 0)) {
        b.axis = r.w > 1 ? 0 : 1;
        b.cut = (b.axis ? r.y : r.x) + 1;
    }
    img_rect lo, hi;
    sides(r, b.axis, b.cut, &lo, &hi);
    split(a, lo, pl);
    split(a, hi, parts - pl);
}

int lb_adaptive_plan(const lb_input *in, lb_state *st, lb_plan *plan, mural_error *e)
{
    (void)st;
    memset(plan, 0, sizeof *plan);
    if ((long)in->width * in->height < in->nodes)
        return err_set(e, MURAL_ERANGE, "adaptive: %d nodes but only %dx%d pixels", in->nodes,
                       in->width, in->height);
    plan->tasks = mem_calloc((size_t)in->nodes, sizeof *plan->tasks);
    if (!plan->tasks) return err_set(e, MURAL_ENOMEM, "adaptive: out of memory");
    plan->ntasks = in->nodes;
    actx a = { in, plan, 0 };
    split(&a, (img_rect){ 0, 0, in->width, in->height }, in->nodes);
    return 0;
}
