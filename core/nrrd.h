/* NRRD volume files: header parsing, whole and sub-box loading, writing.
 *
 * Reads the subset of NRRD (teem's "nearly raw raster data", magic NRRD0001..NRRD0005) that
 * Mural's volumes need: 3-D grids of int8, uint8, int16, uint16, int32, uint32, float or
 * double samples (core/sample.h: the signed, 32-bit and double ones become float at load),
 * raw or gzip encoding,
 * either endianness, attached (.nrrd: data after the header's blank line) or detached
 * (.nhdr: "data file:" names the data, relative to the header's folder), with "byte skip"
 * and "line skip".  Spacing comes from "spacings" or from the lengths of the "space
 * directions" vectors; "space origin" sets the origin.  Everything else in the header is
 * checked for syntax and otherwise ignored.  doc/volume-format.md has the details.
 *
 * A node of a sort-last run loads only its box [lo, hi): raw data is read row run by row run
 * with pread(2) (through a bounce buffer of at most 1 MiB); gzip data is streamed through
 * zlib's inflate keeping only the box's rows, so memory is the box plus fixed 64 KiB
 * buffers.  Sizes are checked against
 * VOLUME_MAX_DIM / VOLUME_MAX_BYTES, and the data file's size against the box (raw: every
 * byte; gzip: deflate's maximum ratio), before anything is allocated.
 *
 * Errors name the file, the header line (or byte offset) and what was expected.  All
 * functions are reentrant; they share no state. */
#ifndef MURAL_CORE_NRRD_H
#define MURAL_CORE_NRRD_H

#include <stddef.h>

#include "core/err.h"
#include "core/sample.h"
#include "core/volume.h"

#define NRRD_HEADER_MAX (256 * 1024)   /* longest header accepted, bytes */
#define NRRD_PATH_MAX   1024           /* longest "data file" value */

typedef struct nrrd_info {
    int       dim[3];           /* samples per axis, x fastest */
    vol_type  type;             /* what a load holds: VOL_U8, VOL_U16 or VOL_F32 */
    sample_type stored;         /* what the file stores (core/sample.h: converted at load) */
    double    spacing[3];       /* > 0; 1.0 when the header gives none */
    double    origin[3];        /* "space origin", else 0 */
    int       big_endian;       /* 1: samples stored big-endian (only matters for > 1 byte) */
    int       gzip;             /* 1: gzip encoding, 0: raw */
    long long byte_skip;        /* bytes to skip before the data (after decoding for gzip);
                                   -1 (raw only): the data is the last bytes of the file */
    long long line_skip;        /* lines to skip before byte_skip (in the stored file) */
    char      data_file[NRRD_PATH_MAX];  /* detached data as written in the header; "" if attached */
    size_t    data_offset;      /* attached: byte offset in the header file where data starts */
    int       version;          /* 1..5 from the magic */
} nrrd_info;

/* Parses a header held in buf[0..len): from the magic line up to the first empty line (or
 * the end of buf).  `name` labels messages ("NAME:LINE: expected ..., got ...").  Needs no
 * file system access and never reads outside buf.  On success *out is filled (data_offset is
 * the offset just after the empty line, or len if there was none).
 * Errors: MURAL_EFORMAT (bad magic, syntax, missing type/dimension/sizes/encoding/endian,
 * unknown field), MURAL_EUNSUP (valid NRRD this loader does not read: other sample types,
 * dimension other than 3, 64-bit integers, ascii/hex/bzip2 encodings, multi-file data), MURAL_ERANGE (a size
 * over VOLUME_MAX_DIM or a grid over VOLUME_MAX_BYTES). */
int nrrd_parse_header(const char *buf, size_t len, const char *name, nrrd_info *out,
                      mural_error *e);

/* Reads and parses the header of the file at path without touching the data.  An attached
 * header with no empty line after it is MURAL_ETRUNC.  Errors as nrrd_parse_header plus
 * MURAL_EIO (cannot open/read) and MURAL_ERANGE (header over NRRD_HEADER_MAX). */
int nrrd_read_header(const char *path, nrrd_info *out, mural_error *e);

/* Loads samples [lo, hi) of the volume at path into *out (initialised here with
 * volume_init: out->dim is the full grid, out->lo/hi the box, spacing and origin from the
 * header; samples converted to host byte order).  The caller owns *out and frees it with
 * volume_fini.  On failure *out is left zeroed.  Errors: those of nrrd_read_header,
 * MURAL_EINVAL (box not inside the grid), MURAL_ETRUNC (data shorter than the header says),
 * MURAL_EFORMAT (corrupt gzip stream), MURAL_ENOMEM, MURAL_EIO. */
int nrrd_load_box(const char *path, const int lo[3], const int hi[3], volume *out,
                  mural_error *e);

/* nrrd_load_box for a file whose layout *in already describes (from nrrd_read_header, or
 * filled in by another format's reader whose data is NRRD-like raw or gzip samples at a
 * byte offset: core/vtk.h).  path is the file holding the header (data_file relative to
 * it) and names messages. */
int nrrd_load_info_box(const char *path, const nrrd_info *in, const int lo[3],
                       const int hi[3], volume *out, mural_error *e);

/* nrrd_load_box over the whole grid. */
int nrrd_load(const char *path, volume *out, mural_error *e);

/* Writes the samples v holds (its box [lo, hi), as a grid of hi-lo samples whose origin is
 * that of sample lo) to path as an attached NRRD0004 file, little-endian, raw (gzip = 0) or
 * gzip (gzip != 0) encoding.  Spacing is written as "spacings" when the box origin is zero,
 * else as "space directions" plus "space origin".  Errors: MURAL_EINVAL (empty or bad
 * volume), MURAL_EIO, MURAL_ENOMEM. */
int nrrd_write(const char *path, const volume *v, int gzip, mural_error *e);

#endif
