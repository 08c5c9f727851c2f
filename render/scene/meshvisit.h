/* Streaming a scene's mesh without holding it: the vertex records, OBJ normal records and
 * triangles of mesh i, in file order, as the loaders (render/scene/load.h) would read them, but
 * handed to callbacks one at a time instead of stored.  A sort-last node builds its share from
 * a few passes (render/scene/meshshare.h); the master histograms the vertices.
 *
 * Sources: "builtin:NAME" (render/scene/genmesh.h generates on demand), .ply (core/ply.h) and .obj
 * (core/obj.h), both parsed from a read-only mmap of the file (.stl, core/stl.h, has no
 * vertex list to stream: mv_open merges its corners into a mesh held until mv_close, so an
 * STL costs a node the whole merged mesh while its share is built): clean file-backed pages are
 * shared with the page cache and evictable, so a pass costs no private memory and a second
 * pass re-reads the file from the cache (doc/sort-last.md).  Parser errors (file, line or
 * byte offset, what was expected) are the loaders'.
 *
 * The data model is the file's.  Vertex record i is a PLY vertex, an OBJ "v" statement or a
 * builtin vertex: position, and normal / colour when the mesh has them (colours as the mesh
 * stores them, RGBA8).  For OBJ with corner normals (every corner of every face names one,
 * mv_info.corner_nrm) the loader's mesh vertices are the distinct (v, vn) pairs; the normal
 * records ("vn") come separately and triangles carry the vn indices. */
#ifndef MURAL_RENDER_SCENE_MESHVISIT_H
#define MURAL_RENDER_SCENE_MESHVISIT_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/scene.h"

typedef struct mv_info {
    size_t nverts;     /* vertex records */
    size_t nnormals;   /* OBJ "vn" records of a corner_nrm mesh (0 otherwise) */
    size_t ntris;      /* triangles after fan triangulation */
    int    has_nrm;    /* vertex records carry normals (PLY nx ny nz, builtin) */
    int    has_col;    /* the mesh has vertex colours */
    int    corner_nrm; /* OBJ: mesh vertices are (v, vn) pairs, normals from the vn records */
} mv_info;

/* Callbacks return 0 to go on, or an error code (having set the pass's mural_error) to stop
 * the pass with it.  Any may be NULL. */
typedef struct mv_visitor {
    void *ud;
    /* vertex record i: nrm NULL unless has_nrm, col NULL unless has_col */
    int (*vertex)(void *ud, size_t i, const float pos[3], const float *nrm, const uint8_t *col);
    /* OBJ normal record i (corner_nrm meshes only) */
    int (*normal)(void *ud, size_t i, const float nrm[3]);
    /* triangle t: vertex record indices (< nverts), and for corner_nrm meshes the normal
     * record indices (< nnormals), else vn NULL */
    int (*tri)(void *ud, size_t t, const uint32_t v[3], const uint32_t *vn);
} mv_visitor;

typedef struct mv_src mv_src;

/* Opens mesh `index` of s (path resolved against the scene's folder), maps the file and
 * runs one counting pass over it, so format errors surface here.  Errors: MURAL_EINVAL (no
 * such mesh), MURAL_ENOENT (no file, unknown builtin), MURAL_EIO, MURAL_EUNSUP (file type),
 * MURAL_ERANGE (over the mesh limits), the parsers' codes; the message names the path. */
int  mv_open(const scene *s, int index, mv_src **out, mural_error *e);
void mv_close(mv_src *m);                       /* accepts NULL */
const mv_info *mv_get_info(const mv_src *m);
/* One pass: every vertex record, normal record and triangle, in file order, to v's
 * callbacks (a PLY or OBJ file is re-parsed each pass; NULL callbacks cost only the
 * parsing).  Errors: the callbacks' codes, the parsers', MURAL_EIO (the file no longer
 * agrees with mv_open's counts: rewritten in place). */
int  mv_pass(mv_src *m, const mv_visitor *v, mural_error *e);

#endif
