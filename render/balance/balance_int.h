/* Internal to render/balance/: the tile grid every grid-based strategy starts from. */
#ifndef MURAL_RENDER_BALANCE_BALANCE_INT_H
#define MURAL_RENDER_BALANCE_BALANCE_INT_H

#include "render/balance/balance.h"

/* Tiles for in: fixed tile_w x tile_h tiles if given, else about granularity * nodes
 * near-square tiles (default_granularity when in->granularity is 0).  Nodes -1, est from
 * in->cost or pixel counts.  OUT: *p, *nx, *ny.  Errors: MURAL_EINVAL, MURAL_ERANGE,
 * MURAL_ENOMEM. */
int lb_tiles_for_input(const lb_input *in, double default_granularity, lb_plan *p, int *nx,
                       int *ny);

int lb_static_plan(const lb_input *in, lb_state *st, lb_plan *plan, mural_error *e);
int lb_dynamic_plan(const lb_input *in, lb_state *st, lb_plan *plan, mural_error *e);
int lb_adaptive_plan(const lb_input *in, lb_state *st, lb_plan *plan, mural_error *e);
int lb_reactive_plan(const lb_input *in, lb_state *st, lb_plan *plan, mural_error *e);

#endif
