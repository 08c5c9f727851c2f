/* Wire format of the sub-images strategies exchange, and its checks.
 *
 *   offset 0  "MCPc"            magic
 *          4  u32 op            COMP_DEPTH or COMP_OVER
 *          8  u32 codec         COMP_WIRE_RLE or COMP_WIRE_RAW
 *         12  i32 x, y, w, h    rectangle in the frame (w = h = 0: empty piece, no pixels)
 *         28  pixels            RLE: one core/rle.h stream of the rectangle (RGBA8_DEPTH or
 *                               RGBAF) whose own header must repeat the rectangle;
 *                               RAW, DEPTH: w*h RGBA8 quads then w*h depths (f32);
 *                               RAW, OVER:  w*h pixels of 4 f32
 *                               PREC (OVER at half or u8 wire precision, codec
 *                               COMP_WIRE_PREC | precision): u32 pairs, then per pair
 *                               u32 background, u32 active and the active pixels in
 *                               core/prec.h form; pixels whose encoded bytes are all zero
 *                               (which decode to the clear pixel exactly) are background;
 *                               the pairs cover exactly w*h pixels
 *                               ZLIB (codec bit COMP_WIRE_ZLIB on top of one of the
 *                               above, comp_params.zlib 1..9): the bytes that would follow
 *                               the header without the bit, as one core/zstage.h stream
 *                               (24-byte "MRLZ" header, then zlib); only for non-empty
 *                               pieces, and only when it is smaller than the plain form
 * Every multi-byte field, floats included, is big-endian (doc/conventions.md).  The
 * receiver validates the whole piece before it allocates or writes anything; a compressed
 * piece's header (rectangle, codec) is checked first, its declared inflated size must not
 * pass the most the plain codec can need for that rectangle (so a bomb is refused before
 * allocating), and the inflated bytes are then checked as a plain piece. */
#include "render/compose/compose_int.h"

#include "core/mem.h"
#include "core/prec.h"
#include "core/rle.h"
#include "core/zstage.h"

#include <string.h>

#define PIECE_HEADER 28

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

static int rle_format(int op) { return op == COMP_DEPTH ? RLE_RGBA8_DEPTH : RLE_RGBAF; }

static void put_header(uint8_t *b, int op, int codec, img_rect r)
{
    memcpy(b, "MCPc", 4);
    put32(b + 4, (uint32_t)op);
    put32(b + 8, (uint32_t)codec);
    put32(b + 12, (uint32_t)r.x);
    put32(b + 16, (uint32_t)r.y);
    put32(b + 20, (uint32_t)r.w);
    put32(b + 24, (uint32_t)r.h);
}

static int encode_rle(const image *acc, img_rect r, int op, void **buf, size_t *len)
{
    image sub;
    size_t bound, n;
    int rc = image_crop(acc, r, &sub);
    if (rc) return rc;
    rc = rle_bound(rle_format(op), r.w, r.h, &bound);
    uint8_t *b = rc ? NULL : mem_alloc(PIECE_HEADER + bound);
    if (!rc && !b) rc = MURAL_ENOMEM;
    if (!rc) rc = rle_encode(&sub, rle_format(op), b + PIECE_HEADER, bound, &n, NULL);
    image_fini(&sub);
    if (rc) {
        mem_free(b);
        return rc;
    }
    put_header(b, op, COMP_WIRE_RLE, r);
    *buf = b;
    *len = PIECE_HEADER + n;
    return 0;
}

