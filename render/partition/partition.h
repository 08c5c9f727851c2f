/* Data partitioning for sort-last: content-balanced kd trees (axis-aligned BSP trees) for
 * volumes and meshes, the optimal contiguous 1D split they are compared against, and the
 * visibility order of the leaves for compositing.
 *
 * Volumes: the work of a ray caster that skips empty space is roughly proportional to the
 * number of non-empty bricks (cubes of `brick` cells whose value range has non-zero opacity
 * under the transfer function), so cuts balance those counts, not the volume (PVR's
 * content-based load balancing).  A node with k of the P parts below it gets floor(k/2)
 * parts on its low side and the rest on its high side, and the cut is placed so the low
 * side's count is as close as possible to floor(k/2)/k of the node's count.
 *
 * Coordinates: a volume tree works in voxel index space.  Brick b on an axis covers cells
 * [b*B, (b+1)*B) i.e. samples b*B .. (b+1)*B inclusive.  A leaf's box is the half-open
 * sample range [lo, hi) it owns; as in the volume renderer (render/volume/volume.h) it owns the
 * region between the planes half way between sample layers, [lo - 1/2, hi - 1/2) in index
 * space (clipped to [0, dim-1]), so a cut between boxes [.., c) and [c, ..) is the plane
 * at index c - 1/2 (part_node.cut).  Rendering that region reads samples lo-1 .. hi: the
 * ghost layer (part_ghost_box).  A mesh tree works in the
 * mesh's own coordinates.  Leaves are numbered 0..P-1 left to right (low side first), so
 * leaf i is naturally rank i. */
#ifndef MURAL_RENDER_PARTITION_PARTITION_H
#define MURAL_RENDER_PARTITION_PARTITION_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/mesh.h"
#include "core/tf.h"
#include "core/vmath.h"
#include "core/volume.h"

#define PART_MAX_PARTS 4096

/* ---- 1D splits (unit-test hooks, also used for slabs) ---- */

/* Optimal contiguous split of n weights into `parts` non-empty runs minimising the sum of
 * squared differences between each run's sum and the mean (dynamic programming,
 * O(parts * n^2)).  Ties are broken deterministically: each run ends at the smallest
 * position that reaches the optimum.
 * OUT: cuts[0..parts], cuts[0] = 0, cuts[parts] = n, run i = [cuts[i], cuts[i+1]).
 * Errors: MURAL_EINVAL (parts < 1, parts > n, negative or non-finite weight), MURAL_ENOMEM. */
int  part_split_1d_optimal(const double *w, int n, int parts, int *cuts);
/* Equal-length split: cuts[i] = floor(i * n / parts).  Errors: MURAL_EINVAL. */
int  part_split_1d_equal(int n, int parts, int *cuts);
/* sums[i] = sum of w over run i of cuts (parts runs). */
void part_run_sums(const double *w, const int *cuts, int parts, double *sums);

/* ---- bricks of a volume ---- */

/* Value range of every brick of a grid; filled incrementally (a reader streaming the file
 * can add slab by slab) so no node needs the whole volume in memory. */
typedef struct part_bricks {
    int    dim[3];      /* full grid, samples */
    int    brick;       /* cells per brick side, >= 1 */
    int    n[3];        /* bricks per axis = max(1, ceil((dim-1)/brick)) */
    float *vmin, *vmax; /* n[0]*n[1]*n[2] each, x fastest; vmin > vmax: no sample yet */
} part_bricks;

/* Errors: MURAL_EINVAL (dim < 1 or > VOLUME_MAX_DIM, brick < 1), MURAL_ERANGE (too many
 * bricks: over 1<<26), MURAL_ENOMEM. */
int  part_bricks_init(part_bricks *b, const int dim[3], int brick);
void part_bricks_fini(part_bricks *b);       /* accepts a zeroed struct */
/* Adds every sample v holds (its box [lo,hi) of the same grid) to the bricks that contain
 * it (a sample on a brick boundary belongs to both).  Errors: MURAL_EINVAL (other grid). */
int  part_bricks_add_volume(part_bricks *b, const volume *v);
/* 1 if brick (bi,bj,bk) is non-empty under tf: tf_max_opacity over its range > 0. */
int  part_brick_nonempty(const part_bricks *b, const tf1d *tf, int bi, int bj, int bk);

/* ---- kd trees ---- */

typedef struct part_node {
    int    axis;        /* 0,1,2; -1 for a leaf */
    double cut;         /* plane position on axis (voxel index or mesh coordinate) */
    int    child[2];    /* node indices: [0] low side (coordinate < cut), [1] high side */
    int    leaf;        /* leaf number for a leaf, else -1 */
    int    parts;       /* leaves at or below this node */
    double weight;      /* content at or below (non-empty bricks, triangles or cost) */
} part_node;

typedef struct part_tree {
    int        nnodes, nleaves;
    part_node *nodes;       /* nodes[0] is the root */
    int       *leaf_node;   /* leaf -> node index */
    int      (*box)[6];     /* volume trees: leaf sample box lo[3], hi[3]; else NULL */
    int      (*need)[6];    /* volume trees: the part of box the leaf must load and render,
                             * part_tight_box (all zero: nothing); else NULL */
    box3      *bounds;      /* mesh trees: bounds of each leaf's triangles; else NULL */
} part_tree;

