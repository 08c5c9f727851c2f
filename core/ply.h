/* PLY (Stanford polygon file) reader and writer producing / consuming the mesh of core/mesh.h.
 *
 * Reads the ascii, binary_little_endian and binary_big_endian encodings, every PLY scalar type
 * under both its old (char, uchar, ..., double) and sized (int8, ..., float64) names, and list
 * properties with any count and item type.  From the "vertex" element it takes x, y, z
 * (required), nx, ny, nz (used only when all three are present) and red, green, blue with
 * optional alpha (integer types are clamped to 0..255, float types are scaled from 0..1).  From
 * the "face" element it takes the list "vertex_indices" (or "vertex_index"); polygons are
 * fan-triangulated and faces with fewer than 3 corners are skipped.  Every other property and
 * element is skipped.  In ascii files each record must sit on its own line.  doc/mesh-formats.md
 * lists the exact rules and limits. */
#ifndef MURAL_CORE_PLY_H
#define MURAL_CORE_PLY_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/mesh.h"

enum { PLY_ASCII = 0, PLY_BINARY_LE = 1, PLY_BINARY_BE = 2 };

/* Parses a whole PLY file held in buf[0..len) (need not be NUL-terminated) into *out, which is
 * overwritten (the caller later calls mesh_fini).  name is used only in error messages (NULL
 * gives "<memory>").  Thread-safe; buf is not modified.
 * Errors (out is left zeroed): MURAL_EFORMAT (bad header or value; the message names the header
 * line, ascii line or binary byte offset and what was expected), MURAL_ETRUNC (data ends early,
 * including header counts that cannot fit in the bytes that follow), MURAL_ERANGE (counts over
 * the mesh limits or that would overflow), MURAL_ENOMEM, MURAL_EINVAL (NULL out). */
int ply_parse(const uint8_t *buf, size_t len, const char *name, mesh *out, mural_error *e);

/* The parser in callback form, for readers that must not hold the whole mesh (a sort-last
 * node keeping its share, render/scene/meshvisit.h).  Each callback returns 0 to go on or an error
 * code (having set e) to stop the parse with that code; any may be NULL.  begin comes once
 * after the header: nverts vertex records, nfaces face records, whether the records carry
 * normals and colours.  vertex comes once per vertex record in file order (nrm / col NULL
 * when the file has none; colours as ply_parse stores them), tri once per triangle after the
 * fan triangulation, in file order, every index checked < nverts.  The checks and error
 * messages are ply_parse's. */
typedef struct ply_visitor {
    void *ud;
    int (*begin)(void *ud, size_t nverts, size_t nfaces, int has_nrm, int has_col);
    int (*vertex)(void *ud, size_t i, const float pos[3], const float *nrm, const uint8_t *col);
    int (*tri)(void *ud, const uint32_t v[3]);
} ply_visitor;
int ply_visit(const uint8_t *buf, size_t len, const char *name, const ply_visitor *v,
              mural_error *e);

/* Reads the file at path and parses it as ply_parse does (errors also MURAL_EIO,
 * MURAL_ENOENT when the file does not exist). */
int ply_load(const char *path, mesh *out, mural_error *e);

/* Writes m to path in the given encoding (PLY_ASCII, PLY_BINARY_LE or PLY_BINARY_BE): float
 * x y z, float nx ny nz when m->nrm, uchar red green blue alpha when m->col, and faces as
 * "list uchar uint vertex_indices".  The file is replaced.  Errors: MURAL_EINVAL (bad format
 * or an index >= nverts), MURAL_EIO. */
int ply_write(const char *path, const mesh *m, int format, mural_error *e);

#endif
