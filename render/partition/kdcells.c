/* The kd tree over a mesh's cell grid: the master histograms owned triangles (or vertices)
 * on a coarse grid over the world bounds and the kd builder (kdgrid.c) balances the cells'
 * weights; boxes come out in cells. */
#include "render/partition/partition_int.h"

#include <math.h>
#include <string.h>

#if PART_MAX_CELLS > 1024
#error "kd cells: the cell grid is meant to be small"
#endif

int part_kd_cells(const int n[3], const double *w, int parts, part_tree *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (!n || !w || parts < 1 || parts > PART_MAX_PARTS)
        return err_set(e, MURAL_EINVAL, "kd cells: bad arguments (parts %d)", parts);
    size_t nc = 1;
    for (int a = 0; a < 3; a++) {
        if (n[a] < 1 || n[a] > PART_MAX_CELLS)
            return err_set(e, MURAL_EINVAL, "kd cells: %d cells on axis %d", n[a], a);
        nc *= (size_t)n[a];
    }
    for (size_t i = 0; i < nc; i++)
        if (!(w[i] >= 0) || !isfinite(w[i]))
            return err_set(e, MURAL_EINVAL, "kd cells: weight of cell %zu is %g", i, w[i]);
    if ((size_t)parts > nc)
        return err_set(e, MURAL_ERANGE, "kd cells: %d parts but only %zu cells", parts, nc);
    /* a grid of 1-sample bricks whose samples are the cells: boxes come out in cells */
    part_bricks g;
    memset(&g, 0, sizeof g);
    int maxn = 1;
    for (int a = 0; a < 3; a++) {
        g.dim[a] = g.n[a] = n[a];
        if (n[a] > maxn) maxn = n[a];
    }
    g.brick = 1;
    part_grid c;
    memset(&c, 0, sizeof c);
    c.b = &g;
    c.t = out;
    c.e = e;
    c.w = w;
    int rc = part_grid_scratch(&c, maxn, parts, out);
    if (rc) {
        rc = err_set(e, MURAL_ENOMEM, "kd cells: out of memory");
    } else {
        int lo[3] = { 0, 0, 0 }, root;
        rc = part_grid_node(&c, lo, n, parts, &root);
    }
    part_grid_scratch_free(&c);
    if (rc) part_tree_fini(out);
    return rc;
}
