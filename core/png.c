/* PNG encoder and decoder on top of zlib (deflate/inflate, crc32).
 *
 * The encoder filters every row with each of the five PNG filters and keeps the one whose
 * output bytes, read as signed values, have the smallest sum of magnitudes (the heuristic
 * the PNG specification recommends), deflates the whole filtered image in one stream and
 * writes it as IDAT chunks of at most PNG_IDAT_MAX bytes.
 *
 * The decoder walks the chunk list trusting nothing: each length is checked against the
 * bytes left before the CRC is computed, the image size is checked with image_check_size
 * before any pixel memory is allocated, and inflate writes into a buffer of exactly the
 * size IHDR implies, so a stream that would produce more (or fewer) bytes is rejected
 * instead of grown into.  zlib allocates through core/mem.h so mem_fail_after reaches it. */
#include "core/png.h"
#include "core/fileio.h"
#include "core/mem.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#define PNG_IDAT_MAX  (1u << 20)          /* bytes of zlib data per IDAT chunk we write */
#define PNG_CHUNK_MAX 0x7fffffffu         /* the spec's limit on a chunk length */
#define PNG_FILE_MAX  ((size_t)1 << 31)   /* png_read refuses larger files */

static const uint8_t png_sig[8] = { 137, 80, 78, 71, 13, 10, 26, 10 };

static void put32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);  p[3] = (uint8_t)v;
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* Writes one chunk (length, type, data, CRC) at p; returns the bytes written. */
static size_t put_chunk(uint8_t *p, const char type[4], const uint8_t *data, uint32_t n)
{
    put32(p, n);
    memcpy(p + 4, type, 4);
    if (n) memmove(p + 8, data, n);
    uLong crc = crc32(0L, p + 4, 4);
    if (n) crc = crc32(crc, p + 8, n);
    put32(p + 8 + n, (uint32_t)crc);
    return 12u + n;
}

/* ---------------------------------------------------------------- encoder */

static int paeth(int a, int b, int c)
{
    int p = a + b - c;
    int pa = abs(p - a), pb = abs(p - b), pc = abs(p - c);
    if (pa <= pb && pa <= pc) return a;
    return pb <= pc ? b : c;
}

/* The predictor of PNG filter type f from the left (a), upper (b) and upper-left (c) bytes;
 * 0 for filter 0 (None).  Shared by the writer's filters and the reader's unfiltering. */
static int predict(int f, int a, int b, int c)
{
    switch (f) {
    case 1: return a;
    case 2: return b;
    case 3: return (a + b) / 2;
    case 4: return paeth(a, b, c);
    default: return 0;
    }
}

/* Filters row `cur` (n bytes, bpp bytes per pixel; `prev` is the row above or NULL) with
 * filter type f into dst. */
static void filter_row(int f, const uint8_t *cur, const uint8_t *prev, size_t n, size_t bpp,
                       uint8_t *dst)
{
    for (size_t i = 0; i < n; i++) {
        int pred = predict(f, i >= bpp ? cur[i - bpp] : 0, prev ? prev[i] : 0,
                           prev && i >= bpp ? prev[i - bpp] : 0);
        dst[i] = (uint8_t)(cur[i] - pred);
    }
}

static unsigned long row_cost(const uint8_t *p, size_t n)
{
    unsigned long s = 0;
    for (size_t i = 0; i < n; i++) s += p[i] < 128 ? p[i] : 256u - p[i];
    return s;
}

