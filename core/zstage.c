/* The zlib stage (see zstage.h).  The inflate side trusts nothing: the declared size is
 * checked against the caller's limit and deflate's maximum ratio before any allocation, and
 * inflate writes into exactly that many bytes, so a stream that would decode to more is
 * caught when zlib runs out of room. */
#include "core/zstage.h"
#include "core/mem.h"

#include <limits.h>
#include <string.h>
#include <zlib.h>

static void put_be64(uint8_t *p, uint64_t v)
{
    for (int k = 7; k >= 0; k--) { p[k] = (uint8_t)v; v >>= 8; }
}
static uint64_t get_be64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int k = 0; k < 8; k++) v = v << 8 | p[k];
    return v;
}

size_t zstage_bound(size_t n)
{
    if (n > UINT_MAX / 2) return 0;
    return ZSTAGE_HEADER_SIZE + (size_t)compressBound((uLong)n);
}

int zstage_encode(const void *src, size_t n, int level, void *dst, size_t cap, size_t *out_len,
                  mural_error *e)
{
    if (level < -1 || level > 9) return err_set(e, MURAL_EINVAL, "zstage: bad level %d", level);
    if (n > UINT_MAX / 2) return err_set(e, MURAL_ERANGE, "zstage: %zu bytes too large", n);
    if (cap <= ZSTAGE_HEADER_SIZE) return err_set(e, MURAL_ERANGE, "zstage: output buffer too small");
    z_stream z;
    memset(&z, 0, sizeof z);
    z.zalloc = mem_zalloc;
    z.zfree = mem_zfree;
    if (deflateInit(&z, level) != Z_OK) return err_set(e, MURAL_ENOMEM, "zstage: deflateInit failed");
    uint8_t *out = dst;
    size_t room = cap - ZSTAGE_HEADER_SIZE;
    z.next_in = (Bytef *)(uintptr_t)src;     /* zlib's API is not const-correct */
    z.avail_in = (uInt)n;
    z.next_out = out + ZSTAGE_HEADER_SIZE;
    z.avail_out = room > UINT_MAX ? UINT_MAX : (uInt)room;
    int zr = deflate(&z, Z_FINISH);
    size_t clen = (size_t)z.total_out;
    deflateEnd(&z);
    if (zr != Z_STREAM_END) return err_set(e, MURAL_ERANGE, "zstage: output buffer too small");
    memcpy(out, ZSTAGE_MAGIC, 4);
    out[4] = ZSTAGE_VERSION;
    out[5] = (uint8_t)(level < 0 ? 6 : level);
    out[6] = out[7] = 0;
    put_be64(out + 8, (uint64_t)n);
    put_be64(out + 16, (uint64_t)clen);
    *out_len = ZSTAGE_HEADER_SIZE + clen;
    return 0;
}

int zstage_header(const void *buf, size_t len, uint64_t *decoded, mural_error *e)
{
    const uint8_t *p = buf;
    if (len < ZSTAGE_HEADER_SIZE)
        return err_set(e, MURAL_ETRUNC, "zstage: offset %zu: stream ends inside the header", len);
    if (memcmp(p, ZSTAGE_MAGIC, 4) != 0)
        return err_set(e, MURAL_EFORMAT, "zstage: offset 0: expected magic \"MRLZ\"");
    if (p[4] != ZSTAGE_VERSION)
        return err_set(e, MURAL_EFORMAT, "zstage: offset 4: expected version 1, got %d", p[4]);
    if (p[5] > 9) return err_set(e, MURAL_EFORMAT, "zstage: offset 5: bad level %d", p[5]);
    if (p[6] || p[7]) return err_set(e, MURAL_EFORMAT, "zstage: offset 6: reserved bytes not zero");
    uint64_t dlen = get_be64(p + 8), clen = get_be64(p + 16);
    if (clen > len - ZSTAGE_HEADER_SIZE)
        return err_set(e, MURAL_ETRUNC, "zstage: offset %zu: stream ends before its %llu compressed bytes",
                       len, (unsigned long long)clen);
    if (clen < len - ZSTAGE_HEADER_SIZE)
        return err_set(e, MURAL_EFORMAT, "zstage: offset %llu: bytes after the compressed data",
                       (unsigned long long)(clen + ZSTAGE_HEADER_SIZE));
    /* a zlib stream is at least 8 bytes (2 header, 1 empty block... , 4 adler) */
    if (clen < 8 || dlen > clen * (uint64_t)ZSTAGE_MAX_RATIO)
        return err_set(e, MURAL_EFORMAT,
                       "zstage: offset 8: %llu decoded bytes impossible from %llu compressed",
                       (unsigned long long)dlen, (unsigned long long)clen);
    *decoded = dlen;
    return 0;
}

