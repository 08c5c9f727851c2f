/* Internal to render/partition/: the tree allocation shared by the volume and mesh
 * builders, and the kd builder over a grid of weights (kdgrid.c) that kdvol.c and kdcells.c
 * drive. */
#ifndef MURAL_RENDER_PARTITION_PARTITION_INT_H
#define MURAL_RENDER_PARTITION_PARTITION_INT_H

#include "render/partition/partition.h"

/* Allocates nodes (2*parts-1) and leaf_node (parts) of a zeroed tree; nnodes = 0,
 * nleaves = parts.  Errors: MURAL_ENOMEM (t left zeroed). */
int  part_tree_alloc(part_tree *t, int parts);
/* Takes the next node index (nnodes++), initialised as a leaf-less inner node. */
int  part_tree_new_node(part_tree *t);

/* The kd builder's state: a grid of bricks (or cells: 1-sample bricks) with a weight per
 * brick: c->w when set, else the non-empty flags c->full. */
struct bounds;
typedef struct part_grid {
    const part_bricks *b;
    const uint8_t     *full;     /* non-empty flag per brick */
    part_tree         *t;
    int                next_leaf;
    double            *slab;     /* scratch: weights per slab along an axis */
    struct bounds     *pre, *suf; /* scratch: non-empty bounds of the slabs below / above */
    mural_error       *e;
    double             budget;   /* most samples one part may own; 0 = no limit */
    const double      *w;        /* part_kd_cells: weight per cell, instead of full */
} part_grid;

/* Builds the subtree of brick box [lo,hi) with `parts` leaves into c->t; *out its node. */
int  part_grid_node(part_grid *c, const int lo[3], const int hi[3], int parts, int *out);
/* The builder's scratch (maxn slabs) and the tree of `parts` leaves with their boxes.  0 or
 * MURAL_ENOMEM (then free with part_grid_scratch_free and part_tree_fini). */
int  part_grid_scratch(part_grid *c, int maxn, int parts, part_tree *out);
void part_grid_scratch_free(part_grid *c);

#endif