int png_encode(const image *im, int keep_alpha, int level, uint8_t **out, size_t *outlen,
               mural_error *e)
{
    *out = NULL;
    *outlen = 0;
    if (!im || !im->rgba8 || image_check_size(im->width, im->height))
        return err_set(e, MURAL_EINVAL, "png_encode: no RGBA8 plane or bad size");
    if (level < -1 || level > 9)
        return err_set(e, MURAL_EINVAL, "png_encode: zlib level %d not in -1..9", level);
    size_t w = (size_t)im->width, h = (size_t)im->height, bpp = keep_alpha ? 4 : 3;
    size_t rowlen = w * bpp, stride = rowlen + 1, rawlen = stride * h;  /* < 2^31, no overflow */

    int rc = MURAL_ENOMEM;
    uint8_t *raw = mem_alloc(rawlen), *cur = mem_alloc(rowlen * 2), *trial = mem_alloc(rowlen);
    uint8_t *z = NULL, *png = NULL;
    z_stream zs;
    memset(&zs, 0, sizeof zs);
    int zinit = 0;
    if (!raw || !cur || !trial) goto fail;

    /* Filter: cur holds this row and the previous row of unfiltered bytes alternately. */
    for (size_t y = 0; y < h; y++) {
        uint8_t *row = cur + (y & 1) * rowlen;
        const uint8_t *prev = y ? cur + ((y - 1) & 1) * rowlen : NULL;
        const uint8_t *src = im->rgba8 + y * w * 4;
        if (keep_alpha) memcpy(row, src, rowlen);
        else
            for (size_t x = 0; x < w; x++) memcpy(row + 3 * x, src + 4 * x, 3);
        uint8_t *dst = raw + y * stride;
        int best = 0;
        if (level == 1 && prev) {
            /* the fast level: every row filtered Up (flat regions become zeros, which the
             * run-length strategy below packs), no trial of the five filters */
            for (size_t i = 0; i < rowlen; i++) dst[1 + i] = (uint8_t)(row[i] - prev[i]);
            dst[0] = 2;
            continue;
        }
        filter_row(0, row, prev, rowlen, bpp, dst + 1);
        if (level > 1 || level == -1) {   /* stored output gains nothing from filtering */
            unsigned long bestcost = row_cost(dst + 1, rowlen);
            for (int f = 1; f <= 4; f++) {
                filter_row(f, row, prev, rowlen, bpp, trial);
                unsigned long c = row_cost(trial, rowlen);
                if (c < bestcost) {
                    bestcost = c;
                    best = f;
                    memcpy(dst + 1, trial, rowlen);
                }
            }
        }
        dst[0] = (uint8_t)best;
    }

    zs.zalloc = mem_zalloc;
    zs.zfree = mem_zfree;
    if (deflateInit2(&zs, level, Z_DEFLATED, 15, 8, level == 1 ? Z_RLE : Z_DEFAULT_STRATEGY) != Z_OK)
        goto fail;
    zinit = 1;
    size_t zcap = deflateBound(&zs, (uLong)rawlen);
    z = mem_alloc(zcap);
    if (!z) goto fail;
    zs.next_in = raw;
    zs.avail_in = (uInt)rawlen;
    zs.next_out = z;
    zs.avail_out = (uInt)zcap;
    if (NEVER(deflate(&zs, Z_FINISH) != Z_STREAM_END)) {   /* zcap is deflate's own bound */
        rc = err_set(e, MURAL_ESYS, "png_encode: deflate did not finish");
        goto fail;
    }
    size_t zlen = zs.total_out;
    size_t nidat = zlen / PNG_IDAT_MAX + 1;
    size_t total = 8 + 25 + nidat * 12 + zlen + 12;
    png = mem_alloc(total);
    if (!png) goto fail;

    uint8_t ihdr[13];
    put32(ihdr, (uint32_t)w);
    put32(ihdr + 4, (uint32_t)h);
    ihdr[8] = 8;
    ihdr[9] = keep_alpha ? 6 : 2;
    ihdr[10] = ihdr[11] = ihdr[12] = 0;
    size_t o = 0;
    memcpy(png, png_sig, 8);
    o = 8;
    o += put_chunk(png + o, "IHDR", ihdr, 13);
    for (size_t done = 0; done < zlen;) {
        size_t n = zlen - done < PNG_IDAT_MAX ? zlen - done : PNG_IDAT_MAX;
        o += put_chunk(png + o, "IDAT", z + done, (uint32_t)n);
        done += n;
    }
    o += put_chunk(png + o, "IEND", NULL, 0);
    *out = png;
    *outlen = o;
    png = NULL;
    rc = 0;
fail:
    if (zinit) deflateEnd(&zs);
    if (rc == MURAL_ENOMEM) err_set(e, MURAL_ENOMEM, "png_encode: out of memory");
    mem_free(png);
    mem_free(z);
    mem_free(trial);
    mem_free(cur);
    mem_free(raw);
    return rc;
}

