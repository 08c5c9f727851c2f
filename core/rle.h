/* Run-length codecs for image streaming: the active-pixel RLE (IceT style) and a classic
 * byte-oriented RLE (PackBits-like) kept for comparison.  The zlib stage that may wrap either
 * lives in core/zstage.h.  Stream layout, worst-case formulas and measured figures are in
 * doc/rle.md.
 *
 * Active-pixel RLE.  An image is walked in row-major order (row 0 first, x fastest) as one
 * sequence of width*height pixels, cut into pairs (background count, active count); the
 * active pixels of a pair follow it raw.  Background is the clear pixel of core/image.h
 * compared bit for bit (colour all-zero bits, depth bits of 1.0f), so decoding restores every
 * pixel exactly.  A stream starts with a 32-byte header (RLE_HEADER_SIZE) in network byte
 * order naming the format, the size and the frame offset of the (sub-)image, and the payload
 * length; every multi-byte field, pixel floats included, is big-endian.
 *
 * Formats: RLE_RGBA8 (4 bytes a pixel), RLE_RGBA8_DEPTH (RGBA8 plane + depth plane, 8 bytes),
 * RLE_RGBAF (premultiplied RGBA float, 16 bytes).  Within one active run of n pixels the
 * payload holds, for RGBA8_DEPTH, first the n RGBA quads and then the n depths; for RGBAF the
 * n pixels of 4 floats each.
 *
 * All functions are reentrant and thread-safe on distinct buffers. */
#ifndef MURAL_CORE_RLE_H
#define MURAL_CORE_RLE_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/image.h"

enum { RLE_RGBA8 = 1, RLE_RGBA8_DEPTH = 2, RLE_RGBAF = 3 };

#define RLE_HEADER_SIZE 32
#define RLE_VERSION     1
#define RLE_MAGIC       "MRLE"

/* Flags for rle_decode_into. */
#define RLE_KEEP_BACKGROUND 1u   /* leave destination pixels under background runs untouched */

/* A parsed stream header. */
typedef struct rle_header {
    int      format;          /* RLE_RGBA8 ... */
    int      width, height;   /* 1..IMAGE_MAX_DIM, product <= IMAGE_MAX_PIXELS */
    int      x, y;            /* frame offset of pixel (0,0) */
    uint64_t payload;         /* bytes after the header */
} rle_header;

/* One run pair as the iterator returns it.  `pixels` points into the stream: `active`
 * pixels in the layout above (big-endian floats; read them with rle_get_f32). */
typedef struct rle_run {
    long           background;    /* clear pixels first */
    long           active;        /* then this many stored pixels (0 only in a final pair) */
    long           start;         /* pixel index of the run's first background pixel */
    const uint8_t *pixels;        /* NULL when active == 0 */
} rle_run;

/* Walks the runs of one stream without decoding it.  Caller-allocated; no finaliser needed.
 * Fields are private. */
typedef struct rle_iter {
    rle_header     hdr;
    const uint8_t *base, *p, *end;
    long           pos, total;    /* pixels covered so far / width*height */
    size_t         psize;         /* stored bytes per pixel */
} rle_iter;

/* Bytes one stored pixel takes in `format` (4, 8 or 16), 0 for an unknown format. */
size_t rle_pixel_size(int format);

/* The image planes `format` encodes (IMG_RGBA8, IMG_RGBA8|IMG_DEPTH, IMG_RGBAF), 0 if unknown. */
unsigned rle_format_planes(int format);

/* Worst-case stream size for a w x h image:
 *   RLE_HEADER_SIZE + 8 * (floor(w*h/2) + 1) + w*h * rle_pixel_size(format).
 * Stores it in *out.  Errors: MURAL_EINVAL (unknown format), MURAL_ERANGE (bad size). */
int rle_bound(int format, long w, long h, size_t *out);

/* Encodes image `im` (which must have the planes of `format`) into buf[0..cap).  The header
 * takes im's width, height, x and y.  *out_len (OUT) receives the stream length.  A cap of
 * at least rle_bound() never fails for lack of room.  Errors: MURAL_EINVAL (unknown format,
 * missing plane), MURAL_ERANGE (bad size, x + width or y + height overflowing an int, or cap
 * too small: nothing useful is in buf). */
