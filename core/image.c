/* Image buffers.  Plain loops; blit and crop work row by row with memcpy. */
#include "core/image.h"
#include "core/err.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

int image_check_size(long w, long h)
{
    if (w < 1 || h < 1 || w > IMAGE_MAX_DIM || h > IMAGE_MAX_DIM) return MURAL_ERANGE;
    if (w * h > IMAGE_MAX_PIXELS) return MURAL_ERANGE;
    return 0;
}

size_t image_pixel_bytes(unsigned planes)
{
    return (planes & IMG_RGBA8 ? 4u : 0u) + (planes & IMG_RGBAF ? 16u : 0u) +
           (planes & IMG_DEPTH ? 4u : 0u);
}

int image_init(image *im, int w, int h, unsigned planes)
{
    memset(im, 0, sizeof *im);
    int rc = image_check_size(w, h);
    if (rc) return rc;
    if (!(planes & (IMG_RGBA8 | IMG_RGBAF | IMG_DEPTH))) return MURAL_EINVAL;
    size_t n = (size_t)w * (size_t)h;
    im->width = w;
    im->height = h;
    im->planes = planes & (IMG_RGBA8 | IMG_RGBAF | IMG_DEPTH);
    if (planes & IMG_RGBA8) im->rgba8 = mem_alloc(n * 4);
    if (planes & IMG_RGBAF) im->rgbaf = mem_alloc_array(n * 4, sizeof(float));
    if (planes & IMG_DEPTH) im->depth = mem_alloc_array(n, sizeof(float));
    if (((planes & IMG_RGBA8) && !im->rgba8) || ((planes & IMG_RGBAF) && !im->rgbaf) ||
        ((planes & IMG_DEPTH) && !im->depth)) {
        image_fini(im);
        return MURAL_ENOMEM;
    }
    image_clear(im);
    return 0;
}

void image_fini(image *im)
{
    if (!im) return;
    mem_free(im->rgba8);
    mem_free(im->rgbaf);
    mem_free(im->depth);
    memset(im, 0, sizeof *im);
}

void image_clear(image *im)
{
    size_t n = (size_t)im->width * (size_t)im->height;
    if (im->rgba8) memset(im->rgba8, 0, n * 4);
    if (im->rgbaf) memset(im->rgbaf, 0, n * 4 * sizeof(float));   /* IEEE 0.0f is all zero */
    if (im->depth)
        for (size_t i = 0; i < n; i++) im->depth[i] = 1.0f;
}

img_rect image_rect(const image *im)
{
    img_rect r = { im->x, im->y, im->width, im->height };
    return r;
}

int rect_empty(img_rect r) { return r.w <= 0 || r.h <= 0; }

img_rect rect_intersect(img_rect a, img_rect b)
{
    img_rect r;
    int x1 = a.x + a.w < b.x + b.w ? a.x + a.w : b.x + b.w;
    int y1 = a.y + a.h < b.y + b.h ? a.y + a.h : b.y + b.h;
    r.x = a.x > b.x ? a.x : b.x;
    r.y = a.y > b.y ? a.y : b.y;
    r.w = x1 - r.x;
    r.h = y1 - r.y;
    if (r.w <= 0 || r.h <= 0) r.w = r.h = 0;
    return r;
}

long image_blit(image *dst, const image *src)
{
    img_rect r = rect_intersect(image_rect(dst), image_rect(src));
    if (rect_empty(r)) return 0;
    unsigned planes = dst->planes & src->planes;
    for (int row = 0; row < r.h; row++) {
        size_t so = (size_t)(r.y - src->y + row) * (size_t)src->width + (size_t)(r.x - src->x);
        size_t d_o = (size_t)(r.y - dst->y + row) * (size_t)dst->width + (size_t)(r.x - dst->x);
        if (planes & IMG_RGBA8) memcpy(dst->rgba8 + d_o * 4, src->rgba8 + so * 4, (size_t)r.w * 4);
        if (planes & IMG_RGBAF)
            memcpy(dst->rgbaf + d_o * 4, src->rgbaf + so * 4, (size_t)r.w * 4 * sizeof(float));
        if (planes & IMG_DEPTH)
            memcpy(dst->depth + d_o, src->depth + so, (size_t)r.w * sizeof(float));
    }
    return (long)r.w * r.h;
}

int image_crop(const image *src, img_rect r, image *out)
{
    r = rect_intersect(r, image_rect(src));
    if (rect_empty(r)) { memset(out, 0, sizeof *out); return MURAL_ERANGE; }
    int rc = image_init(out, r.w, r.h, src->planes);
    if (rc) return rc;
    out->x = r.x;
    out->y = r.y;
    image_blit(out, src);
    return 0;
}