int png_write(const char *path, const image *im, mural_error *e)
{
    return png_write_level(path, im, -1, e);
}

int png_write_level(const char *path, const image *im, int level, mural_error *e)
{
    uint8_t *buf;
    size_t n;
    int rc = png_encode(im, 1, level, &buf, &n, e);
    if (rc) return rc;
    FILE *f = fopen(path, "wb");
    if (!f) {
        rc = err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno));
    } else {
        size_t put = fwrite(buf, 1, n, f);
        int werr = errno;
        if (fclose(f) != 0 && put == n) { put = 0; werr = errno; }
        if (put != n) rc = err_set(e, MURAL_EIO, "%s: write failed: %s", path, strerror(werr));
    }
    mem_free(buf);
    return rc;
}

/* ---------------------------------------------------------------- decoder */

typedef struct png_dec {
    uint32_t w, h;
    int ctype, channels;
    uint8_t pal[256][4];     /* RGBA; alpha 255 unless tRNS says otherwise */
    int npal;
    int has_key;             /* tRNS colour key for types 0 and 2 */
    uint16_t key[3];
    size_t rawlen;           /* h * (1 + w * channels): what inflate must produce exactly */
    uint8_t *raw;
    z_stream zs;
    int zinit, zdone;
} png_dec;

static int bad(mural_error *e, int code, size_t off, const char *what)
{
    return err_set(e, code, "png: byte %zu: %s", off, what);
}

static int parse_ihdr(png_dec *d, const uint8_t *p, uint32_t n, size_t off, mural_error *e)
{
    if (n != 13) return bad(e, MURAL_EFORMAT, off, "expected IHDR length 13");
    d->w = get32(p);
    d->h = get32(p + 4);
    int depth = p[8];
    d->ctype = p[9];
    if (d->w == 0 || d->h == 0 || d->w > PNG_CHUNK_MAX || d->h > PNG_CHUNK_MAX)
        return err_set(e, MURAL_EFORMAT, "png: byte %zu: expected width and height in "
                       "1..2^31-1, got %lux%lu", off + 8, (unsigned long)d->w,
                       (unsigned long)d->h);
    static const int chans[7] = { 1, 0, 3, 1, 2, 0, 4 };
    if (d->ctype > 6 || chans[d->ctype] == 0)
        return err_set(e, MURAL_EFORMAT, "png: byte %zu: expected colour type 0, 2, 3, 4 or "
                       "6, got %d", off + 17, d->ctype);
    d->channels = chans[d->ctype];
    /* Valid depths: type 0 {1,2,4,8,16}, 3 {1,2,4,8}, others {8,16}. */
    int valid = depth == 8 || (depth == 16 && d->ctype != 3) ||
                ((depth == 1 || depth == 2 || depth == 4) && (d->ctype == 0 || d->ctype == 3));
    if (!valid)
        return err_set(e, MURAL_EFORMAT, "png: byte %zu: bit depth %d is not allowed for "
                       "colour type %d", off + 16, depth, d->ctype);
    if (depth != 8)
        return err_set(e, MURAL_EUNSUP, "png: byte %zu: bit depth %d (only 8 is supported)",
                       off + 16, depth);
    if (p[10] != 0 || p[11] != 0)
        return err_set(e, MURAL_EUNSUP, "png: byte %zu: compression method %d / filter method "
                       "%d (expected 0 / 0)", off + 18, p[10], p[11]);
    if (p[12] != 0)
        return err_set(e, MURAL_EUNSUP, "png: byte %zu: interlace method %d (only 0, "
                       "non-interlaced, is supported)", off + 20, p[12]);
    if (image_check_size(d->w, d->h))
        return err_set(e, MURAL_ERANGE, "png: byte %zu: image %lux%lu exceeds the limit "
                       "(%d per side, %ld pixels)", off + 8, (unsigned long)d->w,
                       (unsigned long)d->h, IMAGE_MAX_DIM, (long)IMAGE_MAX_PIXELS);
    d->rawlen = (size_t)d->h * (1 + (size_t)d->w * (size_t)d->channels);
    return 0;
}

