/* Wavefront OBJ reader producing the mesh of core/mesh.h (geometry only).
 *
 * Reads "v x y z [w]" (w ignored) and the common "v x y z r g b" colour extension (floats
 * 0..1), "vn", "vt" (counted, only to check face references), and "f" with corners written
 * v, v/vt, v/vt/vn or v//vn; negative indices count back from the latest element.  Polygons
 * are fan-triangulated; a face with fewer than 3 corners is an error.  Comments (#), blank lines,
 * CRLF and backslash line continuations are accepted; the other OBJ statements (o, g, s,
 * usemtl, mtllib, l, p, curves and surfaces) are ignored, unknown keywords are an error.
 *
 * Normals: OBJ attaches a normal to each face corner, the mesh to each vertex.  When every
 * corner of every face names a normal, each distinct (position, normal) pair becomes one mesh
 * vertex (vertices are split where normals differ, and positions no face uses are dropped);
 * otherwise normals are ignored, nrm is NULL, and the mesh vertices are the file's v
 * statements in order.  doc/mesh-formats.md lists the rules and limits. */
#ifndef MURAL_CORE_OBJ_H
#define MURAL_CORE_OBJ_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/mesh.h"

/* Parses an OBJ file held in buf[0..len) (need not be NUL-terminated) into *out, which is
 * overwritten (the caller later calls mesh_fini).  name is used only in messages (NULL gives
 * "<memory>").  Thread-safe.  Errors (out left zeroed): MURAL_EFORMAT (the message gives
 * "name:line:" and what was expected: bad numbers, index 0 or out of range, short faces,
 * unknown statements), MURAL_ERANGE (over the mesh limits), MURAL_ENOMEM, MURAL_EINVAL. */
int obj_parse(const uint8_t *buf, size_t len, const char *name, mesh *out, mural_error *e);

/* The parser in callback form, for readers that must not hold the whole mesh (a sort-last
 * node keeping its share, render/scene/meshvisit.h).  Each callback gets the line of the statement,
 * returns 0 to go on or an error code (having set e) to stop the parse with it; any may be
 * NULL.  vertex: the i-th "v" statement (rgb NULL without the colour extension; floats as
 * written); normal: the i-th "vn"; tri: one triangle of a face after the fan triangulation,
 * v[k] the 0-based position index and vn[k] the normal index or OBJ_NONE, both checked
 * against the statements so far.  The checks and error messages are obj_parse's.  Whether
 * the mesh splits vertices by normal (every corner has one) is known only at the end. */
#define OBJ_NONE UINT32_MAX
typedef struct obj_visitor {
    void *ud;
    int (*vertex)(void *ud, unsigned long line, size_t i, const float pos[3], const float *rgb);
    int (*normal)(void *ud, unsigned long line, size_t i, const float nrm[3]);
    int (*tri)(void *ud, unsigned long line, const uint32_t v[3], const uint32_t vn[3]);
} obj_visitor;
int obj_visit(const uint8_t *buf, size_t len, const char *name, const obj_visitor *v,
              mural_error *e);

/* Reads the file at path and parses it as obj_parse does (errors also MURAL_EIO,
 * MURAL_ENOENT). */
int obj_load(const char *path, mesh *out, mural_error *e);

#endif
