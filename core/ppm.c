/* Binary netpbm images: P6 (RGB) and P5 (grey), read into and written from RGBA8.
 *
 * Header grammar (netpbm's): magic, width, height, maxval as ASCII decimal separated by
 * whitespace (space, TAB, CR, LF, VT, FF), where a '#' starts a comment that runs to the
 * next CR or LF and counts as whitespace.  Exactly one whitespace character (or a comment
 * with its line end) follows maxval; then the raster, one byte per sample when maxval < 256,
 * else two bytes, most significant first.  Every number is bounded while it is read, the
 * size goes through image_check_size before anything is allocated, and each sample is
 * checked against maxval. */
#include "core/ppm.h"
#include "core/fileio.h"
#include "core/mem.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define PPM_FILE_MAX ((size_t)1 << 31)    /* ppm_read refuses larger files */
#define PPM_NUM_MAX  1000000000ul         /* larger header numbers are refused outright */

typedef struct cursor {
    const uint8_t *b;
    size_t len, off;
} cursor;

static int is_ws(int c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

/* Skips one comment starting at '#' up to and including its CR or LF.  0, or ETRUNC. */
static int skip_comment(cursor *c, mural_error *e)
{
    while (c->off < c->len && c->b[c->off] != '\n' && c->b[c->off] != '\r') c->off++;
    if (c->off == c->len)
        return err_set(e, MURAL_ETRUNC, "pnm: byte %zu: input ends inside a header comment",
                       c->off);
    c->off++;
    return 0;
}

/* Skips whitespace and comments, then reads a decimal number that must be followed by
 * whitespace or a comment (the separator itself is left unread). */
static int read_num(cursor *c, const char *what, unsigned long *v, mural_error *e)
{
    for (;;) {
        if (c->off == c->len)
            return err_set(e, MURAL_ETRUNC, "pnm: byte %zu: input ends, expected %s", c->off,
                           what);
        int ch = c->b[c->off];
        if (ch == '#') {
            int rc = skip_comment(c, e);
            if (rc) return rc;
        } else if (is_ws(ch)) {
            c->off++;
        } else {
            break;
        }
    }
    size_t start = c->off;
    if (c->b[c->off] < '0' || c->b[c->off] > '9')
        return err_set(e, MURAL_EFORMAT, "pnm: byte %zu: expected %s (a decimal number), got "
                       "0x%02x", c->off, what, c->b[c->off]);
    unsigned long n = 0;
    while (c->off < c->len && c->b[c->off] >= '0' && c->b[c->off] <= '9') {
        n = n * 10 + (unsigned long)(c->b[c->off] - '0');
        if (n > PPM_NUM_MAX)
            return err_set(e, MURAL_ERANGE, "pnm: byte %zu: %s is absurdly large", start, what);
        c->off++;
    }
    if (c->off == c->len)
        return err_set(e, MURAL_ETRUNC, "pnm: byte %zu: input ends after %s", c->off, what);
    if (!is_ws(c->b[c->off]) && c->b[c->off] != '#')
        return err_set(e, MURAL_EFORMAT, "pnm: byte %zu: expected whitespace after %s, got "
                       "0x%02x", c->off, what, c->b[c->off]);
    *v = n;
    return 0;
}

int ppm_decode(const uint8_t *buf, size_t len, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    cursor c = { buf, len, 0 };
    if (len < 2) {
        if (len == 0 || buf[0] == 'P')
            return err_set(e, MURAL_ETRUNC, "pnm: byte %zu: input ends inside the magic "
                           "number", len);
        return err_set(e, MURAL_EFORMAT, "pnm: byte 0: expected magic P5 or P6");
    }
    if (buf[0] != 'P' || (buf[1] != '5' && buf[1] != '6'))
        return err_set(e, MURAL_EFORMAT, "pnm: byte 0: expected magic P5 or P6");
    int ch = buf[1] == '6' ? 3 : 1;
    c.off = 2;
    if (c.off == len)
        return err_set(e, MURAL_ETRUNC, "pnm: byte 2: input ends after the magic number");
    if (!is_ws(buf[2]) && buf[2] != '#')
        return err_set(e, MURAL_EFORMAT, "pnm: byte 2: expected whitespace after the magic "
                       "number");
    unsigned long w, h, maxval;
    int rc = read_num(&c, "width", &w, e);
    if (!rc) rc = read_num(&c, "height", &h, e);
    if (rc) return rc;
    if (image_check_size((long)w, (long)h))
        return err_set(e, MURAL_ERANGE, "pnm: image %lux%lu outside 1..%d per side and %ld "
                       "pixels", w, h, IMAGE_MAX_DIM, (long)IMAGE_MAX_PIXELS);
    size_t mpos = c.off;
    rc = read_num(&c, "maxval", &maxval, e);
    if (rc) return rc;
    if (maxval < 1 || maxval > 65535)
        return err_set(e, MURAL_EFORMAT, "pnm: byte %zu: expected maxval in 1..65535, got %lu",
                       mpos, maxval);
    /* the one whitespace character (or comment) that ends the header */
    if (c.b[c.off] == '#') {
        rc = skip_comment(&c, e);
        if (rc) return rc;
    } else {
        c.off++;
    }
    size_t bps = maxval > 255 ? 2 : 1;
    size_t need = (size_t)w * (size_t)h * (size_t)ch * bps;   /* < 2^31 after the size check */
    if (len - c.off < need)
        return err_set(e, MURAL_ETRUNC, "pnm: byte %zu: raster needs %zu bytes, %zu left",
                       c.off, need, len - c.off);
    rc = image_init(out, (int)w, (int)h, IMG_RGBA8);
    if (rc) return err_set(e, rc, "pnm: cannot allocate %lux%lu image", w, h);
    const uint8_t *s = buf + c.off;
    size_t n = (size_t)w * (size_t)h;
    for (size_t i = 0; i < n; i++) {
        uint8_t *p = out->rgba8 + 4 * i;
        for (int k = 0; k < ch; k++, s += bps) {
            unsigned long v = bps == 2 ? (unsigned long)s[0] << 8 | s[1] : s[0];
            if (v > maxval) {
                size_t at = (size_t)(s - buf);
                image_fini(out);
                return err_set(e, MURAL_EFORMAT, "pnm: byte %zu: sample %lu exceeds maxval "
                               "%lu", at, v, maxval);
            }
            p[k] = maxval == 255 ? (uint8_t)v : (uint8_t)((v * 255 + maxval / 2) / maxval);
        }
        if (ch == 1) p[1] = p[2] = p[0];
        p[3] = 255;
    }
    return 0;
}

/* Builds header + raster in one new buffer: P5 from the depth plane when grey, else P6. */
static int encode(const image *im, int grey, uint8_t **out, size_t *outlen, mural_error *e)
{
    char hdr[64];
    int hn = snprintf(hdr, sizeof hdr, "%s\n%d %d\n255\n", grey ? "P5" : "P6", im->width,
                      im->height);
    size_t n = (size_t)im->width * (size_t)im->height, total = (size_t)hn + n * (grey ? 1 : 3);
    uint8_t *b = mem_alloc(total);
    if (!b) return err_set(e, MURAL_ENOMEM, "pnm: out of memory");
    memcpy(b, hdr, (size_t)hn);
    uint8_t *d = b + hn;
    for (size_t i = 0; i < n; i++) {
        if (grey) {
            float v = im->depth[i];
            if (!(v <= 1.0f)) v = 1.0f;     /* also NaN: far */
            if (v < 0.0f) v = 0.0f;
            *d++ = (uint8_t)lrintf(v * 255.0f);
        } else {
            memcpy(d, im->rgba8 + 4 * i, 3);
            d += 3;
        }
    }
    *out = b;
    *outlen = total;
    return 0;
}

int ppm_encode(const image *im, uint8_t **out, size_t *outlen, mural_error *e)
{
    *out = NULL;
    *outlen = 0;
    if (!im || !im->rgba8 || image_check_size(im->width, im->height))
        return err_set(e, MURAL_EINVAL, "ppm_encode: no RGBA8 plane or bad size");
    return encode(im, 0, out, outlen, e);
}

static int write_file(const char *path, const uint8_t *b, size_t n, mural_error *e)
{
    FILE *f = fopen(path, "wb");
    if (!f) return err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno));
    size_t put = fwrite(b, 1, n, f);
    int werr = errno;
    if (fclose(f) != 0 && put == n) { put = 0; werr = errno; }
    if (put != n) return err_set(e, MURAL_EIO, "%s: write failed: %s", path, strerror(werr));
    return 0;
}

int ppm_write(const char *path, const image *im, mural_error *e)
{
    uint8_t *b;
    size_t n;
    int rc = ppm_encode(im, &b, &n, e);
    if (rc) return rc;
    rc = write_file(path, b, n, e);
    mem_free(b);
    return rc;
}

int pgm_write_depth(const char *path, const image *im, mural_error *e)
{
    if (!im || !im->depth || image_check_size(im->width, im->height))
        return err_set(e, MURAL_EINVAL, "pgm_write_depth: no depth plane or bad size");
    uint8_t *b;
    size_t n;
    int rc = encode(im, 1, &b, &n, e);
    if (rc) return rc;
    rc = write_file(path, b, n, e);
    mem_free(b);
    return rc;
}

int ppm_read(const char *path, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    uint8_t *b;
    size_t n;
    int rc = file_read_all(path, PPM_FILE_MAX, &b, &n, e);
    if (rc) return rc == MURAL_ENOENT ? MURAL_EIO : rc;
    rc = ppm_decode(b, n, out, e);
    if (rc) err_prefix(e, path);
    mem_free(b);
    return rc;
}