static int parse_plte(png_dec *d, const uint8_t *p, uint32_t n, size_t off, mural_error *e)
{
    if (d->ctype == 0 || d->ctype == 4)
        return bad(e, MURAL_EFORMAT, off, "PLTE is not allowed in a greyscale image");
    if (n == 0 || n % 3 != 0 || n > 768)
        return err_set(e, MURAL_EFORMAT, "png: byte %zu: expected PLTE length a multiple of 3 "
                       "in 3..768, got %lu", off, (unsigned long)n);
    if (d->ctype != 3) return 0;     /* a suggested palette for a truecolour image */
    d->npal = (int)(n / 3);
    for (int i = 0; i < d->npal; i++) {
        memcpy(d->pal[i], p + 3 * i, 3);
        d->pal[i][3] = 255;
    }
    return 0;
}

static int parse_trns(png_dec *d, const uint8_t *p, uint32_t n, size_t off, mural_error *e)
{
    switch (d->ctype) {
    case 3:
        if (d->npal == 0) return bad(e, MURAL_EFORMAT, off, "expected PLTE before tRNS");
        if (n > (uint32_t)d->npal)
            return err_set(e, MURAL_EFORMAT, "png: byte %zu: tRNS has %lu entries, palette "
                           "only %d", off, (unsigned long)n, d->npal);
        for (uint32_t i = 0; i < n; i++) d->pal[i][3] = p[i];
        return 0;
    case 0:
    case 2: {
        uint32_t want = d->ctype == 0 ? 2 : 6;
        if (n != want)
            return err_set(e, MURAL_EFORMAT, "png: byte %zu: expected tRNS length %lu, got %lu",
                           off, (unsigned long)want, (unsigned long)n);
        for (uint32_t i = 0; i < want / 2; i++)
            d->key[i] = (uint16_t)(p[2 * i] << 8 | p[2 * i + 1]);
        d->has_key = 1;
        return 0;
    }
    default:
        return bad(e, MURAL_EFORMAT, off, "tRNS is not allowed with an alpha channel");
    }
}

/* Feeds one IDAT's data to inflate, which may write only into the rawlen-byte buffer. */
static int feed_idat(png_dec *d, const uint8_t *p, uint32_t n, size_t off, mural_error *e)
{
    if (!d->zinit) {
        d->raw = mem_alloc(d->rawlen);
        if (!d->raw) return err_set(e, MURAL_ENOMEM, "png: out of memory");
        d->zs.zalloc = mem_zalloc;
        d->zs.zfree = mem_zfree;
        int zr = inflateInit(&d->zs);
        if (zr != Z_OK)
            return err_set(e, zr == Z_MEM_ERROR ? MURAL_ENOMEM : MURAL_ESYS,
                           "png: inflateInit failed");
        d->zinit = 1;
        d->zs.next_out = d->raw;
        d->zs.avail_out = (uInt)d->rawlen;
    }
    if (d->zdone) return 0;         /* data after the end of the zlib stream is ignored */
    d->zs.next_in = (Bytef *)(uintptr_t)p;   /* zlib does not write through next_in */
    d->zs.avail_in = n;
    while (d->zs.avail_in > 0) {
        int zr;
        uInt in_before = d->zs.avail_in;
        uLong out_before = d->zs.total_out;
        if (d->zs.avail_out == 0) {
            /* The buffer is full: the stream may only end now, without another byte. */
            uint8_t probe;
            d->zs.next_out = &probe;
            d->zs.avail_out = 1;
            zr = inflate(&d->zs, Z_NO_FLUSH);
            if (d->zs.avail_out == 0)
                return err_set(e, MURAL_EFORMAT, "png: byte %zu: image data inflates to more "
                               "than the %zu bytes IHDR implies", off, d->rawlen);
            d->zs.next_out = d->raw + d->rawlen;
            d->zs.avail_out = 0;
        } else {
            zr = inflate(&d->zs, Z_NO_FLUSH);
        }
        if (zr == Z_STREAM_END) { d->zdone = 1; break; }
        if (zr == Z_MEM_ERROR) return err_set(e, MURAL_ENOMEM, "png: out of memory");
        if (zr == Z_BUF_ERROR && d->zs.avail_out != 0) break;    /* needs more input */
        if (zr != Z_OK && zr != Z_BUF_ERROR)
            return err_set(e, MURAL_EFORMAT, "png: byte %zu: bad zlib data in IDAT (%s)", off,
                           d->zs.msg ? d->zs.msg : "inflate error");
        if (d->zs.avail_in == in_before && d->zs.total_out == out_before)
            return err_set(e, MURAL_EFORMAT, "png: byte %zu: zlib data in IDAT makes no "
                           "progress", off);
    }
    return 0;
}