int rle_encode(const image *im, int format, void *buf, size_t cap, size_t *out_len,
               mural_error *e);

/* Parses and checks the header at buf[0..len): magic, version, format, reserved bits, sizes,
 * offsets (x + width must fit an int), and that the payload is plausible for the size and
 * present in full.  Errors: MURAL_ETRUNC (len shorter than header or header + payload),
 * MURAL_EFORMAT (anything else, including trailing bytes after the payload); e->msg names
 * the byte offset. */
int rle_header_decode(const void *buf, size_t len, rle_header *h, mural_error *e);

/* Starts walking the stream buf[0..len) (checks the header as rle_header_decode).  The
 * stream must outlive the iterator. */
int rle_iter_init(rle_iter *it, const void *buf, size_t len, mural_error *e);

/* Next run pair into *run (OUT).  Returns 1 for a run, 0 when the stream ended cleanly (all
 * pixels covered, payload consumed), or MURAL_EFORMAT / MURAL_ETRUNC with the byte offset in
 * e: a count past the declared image size, active bytes past the payload, a pair without
 * background other than the first, a pair without active pixels other than the last, bytes
 * left after the last pixel.  (These rules are what make the worst-case bound hold for every
 * valid stream.)  After an error further calls keep failing with MURAL_EINVAL.
 * A compositor walks a stream with rle_iter_init + rle_iter_next, no decoding needed. */
int rle_iter_next(rle_iter *it, rle_run *run, mural_error *e);

/* Checks the whole stream (header and every run) without writing anything. */
int rle_validate(const void *buf, size_t len, mural_error *e);

/* Decodes buf[0..len) into a new image *out (OUT; caller frees with image_fini) with the
 * planes of the stream's format and its offset.  Streams declaring more than max_pixels
 * pixels are refused before anything is allocated (max_pixels <= 0 means
 * IMAGE_MAX_PIXELS).  The stream is validated in full before allocation.  Errors:
 * MURAL_EFORMAT, MURAL_ETRUNC (byte offset in e), MURAL_ERANGE (too big), MURAL_ENOMEM.
 * On failure *out is zeroed. */
int rle_decode(const void *buf, size_t len, long max_pixels, image *out, mural_error *e);

/* Decodes the stream over its place in an existing image: the stream's rectangle (x, y,
 * width, height in frame coordinates) must lie inside dst's rectangle and dst must have the
 * stream's planes; other planes of dst are left alone.  Background pixels are written as
 * the clear pixel unless flags has RLE_KEEP_BACKGROUND.  The stream is validated first, so
 * on any error dst is unchanged.  Errors: as rle_decode, and MURAL_ERANGE (rectangle
 * outside dst), MURAL_EINVAL (dst lacks a plane, unknown flag). */
int rle_decode_into(image *dst, const void *buf, size_t len, unsigned flags, mural_error *e);

/* Reads the big-endian float at p (a depth or colour component of a stored pixel). */
float rle_get_f32(const uint8_t *p);

/* Classic byte RLE (PackBits-like), no header: a control byte c < 128 is followed by c+1
 * literal bytes; c > 128 means the next byte repeated 257-c times (2..128); c == 128 is
 * invalid.  Worst case: n + ceil(n/128) bytes (rle_bytes_bound). */
size_t rle_bytes_bound(size_t n);

/* Encodes src[0..n) into dst[0..cap); *out_len (OUT) gets the length.  Errors: MURAL_ERANGE
 * if cap is too small (cap >= rle_bytes_bound(n) never fails). */
int rle_bytes_encode(const void *src, size_t n, void *dst, size_t cap, size_t *out_len);

/* Decodes src[0..n) into dst[0..cap); *out_len (OUT) gets the decoded length.  Errors:
 * MURAL_ETRUNC (a literal or repeat cut short), MURAL_EFORMAT (control byte 128),
 * MURAL_ERANGE (output would pass cap); the byte offset is in e. */
int rle_bytes_decode(const void *src, size_t n, void *dst, size_t cap, size_t *out_len,
                     mural_error *e);

#endif
