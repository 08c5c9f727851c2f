/* Static sort-first balancing: a grid of tiles (4 per node by default) dealt out
 * interleaved, tile (tx, ty) to node (tx + ty) mod P, so neighbouring tiles, which tend to
 * cost alike, land on different nodes.  No estimate, no state: the baseline. */
#include "render/balance/balance_int.h"

int lb_static_plan(const lb_input *in, lb_state *st, lb_plan *plan, mural_error *e)
{
    (void)st;
    int nx, ny;
    int rc = lb_tiles_for_input(in, 4.0, plan, &nx, &ny);
    if (rc) return err_set(e, rc, "static: cannot make tiles: %s", err_str(rc));
    for (int ty = 0; ty < ny; ty++)
        for (int tx = 0; tx < nx; tx++) plan->tasks[ty * nx + tx].node = (tx + ty) % in->nodes;
    plan->on_demand = 0;
    return 0;
}