/* Reverses the filter of each row in place (row y-1 is already reconstructed when row y is
 * done) and converts to RGBA8. */
static int unfilter(png_dec *d, image *im, mural_error *e)
{
    size_t bpp = (size_t)d->channels, rowlen = (size_t)d->w * bpp, stride = rowlen + 1;
    for (uint32_t y = 0; y < d->h; y++) {
        uint8_t *row = d->raw + (size_t)y * stride + 1;
        const uint8_t *prev = y ? row - stride : NULL;
        int f = row[-1];
        if (f > 4)
            return err_set(e, MURAL_EFORMAT, "png: row %lu: filter type %d (expected 0..4)",
                           (unsigned long)y, f);
        for (size_t i = 0; i < rowlen; i++) {
            int pred = predict(f, i >= bpp ? row[i - bpp] : 0, prev ? prev[i] : 0,
                               prev && i >= bpp ? prev[i - bpp] : 0);
            row[i] = (uint8_t)(row[i] + pred);
        }
        uint8_t *dst = im->rgba8 + (size_t)y * d->w * 4;
        for (uint32_t x = 0; x < d->w; x++, dst += 4) {
            const uint8_t *s = row + (size_t)x * bpp;
            switch (d->ctype) {
            case 0:
                dst[0] = dst[1] = dst[2] = s[0];
                dst[3] = d->has_key && d->key[0] == s[0] ? 0 : 255;
                break;
            case 2:
                memcpy(dst, s, 3);
                dst[3] = d->has_key && d->key[0] == s[0] && d->key[1] == s[1] &&
                         d->key[2] == s[2] ? 0 : 255;
                break;
            case 3:
                if (s[0] >= d->npal)
                    return err_set(e, MURAL_EFORMAT, "png: pixel (%lu,%lu): palette index %d, "
                                   "palette has %d entries", (unsigned long)x,
                                   (unsigned long)y, s[0], d->npal);
                memcpy(dst, d->pal[s[0]], 4);
                break;
            case 4:
                dst[0] = dst[1] = dst[2] = s[0];
                dst[3] = s[1];
                break;
            default:
                memcpy(dst, s, 4);
                break;
            }
        }
    }
    return 0;
}

static int is_type(const uint8_t *t, const char *name) { return memcmp(t, name, 4) == 0; }

