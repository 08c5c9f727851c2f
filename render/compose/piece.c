/* Wire format of the sub-images strategies exchange, and its checks.
 *
 *   offset 0  "MCPc"            magic
 *          4  u32 op            COMP_DEPTH or COMP_OVER
 *          8  i32 x, y, w, h    rectangle in the frame (w = h = 0: empty piece)
 *         24  pixels            DEPTH: w*h RGBA8 quads then w*h depths (f32);
 *                               OVER:  w*h pixels of 4 f32
 * Every multi-byte field, floats included, is big-endian (doc/conventions.md).  Raw planes
 * of the bounding rectangle for now; the active-pixel RLE of core/rle.h can replace the
 * pixel block without changing any strategy. */
#include "render/compose/compose_int.h"

#include "core/mem.h"

#include <string.h>

#define PIECE_HEADER 24

static void put32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

static void putf(uint8_t *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, 4);
    put32(p, v);
}

static float getf(const uint8_t *p)
{
    uint32_t v = get32(p);
    float f;
    memcpy(&f, &v, 4);
    return f;
}

static size_t payload_bytes(int op, long w, long h)
{
    return (size_t)w * (size_t)h * (op == COMP_DEPTH ? 8u : 16u);
}

int comp_piece_encode(const image *acc, img_rect r, int op, void **buf, size_t *len)
{
    *buf = NULL;
    *len = 0;
    if (acc->width > 0) r = rect_intersect(r, image_rect(acc));
    else r.w = r.h = 0;
    if (rect_empty(r)) r.x = r.y = r.w = r.h = 0;
    size_t n = PIECE_HEADER + payload_bytes(op, r.w, r.h);
    uint8_t *b = mem_alloc(n);
    if (!b) return MURAL_ENOMEM;
    memcpy(b, "MCPc", 4);
    put32(b + 4, (uint32_t)op);
    put32(b + 8, (uint32_t)r.x);
    put32(b + 12, (uint32_t)r.y);
    put32(b + 16, (uint32_t)r.w);
    put32(b + 20, (uint32_t)r.h);
    uint8_t *p = b + PIECE_HEADER;
    size_t npix = (size_t)r.w * (size_t)r.h;
    for (int row = 0; row < r.h; row++) {
        size_t src = (size_t)(r.y - acc->y + row) * (size_t)acc->width + (size_t)(r.x - acc->x);
        size_t dst = (size_t)row * (size_t)r.w;
        if (op == COMP_DEPTH) {
            memcpy(p + 4 * dst, acc->rgba8 + 4 * src, 4 * (size_t)r.w);
            for (int x = 0; x < r.w; x++) putf(p + 4 * npix + 4 * (dst + x), acc->depth[src + x]);
        } else {
            for (size_t k = 0; k < 4 * (size_t)r.w; k++)
                putf(p + 4 * (4 * dst + k), acc->rgbaf[4 * src + k]);
        }
    }
    *buf = b;
    *len = n;
    return 0;
}

int comp_piece_decode(const void *buf, size_t len, int op, img_rect allowed, int from,
                      image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    const uint8_t *b = buf;
    if (len < PIECE_HEADER)
        return err_set(e, MURAL_ETRUNC, "piece from rank %d: %zu bytes, header needs %d", from,
                       len, PIECE_HEADER);
    if (memcmp(b, "MCPc", 4) != 0)
        return err_set(e, MURAL_EPROTO, "piece from rank %d: bad magic", from);
    if ((int)get32(b + 4) != op)
        return err_set(e, MURAL_EPROTO, "piece from rank %d: operator %u, expected %d", from,
                       get32(b + 4), op);
    img_rect r = { (int32_t)get32(b + 8), (int32_t)get32(b + 12), (int32_t)get32(b + 16),
                   (int32_t)get32(b + 20) };
    if (r.w == 0 && r.h == 0) {
        if (len != PIECE_HEADER)
            return err_set(e, MURAL_EPROTO, "piece from rank %d: empty piece with %zu bytes",
                           from, len - PIECE_HEADER);
        return 0;
    }
    if (image_check_size(r.w, r.h) || !comp_rect_inside(r, allowed))
        return err_set(e, MURAL_EPROTO,
                       "piece from rank %d: rectangle %d,%d %dx%d outside the expected %d,%d %dx%d",
                       from, r.x, r.y, r.w, r.h, allowed.x, allowed.y, allowed.w, allowed.h);
    size_t want = PIECE_HEADER + payload_bytes(op, r.w, r.h);
    if (len < want)
        return err_set(e, MURAL_ETRUNC, "piece from rank %d: %zu bytes, expected %zu", from,
                       len, want);
    if (len > want)
        return err_set(e, MURAL_EPROTO, "piece from rank %d: %zu bytes, expected %zu", from,
                       len, want);
    int rc = image_init(out, r.w, r.h, comp_planes(op));
    if (rc) return err_set(e, rc, "piece from rank %d: %s", from, err_str(rc));
    out->x = r.x;
    out->y = r.y;
    const uint8_t *p = b + PIECE_HEADER;
    size_t npix = (size_t)r.w * (size_t)r.h;
    if (op == COMP_DEPTH) {
        memcpy(out->rgba8, p, 4 * npix);
        for (size_t i = 0; i < npix; i++) out->depth[i] = getf(p + 4 * npix + 4 * i);
    } else {
        for (size_t i = 0; i < 4 * npix; i++) out->rgbaf[i] = getf(p + 4 * i);
    }
    return 0;
}

int comp_send_piece(comm *c, int dest, int tag, const image *acc, img_rect r, int op)
{
    void *buf;
    size_t len;
    int rc = comp_piece_encode(acc, r, op, &buf, &len);
    if (rc) return rc;
    rc = comm_send(c, dest, tag, buf, len);
    mem_free(buf);
    return rc;
}

int comp_recv_piece(comm *c, int src, int tag, int op, img_rect allowed, image *out,
                    int *from, mural_error *e)
{
    memset(out, 0, sizeof *out);
    void *buf;
    size_t len;
    int who = src;
    int rc = comm_recv(c, src, tag, &buf, &len, &who);
    if (rc) return err_set(e, rc, "rank %d: receiving from %d: %s", comm_rank(c), src,
                           err_str(rc));
    rc = comp_piece_decode(buf, len, op, allowed, who, out, e);
    mem_free(buf);
    if (from) *from = who;
    return rc;
}
