/* Packing and unpacking of run messages.  Images travel as active-pixel RLE streams
 * (core/rle.h), optionally behind the zlib stage (core/zstage.h); a flags byte says which. */
#include "render/run/proto.h"
#include "core/mem.h"
#include "core/rle.h"
#include "core/zstage.h"

#include <string.h>

#define IMG_FLAG_ZLIB 1u

int proto_begin(wire_buf *b, int type)
{
    wire_buf_reset(b);
    return wire_put_u8(b, (uint8_t)type);
}

int proto_send(comm *c, int dest, const wire_buf *b)
{
    if (b->err) return b->err;
    return comm_send(c, dest, RUN_TAG, b->data, b->len);
}

int proto_send_type(comm *c, int dest, int type)
{
    uint8_t t = (uint8_t)type;
    return comm_send(c, dest, RUN_TAG, &t, 1);
}

void proto_send_error(comm *c, int dest, int code, const mural_error *e)
{
    wire_buf b;
    wire_buf_init(&b);
    proto_begin(&b, M_ERROR);
    wire_put_i32(&b, code);
    wire_put_str(&b, err_text(e, code));
    proto_send(c, dest, &b);
    wire_buf_fini(&b);
}

int proto_open(const void *buf, size_t len, wire_reader *r, int *type)
{
    wire_reader_init(r, buf, len);
    uint8_t t;
    if (wire_get_u8(r, &t, NULL)) return MURAL_EPROTO;
    *type = t;
    return 0;
}

int proto_put_times(wire_buf *b, const double *t, int n)
{
    if (n < 0 || n > PROTO_TIMES_MAX) return MURAL_EINVAL;
    int rc = wire_put_u8(b, (uint8_t)n);
    for (int i = 0; i < n && !rc; i++) rc = wire_put_double(b, t[i]);
    return rc;
}

int proto_get_times(wire_reader *r, double *t, int max)
{
    for (int i = 0; i < max; i++) t[i] = 0;
    uint8_t n;
    if (wire_get_u8(r, &n, NULL) || n > PROTO_TIMES_MAX) return 0;
    double tmp[PROTO_TIMES_MAX];
    for (int i = 0; i < n; i++)
        if (wire_get_double(r, &tmp[i], NULL) || !(tmp[i] >= 0 && tmp[i] < 1e12)) return 0;
    for (int i = 0; i < n && i < max; i++) t[i] = tmp[i];
    return n < max ? n : max;
}

static void put_name(wire_buf *b, const char *s) { wire_put_str(b, s); }

static int get_name(wire_reader *r, char *dst, size_t cap, mural_error *e)
{
    return wire_get_str(r, dst, cap, e);
}

int proto_pack_setup(wire_buf *b, const run_params *p, const run_source *s)
{
    proto_begin(b, M_SETUP);
    wire_put_i32(b, p->mode);
    put_name(b, p->renderer);
    put_name(b, p->balance);
    put_name(b, p->compose);
    wire_put_i32(b, p->tile_w);
    wire_put_i32(b, p->tile_h);
    wire_put_double(b, p->granularity);
    wire_put_i32(b, p->in_flight);
    wire_put_i32(b, p->zlib);
    wire_put_i32(b, p->precision);
    wire_put_i32(b, p->threads);
    wire_put_i32(b, p->first);
    wire_put_i32(b, p->count);
    wire_put_i32(b, p->compositors);
    wire_put_double(b, p->timeout);
    wire_put_i32(b, p->exclusive);
    wire_put_i32(b, p->measure_reps);
    wire_put_i32(b, p->orbit_set);
    wire_put_i32(b, p->orbit.axis);
    wire_put_float(b, p->orbit.start_deg);
    wire_put_float(b, p->orbit.end_deg);
    wire_put_i32(b, p->orbit.frames);
    wire_put_i32(b, p->aa);
    put_name(b, s->builtin);
    put_name(b, s->name);
    put_name(b, s->dir);
    wire_put_bytes(b, s->text, s->text ? s->len : 0);
    /* the test knob travels only when a test sets it: a count of fields, 0 or 3 */
    int faults = p->fail_after > 0;
    wire_put_i32(b, faults ? 3 : 0);
    if (faults) {
        wire_put_i32(b, p->fail_rank);
        wire_put_i32(b, p->fail_after);
        wire_put_i32(b, p->fail_mode);
    }
    return b->err;
}

/* One i32 into an int field. */
static int get_int(wire_reader *r, int *dst, mural_error *e)
{
    int32_t v = 0;
    int rc = wire_get_i32(r, &v, e);
    *dst = v;
    return rc;
}

