/* Dynamic sort-first balancing: about granularity x P tiles (default 4 per node) in one
 * queue; an idle node takes the next one.  Tiles are queued by estimated cost, largest
 * first (cost map if given, else pixel count; ties keep grid order), so the last tasks
 * handed out are the small ones and the nodes finish close together (the longest-
 * processing-time-first rule of list scheduling). */
#include "render/balance/balance_int.h"

#include <stdlib.h>

static int by_est_desc(const void *pa, const void *pb)
{
    const lb_task *a = pa, *b = pb;
    if (a->est > b->est) return -1;
    if (a->est < b->est) return 1;
    /* grid order on ties: row, then column */
    if (a->rect.y != b->rect.y) return a->rect.y < b->rect.y ? -1 : 1;
    return (a->rect.x > b->rect.x) - (a->rect.x < b->rect.x);
}

int lb_dynamic_plan(const lb_input *in, lb_state *st, lb_plan *plan, mural_error *e)
{
    (void)st;
    int nx, ny;
    int rc = lb_tiles_for_input(in, 4.0, plan, &nx, &ny);
    if (rc) return err_set(e, rc, "dynamic: cannot make tiles: %s", err_str(rc));
    qsort(plan->tasks, (size_t)plan->ntasks, sizeof *plan->tasks, by_est_desc);
    plan->on_demand = 1;
    return 0;
}
