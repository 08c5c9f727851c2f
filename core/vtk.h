/* VTK image data: legacy .vtk STRUCTURED_POINTS and XML .vti ImageData volumes.
 *
 * Legacy: "# vtk DataFile Version N", a title line, ASCII or BINARY, "DATASET
 * STRUCTURED_POINTS" with DIMENSIONS, SPACING (or ASPECT_RATIO) and ORIGIN in any order,
 * "POINT_DATA n", "SCALARS name type [1]", "LOOKUP_TABLE name", then the samples: ASCII
 * numbers, or BINARY big-endian values (as VTK writes them) right after the LOOKUP_TABLE
 * line.
 * XML: <VTKFile type="ImageData" byte_order=... header_type="UInt32|UInt64"
 * [compressor="vtkZLibDataCompressor"]> <ImageData WholeExtent Origin Spacing> with one
 * <Piece> covering the whole extent, and the point-data array named by PointData's Scalars
 * attribute (else its first DataArray), one component, stored appended (raw or zlib
 * blocks after the "_" of <AppendedData encoding="raw">, or their base64 with
 * encoding="base64"), inline base64 ("binary", raw or zlib), or inline ascii.
 * Types: char/Int8, unsigned_char/UInt8, short/Int16, unsigned_short/UInt16, int/Int32,
 * unsigned_int/UInt32, float/Float32, double/Float64 (core/sample.h: the signed, 32-bit and
 * double ones become float at load).  World space as for NRRD: sample (i,j,k) sits at
 * origin + (i,j,k) * spacing (XML: Origin + (extent start + i) * Spacing).
 *
 * A sort-last node loads only its box [lo, hi): raw data is read row run by row run
 * (through core/nrrd.h's loader), zlib blocks before and after the box are skipped without
 * inflating them, base64 and ASCII text is decoded front to back up to the box's last row
 * keeping only the box.  Memory: the box plus one zlib block.  Sizes are checked against
 * VOLUME_MAX_DIM / VOLUME_MAX_BYTES and against the file's size before allocating.  Errors
 * name the file, the line (header, ASCII data) or byte offset and what was expected.
 * doc/volume-format.md, "VTK image data", has the details. */
#ifndef MURAL_CORE_VTK_H
#define MURAL_CORE_VTK_H

#include <stddef.h>

#include "core/err.h"
#include "core/sample.h"
#include "core/volume.h"

#define VTK_HEADER_MAX (1024 * 1024)   /* longest legacy header / XML part read, bytes */

enum { VTK_RAW = 1, VTK_ASCII, VTK_ZLIB, VTK_B64, VTK_B64_ZLIB };

typedef struct vtk_info {
    int         dim[3];
    sample_type stored;          /* what the file stores */
    vol_type    type;            /* what a load holds */
    double      spacing[3], origin[3];
    int         big_endian;
    int         layout;          /* VTK_RAW .. VTK_B64_ZLIB */
    int         xml;             /* 1: .vti, 0: legacy */
    int         header_bytes;    /* XML binary data: 4 (UInt32) or 8 (UInt64) per header word */
    long long   offset;          /* file offset of the data: raw: first sample; ascii: first
                                    number; zlib: the block header; b64: the first character */
    unsigned long line;          /* ascii: the line at offset */
} vtk_info;

/* Parses a legacy header / the XML part of a .vti held in buf[0..len) (which may continue
 * into the data).  name labels messages.  Errors: MURAL_EFORMAT (syntax, missing fields),
 * MURAL_EUNSUP (valid VTK this reader does not take: other datasets, cell data only, several
 * components or pieces, 64-bit or bit types, other compressors, a Direction other than the
 * identity), MURAL_ERANGE (over VOLUME_MAX_*), MURAL_ETRUNC (buf ends inside the header). */
int vtk_parse_legacy(const char *buf, size_t len, const char *name, vtk_info *out,
                     mural_error *e);
int vtk_parse_xml(const char *buf, size_t len, const char *name, vtk_info *out,
                  mural_error *e);

/* Reads the header of the file at path (legacy or XML by its first bytes). */
int vtk_read_info(const char *path, vtk_info *out, mural_error *e);

/* Loads samples [lo, hi) (out as nrrd_load_box: full grid, held box, spacing, origin, host
 * order; zeroed on failure).  Errors: vtk_read_info's, MURAL_EINVAL (box), MURAL_ETRUNC,
 * MURAL_EFORMAT (bad numbers, corrupt zlib or base64, block sizes that disagree with the
 * grid), MURAL_ENOMEM, MURAL_EIO. */
int vtk_load_box(const char *path, const int lo[3], const int hi[3], volume *out,
                 mural_error *e);
int vtk_load(const char *path, volume *out, mural_error *e);

/* Writers for tests and conversions: v's box as a legacy file (binary != 0: BINARY, else
 * ASCII) or a .vti (zlib != 0: appended zlib blocks of block_bytes, else appended raw;
 * header_bytes 4 or 8), samples stored as `stored` (values converted with a C cast).
 * Errors: MURAL_EINVAL, MURAL_EIO, MURAL_ENOMEM. */
int vtk_write_legacy(const char *path, const volume *v, sample_type stored, int binary,
                     mural_error *e);
int vtk_write_vti(const char *path, const volume *v, sample_type stored, int zlib,
                  int header_bytes, size_t block_bytes, mural_error *e);

#endif
