/* Sample types as files store them, and their conversion to the types a volume holds.
 *
 * Volume files (NRRD, VTK) store 8 sample types; the ray caster samples three (core/volume.h:
 * uint8, uint16, float).  uint8, uint16 and float are kept as they are; int8, int16, uint32,
 * int32 and double are converted to float once, while loading: every int8/int16 value and
 * every 32-bit integer up to 2^24 in magnitude is exact in float, larger 32-bit integers
 * round to the nearest float (24 significant bits), doubles round to nearest (beyond
 * FLT_MAX to +-inf; NaN stays NaN).  The values themselves never change scale, so
 * transfer-function values are the file's raw sample values whatever the type
 * (doc/volume-format.md, "Sample types"). */
#ifndef MURAL_CORE_SAMPLE_H
#define MURAL_CORE_SAMPLE_H

#include <stddef.h>

#include "core/volume.h"

typedef enum sample_type {
    SMP_NONE = 0,
    SMP_U8, SMP_I8, SMP_U16, SMP_I16, SMP_U32, SMP_I32, SMP_F32, SMP_F64,
    SMP_COUNT
} sample_type;

size_t      sample_size(sample_type t);        /* bytes per stored sample; 0 if unknown */
vol_type    sample_vol_type(sample_type t);    /* the type a loaded volume holds */
const char *sample_name(sample_type t);        /* "uint8", "int16", ..., "double" */

/* Converts n samples of type t stored packed at buf (byte order: big_endian != 0 means
 * big-endian) into n samples of sample_vol_type(t) in host order, in place.  buf must hold
 * n * max(sample_size(t), volume_type_size(sample_vol_type(t))) bytes; the result is packed
 * at buf. */
void sample_convert(void *buf, size_t n, sample_type t, int big_endian);

#endif
