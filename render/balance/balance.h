/* Sort-first load balancing: how the screen is cut into tasks and who renders which.
 * One strategy per file behind the table in select.c (like render/compose/):
 *  - static:   a grid of tiles dealt out interleaved (tile (tx,ty) to node (tx+ty) mod P);
 *  - dynamic:  a grid of about granularity * P tiles handed out on demand, larger
 *              (estimated costlier) tiles first;
 *  - adaptive: one region per node from a kd split of the screen balancing the estimated
 *              cost of a per-cell cost map (Mueller's MAHD estimate, summed-area table);
 *  - reactive: a fixed tile grid packed onto nodes greedily (largest first onto the least
 *              loaded node, Ellsworth) using the previous frames' measured tile times,
 *              smoothed and with hysteresis so a slowly moving camera does not make the
 *              assignment flip from frame to frame.
 * A plan is a list of tasks (screen rectangles) in the order they should be started; each
 * carries its node, or -1 for "whoever is idle" (dynamic).  Tasks always tile the screen
 * exactly: no gap, no overlap.  Everything here is pure computation: no threads, no I/O. */
#ifndef MURAL_RENDER_BALANCE_BALANCE_H
#define MURAL_RENDER_BALANCE_BALANCE_H

#include "core/err.h"
#include "core/image.h"

#define LB_MAX_NODES 4096
#define LB_MAX_TASKS (1 << 20)

/* ---- per-cell cost estimate ---- */

/* Estimated rendering cost per screen cell of `cell` x `cell` pixels (the last row and
 * column may be partial), plus its summed-area table for O(1) sums of cell rectangles. */
typedef struct lb_costmap {
    int     width, height, cell;
    int     cw, ch;             /* cells per row / column */
    double *cost;               /* cw * ch, row-major */
    double *sat;                /* (cw+1) * (ch+1); valid after lb_costmap_finish */
    int     finished;
} lb_costmap;

/* Errors: MURAL_EINVAL (size or cell < 1), MURAL_ERANGE, MURAL_ENOMEM. */
int    lb_costmap_init(lb_costmap *m, int width, int height, int cell);
void   lb_costmap_fini(lb_costmap *m);         /* accepts a zeroed map */
void   lb_costmap_clear(lb_costmap *m);
/* Adds one primitive whose screen bounding box is r (pixels, clipped to the screen;
 * nothing if it falls outside): prim_cost is spread evenly over the n cells the clipped
 * box overlaps (each gets prim_cost / n: MAHD's weighting by inverse size), and pixel_cost
 * per covered pixel goes to the cells holding those pixels.  Invalidates the table. */
void   lb_costmap_add(lb_costmap *m, img_rect r, double prim_cost, double pixel_cost);
/* Builds the summed-area table; call after the last add. */
void   lb_costmap_finish(lb_costmap *m);
/* Estimated cost of pixel rectangle r (clipped to the screen), taking each cell's cost as
 * uniform over its pixels: exact O(1) for cell-aligned rectangles, O(rows) otherwise.
 * The map must be finished. */
double lb_costmap_sum(const lb_costmap *m, img_rect r);

/* ---- plans ---- */

typedef struct lb_task {
    img_rect rect;      /* pixels of the frame */
    int      node;      /* 0..nodes-1, or -1: taken on demand */
    double   est;       /* estimated cost (cost map, measured times, or pixel count) */
} lb_task;

typedef struct lb_plan {
    int      ntasks;
    lb_task *tasks;     /* in start order */
    int      on_demand; /* 1 if tasks have node -1 and go to whoever asks next */
} lb_plan;

void lb_plan_fini(lb_plan *p);                  /* accepts a zeroed plan */

/* Measured times of the previous frame's tasks, for the reactive strategy: times[i] is
 * the time of task i of the plan it returned last (reactive plans list the tiles of one
 * fixed grid in grid order, so i is also the tile's grid index). */
