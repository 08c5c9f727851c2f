/* Wire precision of premultiplied RGBA float pixels (the IMG_RGBAF plane of core/image.h):
 * a speed/accuracy knob for sort-last compositing (`--precision float|half|u8`).
 *
 * PREC_FLOAT sends the four floats as they are (16 bytes a pixel), PREC_HALF as IEEE 754
 * binary16 (8 bytes, round to nearest even), PREC_U8 as round(clamp(v,0,1)*255) (4 bytes,
 * still premultiplied).  Every multi-byte value on the wire is big-endian.  The clear pixel
 * (all +0.0f) encodes to all-zero bytes and decodes back to exactly +0.0f in every precision,
 * so the active-pixel RLE still sees background after a round trip.  Error bounds and
 * measured throughput are in doc/precision.md.
 *
 * The binary16 conversion is written here (no hardware or compiler half type): float -> half
 * rounds to nearest, ties to even, makes subnormals, overflows to infinity, keeps the sign of
 * zero and keeps NaN a NaN (its top payload bits too, so every half survives half -> float ->
 * half bit for bit); half -> float is exact.
 *
 * All functions are reentrant and thread-safe on distinct buffers. */
#ifndef MURAL_CORE_PREC_H
#define MURAL_CORE_PREC_H

#include <stddef.h>
#include <stdint.h>

enum { PREC_FLOAT = 1, PREC_HALF = 2, PREC_U8 = 3 };

/* Bytes one RGBA pixel takes on the wire in precision prec: 16, 8 or 4; 0 for an unknown
 * prec. */
size_t prec_pixel_size(int prec);

/* The PREC_* value named by name ("float", "half" or "u8", exact case), or MURAL_EINVAL
 * (negative) for NULL or any other string. */
int prec_parse(const char *name);

/* Static name of prec ("float", "half", "u8"), "unknown" for any other value; never NULL. */
const char *prec_name(int prec);

/* Encodes npixels RGBA float pixels (4 * npixels floats at rgba, premultiplied) into
 * npixels * prec_pixel_size(prec) bytes at out (caller-owned, any alignment, must not overlap
 * rgba).  PREC_U8 maps NaN to 0.  Returns 0, or MURAL_EINVAL for an unknown prec (out
 * untouched).  npixels may be 0. */
int prec_encode(int prec, const float *rgba, size_t npixels, uint8_t *out);

/* Decodes npixels pixels of precision prec from in (npixels * prec_pixel_size(prec) bytes)
 * into 4 * npixels floats at rgba (must not overlap in).  Every byte pattern decodes to some
 * value (half may give Inf/NaN; u8 gives k/255).  Returns 0, or MURAL_EINVAL for an unknown
 * prec (rgba untouched). */
int prec_decode(int prec, const uint8_t *in, size_t npixels, float *rgba);

/* One IEEE 754 binary16 conversion, as described above. */
uint16_t prec_float_to_half(float f);
float    prec_half_to_float(uint16_t h);

#endif
