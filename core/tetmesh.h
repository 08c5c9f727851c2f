/* Tetrahedral meshes (irregular grids) with one scalar per vertex, as the loaders produce
 * them and the tetrahedral renderers (render/tet/) consume them.
 *
 * Positions and scalars are float (what the files hold); renderers compute in double.  Cells
 * are four vertex indices each, any orientation (the loaders do not reorder them); cells may
 * be degenerate (zero volume), the renderers give them zero length.  Inside a cell the scalar
 * is the linear (barycentric) interpolation of its four vertex values.
 *
 * Formats (doc/irregular.md):
 *  - VTK legacy unstructured grids (.vtk), ASCII or BINARY (big-endian), DATASET
 *    UNSTRUCTURED_GRID, version 2.0-4.2 layout (CELLS n size with "4 a b c d" rows), cell
 *    type 10 (VTK_TETRA) only; the scalar is the first 1-component SCALARS array of
 *    POINT_DATA (or the one named), else the first 1-component FIELD array.
 *  - TetGen's .node/.ele pair: the scalar is vertex attribute `attr` (0-based) of the .node
 *    file; .ele rows with 4 or 10 nodes (the first 4, the corners, are used); indices start
 *    at the first row's number (0 or 1, as TetGen writes them). */
#ifndef MURAL_CORE_TETMESH_H
#define MURAL_CORE_TETMESH_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/vmath.h"

#define TETMESH_MAX_VERTS (1u << 28)
#define TETMESH_MAX_CELLS (1u << 28)
#define TETMESH_FILE_MAX  ((size_t)1 << 36)   /* files over 64 GiB are refused */

typedef struct tetmesh {
    size_t    nverts, ncells;
    float    *pos;     /* 3 * nverts */
    float    *val;     /* nverts scalars */
    uint32_t *cell;    /* 4 * ncells vertex indices, each < nverts */
} tetmesh;

/* Allocates room for nverts vertices and ncells cells (contents undefined).  Limits are
 * checked before allocating.  Errors: MURAL_ERANGE over TETMESH_MAX_*, MURAL_ENOMEM. */
int    tetmesh_init(tetmesh *m, size_t nverts, size_t ncells);
void   tetmesh_fini(tetmesh *m);            /* accepts a zeroed mesh */
size_t tetmesh_bytes(const tetmesh *m);
/* Every index < nverts, every position and scalar finite: 0 or MURAL_EFORMAT. */
int    tetmesh_validate(const tetmesh *m);
box3   tetmesh_bounds(const tetmesh *m);
/* Smallest and largest scalar (0, 0 for an empty mesh). */
void   tetmesh_range(const tetmesh *m, float *lo, float *hi);
/* Mean length of the cells' edges (0 for no cells): the renderers' default step scale. */
double tetmesh_mean_edge(const tetmesh *m);
/* Copies the cells keep[c] != 0 of src, and only the vertices they use (renumbered in
 * their original order), into *out.  Errors: MURAL_ENOMEM, MURAL_ERANGE. */
int    tetmesh_subset(const tetmesh *src, const uint8_t *keep, tetmesh *out);

/* Parsers of files held in memory; `name` is used in messages ("NAME: byte 123: ...",
 * "NAME:12: ...").  scalar: the POINT_DATA array to use, NULL = the first.  *out is zeroed
 * first and left zeroed on error.  Errors: MURAL_EFORMAT (where, what was expected),
 * MURAL_ETRUNC, MURAL_EUNSUP (other cell types, other datasets, VTK 5 layout), MURAL_ERANGE
 * (counts over the limits or larger than the input could hold), MURAL_ENOMEM. */
int tetmesh_parse_vtk(const uint8_t *buf, size_t len, const char *name, const char *scalar,
                      tetmesh *out, mural_error *e);
int tetmesh_parse_tetgen(const uint8_t *node, size_t nlen, const uint8_t *ele, size_t elen,
                         const char *name, int attr, tetmesh *out, mural_error *e);

/* Loads path by its suffix: .vtk (VTK legacy), .node or .ele (the TetGen pair: the other
 * file has the same stem).  attr: the TetGen attribute to use (0 = the first).  Errors:
 * MURAL_EUNSUP (unknown suffix), the reader's and the parser's, with the path. */
int tetmesh_load(const char *path, int attr, tetmesh *out, mural_error *e);

#endif