static int pixel_active(const image *im, size_t i)
{
    if (im->rgba8 && (im->rgba8[4 * i] | im->rgba8[4 * i + 1] | im->rgba8[4 * i + 2] |
                      im->rgba8[4 * i + 3]))
        return 1;
    if (im->rgbaf && (im->rgbaf[4 * i] != 0.0f || im->rgbaf[4 * i + 1] != 0.0f ||
                      im->rgbaf[4 * i + 2] != 0.0f || im->rgbaf[4 * i + 3] != 0.0f))
        return 1;
    if (im->depth && im->depth[i] != 1.0f) return 1;
    return 0;
}

img_rect image_active_rect(const image *im)
{
    int x0 = im->width, y0 = im->height, x1 = -1, y1 = -1;
    for (int y = 0; y < im->height; y++)
        for (int x = 0; x < im->width; x++)
            if (pixel_active(im, (size_t)y * (size_t)im->width + (size_t)x)) {
                if (x < x0) x0 = x;
                if (x > x1) x1 = x;
                if (y < y0) y0 = y;
                if (y > y1) y1 = y;
            }
    img_rect r = { 0, 0, 0, 0 };
    if (x1 < 0) return r;
    r.x = im->x + x0; r.y = im->y + y0; r.w = x1 - x0 + 1; r.h = y1 - y0 + 1;
    return r;
}

static uint8_t to_u8(float v)
{
    if (!(v > 0.0f)) return 0;      /* also NaN */
    if (v >= 1.0f) return 255;
    return (uint8_t)lrintf(v * 255.0f);
}

int image_rgbaf_to_rgba8(const image *src, const float bg[4], image *dst)
{
    if (!src->rgbaf || !dst->rgba8 || src->width != dst->width || src->height != dst->height)
        return MURAL_EINVAL;
    size_t n = (size_t)src->width * (size_t)src->height;
    for (size_t i = 0; i < n; i++) {
        const float *p = src->rgbaf + 4 * i;
        float a = p[3], t = 1.0f - a;
        /* premultiplied over a straight background, then un-premultiply by the result alpha */
        float oa = a + bg[3] * t;
        float c[3];
        for (int k = 0; k < 3; k++) {
            float pre = p[k] + bg[k] * bg[3] * t;
            c[k] = oa > 0.0f ? pre / oa : 0.0f;
        }
        dst->rgba8[4 * i] = to_u8(c[0]);
        dst->rgba8[4 * i + 1] = to_u8(c[1]);
        dst->rgba8[4 * i + 2] = to_u8(c[2]);
        dst->rgba8[4 * i + 3] = to_u8(oa);
    }
    return 0;
}

static void flatten_px(uint8_t *p, const float bg[4])
{
    float a = p[3] / 255.0f, t = 1.0f - a;
    float oa = a + bg[3] * t;
    for (int k = 0; k < 3; k++) {
        float pre = (p[k] / 255.0f) * a + bg[k] * bg[3] * t;
        p[k] = to_u8(oa > 0.0f ? pre / oa : 0.0f);
    }
    p[3] = to_u8(oa);
}

/* Opaque and empty pixels (most of a rendered frame) take precomputed results: every entry
 * is flatten_px itself applied to that pixel, so the output is the same bit for bit. */
void image_flatten(image *im, const float bg[4])
{
    if (!im->rgba8) return;
    uint8_t opaque[3][256], op_alpha = 0, empty[4] = { 0, 0, 0, 0 };
    for (int v = 0; v < 256; v++) {
        uint8_t px[4] = { (uint8_t)v, (uint8_t)v, (uint8_t)v, 255 };
        flatten_px(px, bg);
        for (int k = 0; k < 3; k++) opaque[k][v] = px[k];
        op_alpha = px[3];
    }
    flatten_px(empty, bg);
    size_t n = (size_t)im->width * (size_t)im->height;
    for (size_t i = 0; i < n; i++) {
        uint8_t *p = im->rgba8 + 4 * i;
        if (p[3] == 255) {
            p[0] = opaque[0][p[0]];
            p[1] = opaque[1][p[1]];
            p[2] = opaque[2][p[2]];
            p[3] = op_alpha;
        } else if (p[3] == 0 && !(p[0] | p[1] | p[2])) {
            memcpy(p, empty, 4);
        } else {
            flatten_px(p, bg);
        }
    }
}