typedef struct lb_feedback {
    int           ntasks;
    const double *times;
} lb_feedback;

/* State a strategy keeps across frames (reactive: smoothed times and the assignment).
 * Zero-initialise; lb_state_fini frees. */
typedef struct lb_state {
    int     ntasks, nodes;
    double *smooth;     /* smoothed time per tile */
    int    *assign;     /* node per tile of the current assignment */
    int     changes;    /* assignments adopted so far, the first included (tests/stats) */
    int     measured;   /* smooth holds measured times (not the first estimate) */
} lb_state;
void lb_state_fini(lb_state *s);

typedef struct lb_input {
    int               width, height;   /* the frame */
    int               nodes;           /* 1..LB_MAX_NODES */
    int               tile_w, tile_h;  /* static/dynamic/reactive tile size; 0: from granularity */
    double            granularity;     /* tiles per node when tile_w is 0 (default 1 / 4 / 4) */
    const lb_costmap *cost;            /* adaptive: required; others: for estimates (NULL: area) */
    const lb_feedback *feedback;       /* reactive: last frame's times (NULL on the first) */
    double            smoothing;       /* reactive: weight of the newest time, (0,1]; 0: 0.5 */
    double            hysteresis;      /* reactive: required relative gain to re-pack; 0: 0.1 */
} lb_input;

enum { LB_STATIC = 1, LB_DYNAMIC = 2, LB_ADAPTIVE = 3, LB_REACTIVE = 4 };
#define LB_CAP_ON_DEMAND 1u     /* plan tasks go to idle nodes (needs a work queue) */
#define LB_CAP_COST      2u     /* uses the cost map */
#define LB_CAP_FEEDBACK  4u     /* uses measured times and keeps state */

/* A strategy's entry.  OUT: *plan (lb_plan_fini it; zeroed on error).  st may be NULL for
 * strategies without LB_CAP_FEEDBACK. */
typedef int (*lb_entry)(const lb_input *in, lb_state *st, lb_plan *plan, mural_error *e);

typedef struct lb_strategy {
    int         id;
    const char *name;   /* "static", "dynamic", "adaptive", "reactive" */
    unsigned    caps;
    lb_entry    plan;
} lb_strategy;

int                lb_strategy_count(void);
const lb_strategy *lb_strategy_at(int i);
const lb_strategy *lb_strategy_get(int id);
const lb_strategy *lb_strategy_find(const char *name);

/* Checks the input then calls s->plan.  Errors: MURAL_EINVAL (sizes, nodes, missing cost
 * map or state), MURAL_ERANGE (too many tasks; more nodes than cells), MURAL_ENOMEM. */
int  lb_run(const lb_strategy *s, const lb_input *in, lb_state *st, lb_plan *plan,
            mural_error *e);

/* ---- helpers (also unit-test hooks) ---- */

/* Tile grid of about `count` near-square tiles over a width x height frame.  OUT: *nx,
 * *ny (each >= 1, at most the frame's side). */
void lb_grid_for_count(int width, int height, int count, int *nx, int *ny);
/* The plan's tasks as an nx x ny grid of tiles (row-major; edge tiles take the rest),
 * node -1, est = cost map sum or pixel count.  Errors: MURAL_ERANGE, MURAL_ENOMEM. */
int  lb_grid_plan(int width, int height, int nx, int ny, const lb_costmap *cost, lb_plan *p);
/* Estimated load of each node of a plan with assigned nodes (sum of est).  OUT: loads. */
void lb_plan_loads(const lb_plan *p, int nodes, double *loads);
/* Replays a plan with true task costs: assigned tasks add to their node; on-demand tasks
 * go, in order, to the node that becomes free first (lowest index on ties).  OUT:
 * finish[node]. */
void lb_simulate(const lb_plan *p, const double *cost, int nodes, double *finish);
/* LB = fastest node's finish / slowest node's finish (1 = perfect); 1 if all are 0. */
double lb_ratio(const double *finish, int nodes);

#endif