/* OVER pixels of r at precision prec as active-pixel runs (format above). */
static int encode_prec(const image *acc, img_rect r, int prec, void **buf, size_t *len)
{
    size_t ps = prec_pixel_size(prec), npix = (size_t)r.w * (size_t)r.h;
    /* worst case: a pair per two pixels plus every pixel */
    size_t cap = PIECE_HEADER + 4 + 8 * (npix / 2 + 1) + npix * ps;
    uint8_t *b = mem_alloc(cap), px[16];
    if (!b) return MURAL_ENOMEM;
    static const uint8_t zero[16];
    size_t at = PIECE_HEADER + 4, pair = 0;
    uint32_t npairs = 0, bg = 0, act = 0;
    for (int row = 0; row < r.h; row++) {
        const float *src = acc->rgbaf + 4 * ((size_t)(r.y - acc->y + row) * (size_t)acc->width +
                                             (size_t)(r.x - acc->x));
        for (int x = 0; x < r.w; x++, src += 4) {
            prec_encode(prec, src, 1, px);
            int active = memcmp(px, zero, ps) != 0;
            if (!active && act > 0) {        /* close the pair */
                put32(b + pair, bg);
                put32(b + pair + 4, act);
                npairs++;
                bg = act = 0;
            }
            if (!active) {
                bg++;
                continue;
            }
            if (act == 0) {                   /* open a pair: room for its counts */
                pair = at;
                at += 8;
            }
            memcpy(b + at, px, ps);
            at += ps;
            act++;
        }
    }
    if (act > 0 || bg > 0) {
        if (act == 0) {
            pair = at;
            at += 8;
        }
        put32(b + pair, bg);
        put32(b + pair + 4, act);
        npairs++;
    }
    put_header(b, COMP_OVER, COMP_WIRE_PREC | prec, r);
    put32(b + PIECE_HEADER, npairs);
    *buf = b;
    *len = at;
    return 0;
}

static int decode_prec(const uint8_t *b, size_t len, int prec, img_rect r, int from,
                       image *out, mural_error *e)
{
    size_t ps = prec_pixel_size(prec), npix = (size_t)r.w * (size_t)r.h;
    if (len < PIECE_HEADER + 4)
        return err_set(e, MURAL_ETRUNC, "piece from rank %d: no run count", from);
    uint32_t npairs = get32(b + PIECE_HEADER);
    size_t at = PIECE_HEADER + 4, covered = 0;
    /* validate everything before allocating */
    for (uint32_t i = 0; i < npairs; i++) {
        if (len - at < 8)
            return err_set(e, MURAL_ETRUNC, "piece from rank %d: run %u cut short", from, i);
        size_t bg = get32(b + at), act = get32(b + at + 4);
        at += 8;
        if (bg > npix - covered || act > npix - covered - bg)
            return err_set(e, MURAL_EPROTO, "piece from rank %d: runs cover more than %zu pixels",
                           from, npix);
        covered += bg + act;
        if ((len - at) / ps < act)
            return err_set(e, MURAL_ETRUNC, "piece from rank %d: run %u cut short", from, i);
        at += act * ps;
    }
    if (covered != npix || at != len)
        return err_set(e, MURAL_EPROTO, "piece from rank %d: runs cover %zu of %zu pixels, %zu "
                       "bytes left", from, covered, npix, len - at);
    int rc = image_init(out, r.w, r.h, IMG_RGBAF);
    if (rc) return err_set(e, rc, "piece from rank %d: %s", from, err_str(rc));
    out->x = r.x;
    out->y = r.y;
    at = PIECE_HEADER + 4;
    size_t pos = 0;
    for (uint32_t i = 0; i < npairs; i++) {
        size_t bg = get32(b + at), act = get32(b + at + 4);
        at += 8;
        pos += bg;                            /* image_init cleared them */
        prec_decode(prec, b + at, act, out->rgbaf + 4 * pos);
        pos += act;
        at += act * ps;
    }
    return 0;
}

int comp_piece_encode_prec(const image *acc, img_rect r, int op, int codec, int prec,
                           void **buf, size_t *len)
{
    if (op != COMP_OVER || prec == 0 || prec == PREC_FLOAT)
        return comp_piece_encode(acc, r, op, codec, buf, len);
    *buf = NULL;
    *len = 0;
    if (prec_pixel_size(prec) == 0) return MURAL_EINVAL;
    if (acc->width > 0) r = rect_intersect(r, image_rect(acc));
    else r.w = r.h = 0;
    if (rect_empty(r)) return comp_piece_encode(acc, r, op, codec, buf, len);
    return encode_prec(acc, r, prec, buf, len);
}

