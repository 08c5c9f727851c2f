/* STL (stereolithography) triangle files: reader and writer for the mesh of core/mesh.h.
 *
 * Reads both encodings.  Binary: an 80-byte header, a little-endian uint32 triangle count,
 * then per triangle 12 little-endian floats (facet normal, three corners) and a 16-bit
 * attribute word; the file must be exactly 84 + 50 * count bytes.  ASCII: "solid [name]",
 * then "facet normal nx ny nz / outer loop / vertex x y z (three times) / endloop /
 * endfacet" per triangle, "endsolid [name]"; keywords in any case, any whitespace, several
 * solids one after the other.  A file is binary when its size is exactly 84 + 50 * (the
 * count at byte 80) - also when it starts with "solid", as some exporters write - and ASCII
 * when it starts with "solid" otherwise.
 *
 * STL has no shared vertices: corners with bit-identical coordinates (-0 counted as +0) are
 * merged into one mesh vertex, numbered in order of first appearance, as ParaView's and
 * VTK's readers do by default, so smooth shading works and an STL of a PLY's triangles
 * gives the PLY's mesh (vertices the triangles use, in the order they first use them).
 * Facet normals and the attribute word are ignored (normals come from the shading, as for a
 * PLY without normals).  doc/mesh-formats.md has the rules and limits. */
#ifndef MURAL_CORE_STL_H
#define MURAL_CORE_STL_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/mesh.h"

/* Parses an STL file held in buf[0..len) into *out (overwritten; the caller later calls
 * mesh_fini); name is used in messages (NULL: "<memory>").  Thread-safe.  Errors (out left
 * zeroed): MURAL_EFORMAT (not STL, a bad number, keyword or non-finite coordinate: the
 * message gives "name:line:" or "name: byte N:" and what was expected), MURAL_ETRUNC (a
 * binary file shorter than its count says, an ASCII file ending inside a facet),
 * MURAL_ERANGE (over the mesh limits), MURAL_ENOMEM, MURAL_EINVAL. */
int stl_parse(const uint8_t *buf, size_t len, const char *name, mesh *out, mural_error *e);

/* The triangles one at a time, in file order, each as its three corners (the checks and
 * messages are stl_parse's; no merging).  tri returns 0 to go on or an error code (having
 * set e) to stop.  *ntris (optional) gets the count. */
typedef int (*stl_tri_fn)(void *ud, size_t t, const float corner[3][3]);
int stl_visit(const uint8_t *buf, size_t len, const char *name, stl_tri_fn tri, void *ud,
              size_t *ntris, mural_error *e);

/* Reads the file at path and parses it as stl_parse does (errors also MURAL_EIO, MURAL_ENOENT). */
int stl_load(const char *path, mesh *out, mural_error *e);

/* Writes m's triangles to path: binary (binary != 0, facet normals from the corners) or
 * ASCII (%.9g: every float reads back exactly).  Errors: MURAL_EINVAL, MURAL_EIO. */
int stl_write(const char *path, const mesh *m, int binary, mural_error *e);

#endif
