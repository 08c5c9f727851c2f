/* Triangle meshes as the loaders (PLY, OBJ) produce them and the rasterizers consume them:
 * shared vertices, indexed triangles.  Polygons are fan-triangulated by the loaders. */
#ifndef MURAL_CORE_MESH_H
#define MURAL_CORE_MESH_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/vmath.h"

#define MESH_MAX_VERTS (1u << 28)
#define MESH_MAX_TRIS  (1u << 28)
#define MESH_FILE_MAX  ((size_t)1 << 36)   /* mesh files over 64 GiB are refused */

typedef struct mesh {
    size_t    nverts, ntris;
    float    *pos;    /* 3 * nverts */
    float    *nrm;    /* 3 * nverts, or NULL when the file has none */
    uint8_t  *col;    /* 4 * nverts RGBA, or NULL when the file has none */
    uint32_t *tri;    /* 3 * ntris vertex indices, each < nverts */
} mesh;

/* Allocates room for nverts vertices (with normals / colours when asked) and ntris triangles;
 * contents undefined.  Errors: MURAL_ERANGE over the limits, MURAL_ENOMEM. */
int  mesh_init(mesh *m, size_t nverts, size_t ntris, int with_normals, int with_colors);
void mesh_fini(mesh *m);                 /* accepts a zeroed mesh */
box3 mesh_bounds(const mesh *m);
/* Checks every index < nverts and every position finite: 0 or MURAL_EFORMAT. */
int  mesh_validate(const mesh *m);
/* Computes area-weighted vertex normals (allocating nrm if NULL). */
int  mesh_compute_normals(mesh *m);
/* Bytes held by the mesh's arrays. */
size_t mesh_bytes(const mesh *m);

/* A parser of a whole mesh file held in memory (ply_parse, obj_parse). */
typedef int (*mesh_parse_fn)(const uint8_t *buf, size_t len, const char *name, mesh *out,
                             mural_error *e);
/* Reads the file at path whole (at most MESH_FILE_MAX bytes) and parses it with parse into
 * *out (zeroed first).  Errors: MURAL_EINVAL (NULL argument), the reader's, the parser's. */
int  mesh_load_file(const char *path, mesh_parse_fn parse, mesh *out, mural_error *e);

#endif