int comp_piece_encode(const image *acc, img_rect r, int op, int codec, void **buf, size_t *len)
{
    *buf = NULL;
    *len = 0;
    if (acc->width > 0) r = rect_intersect(r, image_rect(acc));
    else r.w = r.h = 0;
    if (rect_empty(r)) r.x = r.y = r.w = r.h = 0;
    if (codec == COMP_WIRE_RLE && !rect_empty(r)) return encode_rle(acc, r, op, buf, len);
    size_t n = PIECE_HEADER + payload_bytes(op, r.w, r.h);
    uint8_t *b = mem_alloc(n);
    if (!b) return MURAL_ENOMEM;
    put_header(b, op, COMP_WIRE_RAW, r);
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

static int decode_rle(const uint8_t *b, size_t len, int op, img_rect r, int from, image *out,
                      mural_error *e)
{
    mural_error inner = { 0 };
    rle_header h;
    int rc = rle_header_decode(b + PIECE_HEADER, len - PIECE_HEADER, &h, &inner);
    if (rc == 0 && (h.format != rle_format(op) || h.x != r.x || h.y != r.y || h.width != r.w ||
                    h.height != r.h))
        return err_set(e, MURAL_EPROTO, "piece from rank %d: RLE stream does not match its piece",
                       from);
    if (rc == 0) rc = rle_decode(b + PIECE_HEADER, len - PIECE_HEADER, (long)r.w * r.h, out, &inner);
    if (rc) {
        memset(out, 0, sizeof *out);
        if (rc == MURAL_EFORMAT) rc = MURAL_EPROTO;
        return err_set(e, rc, "piece from rank %d: %s", from, err_text(&inner, rc));
    }
    return 0;
}

/* The pixels of a plain piece whose header (codec, prec, r) has been checked. */
static int decode_plain(const uint8_t *b, size_t len, int op, uint32_t codec, int prec,
                        img_rect r, int from, image *out, mural_error *e)
{
    if (codec == COMP_WIRE_RLE) return decode_rle(b, len, op, r, from, out, e);
    if (prec) return decode_prec(b, len, prec, r, from, out, e);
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

/* The most bytes a plain (uncompressed) payload of codec/prec can need for r: what the
 * encoders above produce at worst; 0 if the codec cannot have r. */
static size_t plain_max(int op, uint32_t codec, int prec, img_rect r)
{
    size_t npix = (size_t)r.w * (size_t)r.h, bound;
    if (prec) return 4 + 8 * (npix / 2 + 1) + npix * prec_pixel_size(prec);
    if (codec == COMP_WIRE_RAW) return payload_bytes(op, r.w, r.h);
    return rle_bound(rle_format(op), r.w, r.h, &bound) ? 0 : bound;
}

/* Inflates the zlib payload of piece b[0..len) (rectangle r, already checked) into a new
 * plain piece *plain (header copied, codec bit cleared), refused before allocating if it
 * declares more than the plain codec can need. */
static int inflate_piece(const uint8_t *b, size_t len, uint32_t codec, size_t max, int from,
                         uint8_t **plain, size_t *plain_len, mural_error *e)
{
    mural_error inner = { 0 };
    uint64_t decoded;
    int rc = zstage_header(b + PIECE_HEADER, len - PIECE_HEADER, &decoded, &inner);
    if (rc == 0 && decoded > max)
        return err_set(e, MURAL_EPROTO, "piece from rank %d: compressed pixels declare %llu "
                       "bytes, the rectangle needs at most %zu", from,
                       (unsigned long long)decoded, max);
    uint8_t *p = rc ? NULL : mem_alloc(PIECE_HEADER + (size_t)decoded);
    if (!rc && !p) return err_set(e, MURAL_ENOMEM, "piece from rank %d: out of memory", from);
    size_t n = 0;
    if (!rc) rc = zstage_decode(b + PIECE_HEADER, len - PIECE_HEADER, p + PIECE_HEADER,
                                (size_t)decoded, &n, &inner);
    if (rc) {
        mem_free(p);
        if (rc == MURAL_EFORMAT || rc == MURAL_ERANGE) rc = MURAL_EPROTO;
        return err_set(e, rc, "piece from rank %d: compressed pixels: %s", from,
                       err_text(&inner, rc));
    }
    memcpy(p, b, PIECE_HEADER);
    put32(p + 8, codec);
    *plain = p;
    *plain_len = PIECE_HEADER + n;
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
    uint32_t codec = get32(b + 8), zlib = codec & COMP_WIRE_ZLIB;
    codec &= ~(uint32_t)COMP_WIRE_ZLIB;
    int prec = (codec & ~(uint32_t)0xff) == COMP_WIRE_PREC && op == COMP_OVER &&
                       ((codec & 0xff) == PREC_HALF || (codec & 0xff) == PREC_U8)
                   ? (int)(codec & 0xff)
                   : 0;
    if (codec != COMP_WIRE_RLE && codec != COMP_WIRE_RAW && !prec)
        return err_set(e, MURAL_EPROTO, "piece from rank %d: unknown codec %u", from,
                       get32(b + 8));
    img_rect r = { (int32_t)get32(b + 12), (int32_t)get32(b + 16), (int32_t)get32(b + 20),
                   (int32_t)get32(b + 24) };
    if (r.w == 0 && r.h == 0) {
        if (zlib)
            return err_set(e, MURAL_EPROTO, "piece from rank %d: empty piece marked compressed",
                           from);
        if (len != PIECE_HEADER)
            return err_set(e, MURAL_EPROTO, "piece from rank %d: empty piece with %zu bytes",
                           from, len - PIECE_HEADER);
        return 0;
    }
    if (image_check_size(r.w, r.h) || !comp_rect_inside(r, allowed))
        return err_set(e, MURAL_EPROTO,
                       "piece from rank %d: rectangle %d,%d %dx%d outside the expected %d,%d %dx%d",
                       from, r.x, r.y, r.w, r.h, allowed.x, allowed.y, allowed.w, allowed.h);
    uint8_t *plain = NULL;
    if (zlib) {
        size_t max = plain_max(op, codec, prec, r);
        int rc = inflate_piece(b, len, codec, max, from, &plain, &len, e);
        if (rc) return rc;
        b = plain;
    }
    int rc = decode_plain(b, len, op, codec, prec, r, from, out, e);
    mem_free(plain);
    return rc;
}

int comp_piece_compress(void **buf, size_t *len, int level)
{
    uint8_t *b = *buf;
    if (level < 1 || level > 9 || *len <= PIECE_HEADER || (get32(b + 8) & COMP_WIRE_ZLIB))
        return 0;
    size_t n = *len - PIECE_HEADER, cap = zstage_bound(n);
    if (cap == 0) return 0;                   /* too large for one zlib call: send it plain */
    uint8_t *z = mem_alloc(PIECE_HEADER + cap);
    if (!z) return MURAL_ENOMEM;
    size_t zn;
    int rc = zstage_encode(b + PIECE_HEADER, n, level, z + PIECE_HEADER, cap, &zn, NULL);
    if (rc || zn >= n) {                      /* no gain: the plain piece goes */
        mem_free(z);
        return rc;
    }
    memcpy(z, b, PIECE_HEADER);
    put32(z + 8, get32(b + 8) | COMP_WIRE_ZLIB);
    mem_free(b);
    *buf = z;
    *len = PIECE_HEADER + zn;
    return 0;
}

int comp_send_piece(comm *c, int dest, int tag, const image *acc, img_rect r,
                    const comp_params *p)
{
    void *buf;
    size_t len;
    int rc = comp_piece_encode_prec(acc, r, p->op, p->wire, p->precision, &buf, &len);
    if (!rc) rc = comp_piece_compress(&buf, &len, p->zlib);
    if (rc) {
        mem_free(buf);
        return rc;
    }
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
    if (rc) {
        if (from) *from = rc == MURAL_EPEER ? who : -1;
        return err_set(e, rc, "rank %d: receiving from %d: %s", comm_rank(c), who, err_str(rc));
    }
    rc = comp_piece_decode(buf, len, op, allowed, who, out, e);
    mem_free(buf);
    if (from) *from = who;
    return rc;
}