int proto_unpack_setup(wire_reader *r, run_params *p, run_source *s, mural_error *e)
{
    int rc = 0;
    memset(p, 0, sizeof *p);
    memset(s, 0, sizeof *s);
    rc |= get_int(r, &p->mode, e);
    rc |= get_name(r, p->renderer, sizeof p->renderer, e);
    rc |= get_name(r, p->balance, sizeof p->balance, e);
    rc |= get_name(r, p->compose, sizeof p->compose, e);
    rc |= get_int(r, &p->tile_w, e);
    rc |= get_int(r, &p->tile_h, e);
    rc |= wire_get_double(r, &p->granularity, e);
    rc |= get_int(r, &p->in_flight, e);
    rc |= get_int(r, &p->zlib, e);
    rc |= get_int(r, &p->precision, e);
    rc |= get_int(r, &p->threads, e);
    rc |= get_int(r, &p->first, e);
    rc |= get_int(r, &p->count, e);
    rc |= get_int(r, &p->compositors, e);
    rc |= wire_get_double(r, &p->timeout, e);
    rc |= get_int(r, &p->exclusive, e);
    rc |= get_int(r, &p->measure_reps, e);
    p->measure_reps = p->measure_reps < 1 ? 1 : p->measure_reps > 100 ? 100 : p->measure_reps;
    rc |= get_int(r, &p->orbit_set, e);
    rc |= get_int(r, &p->orbit.axis, e);
    rc |= wire_get_float(r, &p->orbit.start_deg, e);
    rc |= wire_get_float(r, &p->orbit.end_deg, e);
    rc |= get_int(r, &p->orbit.frames, e);
    rc |= get_int(r, &p->aa, e);
    rc |= get_name(r, s->builtin, sizeof s->builtin, e);
    rc |= get_name(r, s->name, sizeof s->name, e);
    rc |= get_name(r, s->dir, sizeof s->dir, e);
    const void *text = NULL;
    size_t n = 0;
    rc |= wire_get_bytes_ref(r, &text, &n, e);
    int faults = 0;
    rc |= get_int(r, &faults, e);
    p->fail_rank = -1;
    if (!rc && faults == 3) {
        rc |= get_int(r, &p->fail_rank, e);
        rc |= get_int(r, &p->fail_after, e);
        rc |= get_int(r, &p->fail_mode, e);
    } else if (!rc && faults != 0) {
        return err_set(e, MURAL_EPROTO, "setup: %d fault-knob fields, expected 0 or 3", faults);
    }
    if (rc) return MURAL_EPROTO;
    s->text = text;
    s->len = n;
    return 0;
}

int proto_put_rect(wire_buf *b, img_rect r)
{
    wire_put_i32(b, r.x);
    wire_put_i32(b, r.y);
    wire_put_i32(b, r.w);
    return wire_put_i32(b, r.h);
}

int proto_get_rect(wire_reader *r, img_rect *out, mural_error *e)
{
    int32_t v[4];
    for (int i = 0; i < 4; i++)
        if (wire_get_i32(r, &v[i], e)) return MURAL_EPROTO;
    out->x = v[0]; out->y = v[1]; out->w = v[2]; out->h = v[3];
    return 0;
}

int proto_put_image(wire_buf *b, const image *im, int zlib_level, mural_error *e)
{
    int fmt = (im->planes & IMG_RGBAF) ? RLE_RGBAF : RLE_RGBA8;
    size_t bound;
    int rc = rle_bound(fmt, im->width, im->height, &bound);
    if (rc) return err_set(e, rc, "piece of %dx%d pixels cannot be encoded", im->width, im->height);
    if (zlib_level < 0) {
        wire_put_u8(b, 0);
        if ((rc = wire_buf_reserve(b, bound)) != 0) return err_set(e, rc, "out of memory");
        size_t n;
        if ((rc = rle_encode(im, fmt, b->data + b->len, bound, &n, e)) != 0) return rc;
        b->len += n;
        return 0;
    }
    uint8_t *tmp = mem_alloc(bound);
    if (!tmp) return err_set(e, MURAL_ENOMEM, "out of memory");
    size_t n;
    if ((rc = rle_encode(im, fmt, tmp, bound, &n, e)) != 0) { mem_free(tmp); return rc; }
    size_t zb = zstage_bound(n);
    wire_put_u8(b, IMG_FLAG_ZLIB);
    if ((rc = wire_buf_reserve(b, zb)) != 0) { mem_free(tmp); return err_set(e, rc, "out of memory"); }
    size_t zn;
    rc = zstage_encode(tmp, n, zlib_level, b->data + b->len, zb, &zn, e);
    mem_free(tmp);
    if (rc) return rc;
    b->len += zn;
    return 0;
}

int proto_get_image(wire_reader *r, long max_pixels, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    uint8_t flags;
    if (wire_get_u8(r, &flags, e)) return MURAL_ETRUNC;
    if (flags & ~IMG_FLAG_ZLIB) return err_set(e, MURAL_EFORMAT, "unknown image flags 0x%x", flags);
    const uint8_t *p = r->p + r->pos;
    size_t n = wire_remaining(r);
    r->pos = r->len;
    if (!(flags & IMG_FLAG_ZLIB)) return rle_decode(p, n, max_pixels, out, e);
    if (max_pixels <= 0) max_pixels = IMAGE_MAX_PIXELS;
    size_t cap = RLE_HEADER_SIZE + 8 * ((size_t)max_pixels / 2 + 1) + (size_t)max_pixels * 16;
    void *raw = NULL;
    size_t rn = 0;
    int rc = zstage_decode_alloc(p, n, cap, &raw, &rn, e);
    if (rc) return rc;
    rc = rle_decode(raw, rn, max_pixels, out, e);
    mem_free(raw);
    return rc;
}