void part_tree_fini(part_tree *t);           /* accepts a zeroed tree */

/* Content-balanced kd tree of `parts` leaves over the brick grid: each cut lies on a brick
 * boundary, on the axis whose best cut balances the non-empty brick counts of the two sides
 * best (in proportion to the parts each side gets; ties: longest axis in samples).  When a
 * node holds no non-empty brick its bricks are balanced by count instead.  OUT: *out
 * (part_tree_fini it), out->box and out->need per leaf.  Errors: MURAL_EINVAL, MURAL_ERANGE (more parts
 * than bricks can give; detail in e), MURAL_ENOMEM. */
int  part_kd_volume(const part_bricks *b, const tf1d *tf, int parts, part_tree *out,
                    mural_error *e);
/* part_kd_volume under a memory budget: no leaf may need (out->need, the tight box of its
 * non-empty bricks, which is what a node loads) more than (1 + slack) / parts of the grid's
 * samples, so a node's data stays near 1/P however the content lies (the hard limit when
 * the data does not fit one node).  The boxes themselves are not limited: content balance
 * makes boxes over empty space large, and they cost nothing.  Each cut balances content
 * among the cuts that leave both sides' non-empty parts spatially splittable within the
 * budget down to their leaves; a node where no cut does is cut as part_kd_volume would.
 * slack 0 = no budget (part_kd_volume).  Errors: as part_kd_volume (MURAL_EINVAL also for a
 * negative or NaN slack). */
int  part_kd_volume_budget(const part_bricks *b, const tf1d *tf, int parts, double slack,
                           part_tree *out, mural_error *e);

/* Mixed scenes (meshes inside a volume, doc/sort-last.md "Mixed scenes"): part_kd_volume
 * (no budget) balancing per brick the weight nonempty(brick) + extra[brick] instead of the
 * non-empty count alone; extra[] (b->n[0]*n[1]*n[2], x fastest, >= 0, finite) is the
 * brick's share of the meshes' cost in units of one non-empty brick.  Boxes and needs as
 * part_kd_volume.  Errors: as part_kd_volume, MURAL_EINVAL for a bad weight. */
int  part_kd_volume_weighted(const part_bricks *b, const tf1d *tf, const double *extra,
                             int parts, part_tree *out, mural_error *e);

/* Content-balanced kd tree over a grid of n[0] x n[1] x n[2] cells (x fastest) with weight
 * w[cell] >= 0 each (a mesh's vertex counts, render/scene/meshshare.h): the cuts of
 * part_kd_volume (same axis choice, balance and tie rules, no budget) on cell boundaries.
 * OUT: *out, out->box per leaf in cells, half-open [lo, hi); a cut between cells c-1 and c
 * has part_node.cut = c - 1/2.  Errors: MURAL_EINVAL (n outside 1..PART_MAX_CELLS, negative
 * or non-finite weight), MURAL_ERANGE (more parts than cells), MURAL_ENOMEM. */
#define PART_MAX_CELLS 256
int  part_kd_cells(const int n[3], const double *w, int parts, part_tree *out, mural_error *e);

/* kd tree over triangle centroids balancing triangle counts, or cost[t] per triangle when
 * cost is not NULL; cuts on the longest axis of the centroids' bounds.  OUT: owner[t] =
 * leaf of triangle t (m->ntris entries, caller-allocated), tree->bounds = bounds of each
 * leaf's triangles (meshes' leaves may overlap: triangles straddle cuts).  Errors:
 * MURAL_EINVAL, MURAL_ERANGE (fewer triangles than parts), MURAL_ENOMEM. */
int  part_kd_mesh(const mesh *m, const float *cost, int parts, part_tree *out,
                  int *owner, mural_error *e);

/* Leaves front to back as seen from eye (in the tree's coordinates; for a volume tree the
 * eye in voxel index space, see part_world_to_index): at each node the child on the eye's
 * side comes first; an eye exactly on a cut plane takes the low side first, which is also
 * valid because no ray from a point on the plane enters both sides.  OUT: order[nleaves]. */
void part_order(const part_tree *t, const double eye[3], int *order);

/* The part of sample box `box` a node really needs: the bounding box (in samples, half-open,
 * clipped to box) of the non-empty bricks whose cells lie in box, so empty space is neither
 * loaded nor rendered.  OUT: out[6] (lo[3], hi[3]); all zero if box holds no non-empty
 * brick.  Returns the number of non-empty bricks found.  Load out's ghost box. */
long part_tight_box(const part_bricks *b, const tf1d *tf, const int box[6], int out[6]);

/* Voxel index coordinates of a world point for a grid with origin and spacing. */
void part_world_to_index(const double origin[3], const double spacing[3], vec3 world,
                         double out[3]);

/* The box expanded by one sample on every side, clipped to [0, dim): what a node must
 * load to render box.  box and out: lo[3], hi[3] (out may alias box). */
void part_ghost_box(const int box[6], const int dim[3], int out[6]);

#endif
