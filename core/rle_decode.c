/* Active-pixel RLE decoding into images: a whole new image, or over a region of an existing
 * one (a tile put in its place in a full frame).
 *
 * Both walk the stream twice through the checked iterator of rle.c: once to validate it
 * (so nothing is allocated or written for a bad stream), once to copy.  The second pass
 * splits runs at row ends, because the destination's row stride may differ from the
 * stream's width. */
#include "core/rle.h"
#include "core/mem.h"

#include <string.h>

int rle_validate(const void *buf, size_t len, mural_error *e)
{
    rle_iter it;
    rle_run run;
    int rc = rle_iter_init(&it, buf, len, e);
    while (rc == 0 && (rc = rle_iter_next(&it, &run, e)) == 1) rc = 0;
    return rc;
}

static uint32_t get_be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

static void get_floats(float *dst, const uint8_t *src, size_t count)
{
    for (size_t k = 0; k < count; k++) {
        uint32_t u = get_be32(src + 4 * k);
        memcpy(dst + k, &u, 4);
    }
}

/* Where stream pixel `pos` lands in dst, and how much of its row is left. */
typedef struct target {
    image *dst;
    int    w;                /* stream width */
    int    ox, oy;           /* stream origin inside dst (pixels) */
} target;

static size_t dst_index(const target *t, long pos, long *row_left)
{
    long row = pos / t->w, col = pos % t->w;
    *row_left = t->w - col;
    return (size_t)(t->oy + row) * (size_t)t->dst->width + (size_t)(t->ox + col);
}

static void put_clear(const target *t, int format, long pos, long count)
{
    while (count > 0) {
        long left;
        size_t di = dst_index(t, pos, &left);
        size_t m = (size_t)(count < left ? count : left);
        if (format == RLE_RGBAF) {
            memset(t->dst->rgbaf + 4 * di, 0, 16 * m);
        } else {
            memset(t->dst->rgba8 + 4 * di, 0, 4 * m);
            if (format == RLE_RGBA8_DEPTH)
                for (size_t k = 0; k < m; k++) t->dst->depth[di + k] = 1.0f;
        }
        pos += (long)m;
        count -= (long)m;
    }
}

static void put_active(const target *t, int format, long pos, const rle_run *run)
{
    long count = run->active, done = 0;
    while (done < count) {
        long left;
        size_t di = dst_index(t, pos + done, &left);
        size_t m = (size_t)(count - done < left ? count - done : left);
        if (format == RLE_RGBAF) {
            get_floats(t->dst->rgbaf + 4 * di, run->pixels + 16 * (size_t)done, 4 * m);
        } else {
            memcpy(t->dst->rgba8 + 4 * di, run->pixels + 4 * (size_t)done, 4 * m);
            if (format == RLE_RGBA8_DEPTH)
                get_floats(t->dst->depth + di, run->pixels + 4 * (size_t)count + 4 * (size_t)done, m);
        }
        done += (long)m;
    }
}

/* Second pass over an already validated stream. */
static int copy_runs(const target *t, const void *buf, size_t len, int write_bg, mural_error *e)
{
    rle_iter it;
    rle_run run;
    int rc = rle_iter_init(&it, buf, len, e);
    if (rc) return rc;
    while ((rc = rle_iter_next(&it, &run, e)) == 1) {
        if (write_bg && run.background) put_clear(t, it.hdr.format, run.start, run.background);
        if (run.active) put_active(t, it.hdr.format, run.start + run.background, &run);
    }
    return rc;
}

int rle_decode(const void *buf, size_t len, long max_pixels, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    rle_header h;
    int rc = rle_validate(buf, len, e);
    if (rc) return rc;
    rle_header_decode(buf, len, &h, NULL);
    if (max_pixels <= 0 || max_pixels > IMAGE_MAX_PIXELS) max_pixels = IMAGE_MAX_PIXELS;
    if ((long)h.width * h.height > max_pixels)
        return err_set(e, MURAL_ERANGE, "rle: %dx%d image exceeds the limit of %ld pixels",
                       h.width, h.height, max_pixels);
    rc = image_init(out, h.width, h.height, rle_format_planes(h.format));
    if (rc) return err_set(e, rc, "rle: cannot allocate a %dx%d image", h.width, h.height);
    out->x = h.x;
    out->y = h.y;
    target t = { out, h.width, 0, 0 };
    rc = copy_runs(&t, buf, len, 0, e);     /* image_init cleared it already */
    if (NEVER(rc)) image_fini(out);
    return rc;
}

int rle_decode_into(image *dst, const void *buf, size_t len, unsigned flags, mural_error *e)
{
    if (flags & ~RLE_KEEP_BACKGROUND) return err_set(e, MURAL_EINVAL, "rle: unknown flags %#x", flags);
    rle_header h;
    int rc = rle_validate(buf, len, e);
    if (rc) return rc;
    rle_header_decode(buf, len, &h, NULL);
    unsigned need = rle_format_planes(h.format);
    if ((dst->planes & need) != need || ((need & IMG_RGBA8) && !dst->rgba8) ||
        ((need & IMG_DEPTH) && !dst->depth) || ((need & IMG_RGBAF) && !dst->rgbaf))
        return err_set(e, MURAL_EINVAL, "rle: destination lacks the planes of format %d", h.format);
    /* containment in long arithmetic: every term is within int range, sums fit a long */
    long sx0 = h.x, sy0 = h.y, sx1 = sx0 + h.width, sy1 = sy0 + h.height;
    long dx0 = dst->x, dy0 = dst->y, dx1 = dx0 + dst->width, dy1 = dy0 + dst->height;
    if (sx0 < dx0 || sy0 < dy0 || sx1 > dx1 || sy1 > dy1)
        return err_set(e, MURAL_ERANGE,
                       "rle: tile %dx%d at %d,%d lies outside the %dx%d destination at %d,%d",
                       h.width, h.height, h.x, h.y, dst->width, dst->height, dst->x, dst->y);
    target t = { dst, h.width, (int)(sx0 - dx0), (int)(sy0 - dy0) };
    return copy_runs(&t, buf, len, !(flags & RLE_KEEP_BACKGROUND), e);
}