int zstage_decode(const void *buf, size_t len, void *dst, size_t cap, size_t *out_len,
                  mural_error *e)
{
    uint64_t dlen;
    int rc = zstage_header(buf, len, &dlen, e);
    if (rc) return rc;
    if (dlen > cap || dlen > UINT_MAX)
        return err_set(e, MURAL_ERANGE, "zstage: declared %llu decoded bytes exceed the limit %zu",
                       (unsigned long long)dlen, cap);
    size_t clen = len - ZSTAGE_HEADER_SIZE;
    if (clen > UINT_MAX) return err_set(e, MURAL_ERANGE, "zstage: input too large");
    z_stream z;
    memset(&z, 0, sizeof z);
    z.zalloc = mem_zalloc;
    z.zfree = mem_zfree;
    if (inflateInit(&z) != Z_OK) return err_set(e, MURAL_ENOMEM, "zstage: inflateInit failed");
    z.next_in = (Bytef *)(uintptr_t)((const uint8_t *)buf + ZSTAGE_HEADER_SIZE);
    z.avail_in = (uInt)clen;
    z.next_out = dst;
    z.avail_out = (uInt)dlen;
    int zr = inflate(&z, Z_FINISH), bomb = 0;
    if (zr != Z_STREAM_END && z.avail_out == 0) {
        /* Out of room: either more data follows (a bomb, or a lying header) or only the
         * stream's end marker and checksum remain.  One spare byte tells them apart. */
        uint8_t spare;
        z.next_out = &spare;
        z.avail_out = 1;
        zr = inflate(&z, Z_FINISH);
        bomb = z.avail_out == 0;
    }
    size_t got = (size_t)z.total_out, in_left = z.avail_in;
    inflateEnd(&z);
    if (bomb)
        return err_set(e, MURAL_EFORMAT, "zstage: data inflates past the declared %llu bytes",
                       (unsigned long long)dlen);
    if (zr != Z_STREAM_END)
        return err_set(e, MURAL_EFORMAT, "zstage: offset %zu: corrupt or incomplete zlib data",
                       ZSTAGE_HEADER_SIZE + (clen - in_left));
    if (got != dlen)
        return err_set(e, MURAL_EFORMAT, "zstage: inflated %zu bytes, header declared %llu",
                       got, (unsigned long long)dlen);
    if (in_left)
        return err_set(e, MURAL_EFORMAT, "zstage: offset %zu: bytes after the zlib stream",
                       ZSTAGE_HEADER_SIZE + (clen - in_left));
    *out_len = got;
    return 0;
}

int zstage_decode_alloc(const void *buf, size_t len, size_t max_out, void **out, size_t *out_len,
                        mural_error *e)
{
    *out = NULL;
    uint64_t dlen;
    int rc = zstage_header(buf, len, &dlen, e);
    if (rc) return rc;
    if (dlen > max_out)
        return err_set(e, MURAL_ERANGE, "zstage: declared %llu decoded bytes exceed the limit %zu",
                       (unsigned long long)dlen, max_out);
    void *p = mem_alloc(dlen ? (size_t)dlen : 1);
    if (!p) return err_set(e, MURAL_ENOMEM, "zstage: cannot allocate %llu bytes", (unsigned long long)dlen);
    rc = zstage_decode(buf, len, p, (size_t)dlen, out_len, e);
    if (rc) { mem_free(p); return rc; }
    *out = p;
    return 0;
}