int png_decode(const uint8_t *buf, size_t len, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (len == 0) return bad(e, MURAL_ETRUNC, 0, "empty input, expected the PNG signature");
    if (len < 8 || memcmp(buf, png_sig, 8) != 0) {
        if (memcmp(buf, png_sig, len < 8 ? len : 8) == 0)
            return bad(e, MURAL_ETRUNC, len, "input ends inside the PNG signature");
        return bad(e, MURAL_EFORMAT, 0, "expected the PNG signature");
    }
    png_dec d;
    memset(&d, 0, sizeof d);
    int rc = 0, seen_ihdr = 0, seen_idat = 0, idat_open = 0, seen_iend = 0;
    size_t off = 8;
    while (!seen_iend) {
        if (len - off < 12) {
            rc = bad(e, MURAL_ETRUNC, off, "input ends where a chunk (12 bytes or more) "
                     "was expected");
            goto done;
        }
        uint32_t n = get32(buf + off);
        const uint8_t *type = buf + off + 4, *data = buf + off + 8;
        if (n > PNG_CHUNK_MAX) {
            rc = err_set(e, MURAL_EFORMAT, "png: byte %zu: chunk length %lu exceeds 2^31-1",
                         off, (unsigned long)n);
            goto done;
        }
        for (int i = 0; i < 4; i++)
            if (!((type[i] >= 'A' && type[i] <= 'Z') || (type[i] >= 'a' && type[i] <= 'z'))) {
                rc = bad(e, MURAL_EFORMAT, off + 4, "expected a chunk type of four letters");
                goto done;
            }
        if (len - off - 12 < n) {
            rc = err_set(e, MURAL_ETRUNC, "png: byte %zu: chunk %.4s needs %lu data bytes, "
                         "%zu left", off, (const char *)type, (unsigned long)n, len - off - 12);
            goto done;
        }
        uLong crc = crc32(crc32(0L, type, 4), data, n);
        if ((uint32_t)crc != get32(data + n)) {
            rc = err_set(e, MURAL_EFORMAT, "png: byte %zu: CRC of chunk %.4s is %08lx, "
                         "expected %08lx", off + 8 + n, (const char *)type,
                         (unsigned long)get32(data + n), (unsigned long)(uint32_t)crc);
            goto done;
        }
        if (!seen_ihdr && !is_type(type, "IHDR")) {
            rc = bad(e, MURAL_EFORMAT, off, "expected IHDR as the first chunk");
            goto done;
        }
        if (idat_open && !is_type(type, "IDAT")) idat_open = 0;
        if (is_type(type, "IHDR")) {
            if (seen_ihdr) { rc = bad(e, MURAL_EFORMAT, off, "second IHDR"); goto done; }
            seen_ihdr = 1;
            rc = parse_ihdr(&d, data, n, off, e);
        } else if (is_type(type, "PLTE")) {
            if (seen_idat || d.npal) rc = bad(e, MURAL_EFORMAT, off, "PLTE after IDAT or twice");
            else rc = parse_plte(&d, data, n, off, e);
        } else if (is_type(type, "tRNS")) {
            if (seen_idat) rc = bad(e, MURAL_EFORMAT, off, "tRNS after IDAT");
            else rc = parse_trns(&d, data, n, off, e);
        } else if (is_type(type, "IDAT")) {
            if (seen_idat && !idat_open)
                rc = bad(e, MURAL_EFORMAT, off, "IDAT chunks are not consecutive");
            else if (d.ctype == 3 && d.npal == 0)
                rc = bad(e, MURAL_EFORMAT, off, "expected PLTE before IDAT in a palette image");
            else {
                seen_idat = idat_open = 1;
                rc = feed_idat(&d, data, n, off, e);
            }
        } else if (is_type(type, "IEND")) {
            seen_iend = 1;
        } else if (!(type[0] & 0x20)) {
            rc = err_set(e, MURAL_EUNSUP, "png: byte %zu: unknown critical chunk %.4s", off,
                         (const char *)type);
        }
        if (rc) goto done;
        off += 12u + n;
    }
    if (!seen_idat) { rc = bad(e, MURAL_EFORMAT, off, "expected IDAT before IEND"); goto done; }
    if (!d.zdone || d.zs.total_out != d.rawlen) {
        rc = err_set(e, MURAL_EFORMAT, "png: byte %zu: image data inflates to %lu bytes%s, "
                     "IHDR implies %zu", off, (unsigned long)d.zs.total_out,
                     d.zdone ? "" : " and the zlib stream does not end", d.rawlen);
        goto done;
    }
    rc = image_init(out, (int)d.w, (int)d.h, IMG_RGBA8);
    if (rc) { err_set(e, rc, "png: cannot allocate %lux%lu image", (unsigned long)d.w,
                      (unsigned long)d.h); goto done; }
    rc = unfilter(&d, out, e);
    if (rc) image_fini(out);
done:
    if (d.zinit) inflateEnd(&d.zs);
    mem_free(d.raw);
    return rc;
}

int png_read(const char *path, image *out, mural_error *e)
{
    uint8_t *buf;
    size_t n;
    memset(out, 0, sizeof *out);
    int rc = file_read_all(path, PNG_FILE_MAX, &buf, &n, e);
    if (rc == MURAL_ENOENT) rc = MURAL_EIO;
    if (rc) return rc;
    rc = png_decode(buf, n, out, e);
    if (rc) err_prefix(e, path);
    mem_free(buf);
    return rc;
}
