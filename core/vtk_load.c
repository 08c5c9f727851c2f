/* VTK sample loading (core/vtk.h): raw data through core/nrrd.h's box loader, everything
 * else through a forward-only byte reader stack - the file, base64 text over it, zlib
 * blocks over either - from which only the box's rows are copied; ASCII numbers are read
 * one by one up to the box's last sample. */
#include "core/vtk.h"
#include "core/vtk_int.h"
#include "core/mem.h"
#include "core/nrrd.h"

#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <zlib.h>

#define BLOCK_MAX (1ULL << 30)   /* largest zlib block accepted, bytes */

/* ---- byte readers ---- */

typedef struct rd rd;
struct rd {
    int (*read)(rd *r, unsigned char *dst, size_t n);
    int (*skip)(rd *r, unsigned long long n);
};

typedef struct fsrc {   /* the file from an offset, or base64 text there (b64) */
    rd            r;
    FILE         *f;
    long long     off, size;
    int           b64, npend, ipend;
    unsigned char pend[3];
    unsigned long long out;   /* decoded bytes so far (b64) */
    const char   *name;
    mural_error  *e;
} fsrc;

static int f_read(rd *r, unsigned char *dst, size_t n)
{
    fsrc *s = (fsrc *)r;
    if (fread(dst, 1, n, s->f) != n)
        return err_set(s->e, ferror(s->f) ? MURAL_EIO : MURAL_ETRUNC, "%s: expected %zu more "
                       "bytes at byte %lld, got end of file", s->name, n, s->off);
    s->off += (long long)n;
    return 0;
}

static int f_skip(rd *r, unsigned long long n)
{
    fsrc *s = (fsrc *)r;
    if (n > (unsigned long long)(s->size - s->off))
        return err_set(s->e, MURAL_ETRUNC, "%s: expected %llu more bytes at byte %lld, got end "
                       "of file", s->name, n, s->off);
    s->off += (long long)n;
    if (fseeko(s->f, (off_t)s->off, SEEK_SET) != 0)
        return err_set(s->e, MURAL_EIO, "%s: seek failed", s->name);
    return 0;
}

static int b64_value(int c)
{
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return c == '=' ? 64 : -1;
}

/* Decodes the next group of 4 characters (whitespace skipped) into s->pend. */
static int b64_quad(fsrc *s)
{
    int v[4], k = 0;
    while (k < 4) {
        int c = getc(s->f);
        if (c == EOF || c == '<')
            return err_set(s->e, MURAL_ETRUNC, "%s: expected more base64 data after %llu "
                           "decoded bytes, got %s at byte %lld", s->name, s->out,
                           c == EOF ? "end of file" : "'<'", s->off);
        s->off++;
        if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
        v[k] = b64_value(c);
        if (v[k] < 0 || (v[k] == 64 && k < 2) || (k == 3 && v[2] == 64 && v[3] != 64))
            return err_set(s->e, MURAL_EFORMAT, "%s: byte %lld: expected base64 data, got "
                           "0x%02x", s->name, s->off - 1, (unsigned)c);
        k++;
    }
    unsigned u = (unsigned)(v[0] << 18 | v[1] << 12 | (v[2] & 63) << 6 | (v[3] & 63));
    s->pend[0] = (unsigned char)(u >> 16);
    s->pend[1] = (unsigned char)(u >> 8);
    s->pend[2] = (unsigned char)u;
    s->npend = v[2] == 64 ? 1 : v[3] == 64 ? 2 : 3;
    s->ipend = 0;
    return 0;
}

static int b_read(rd *r, unsigned char *dst, size_t n)
{
    fsrc *s = (fsrc *)r;
    while (n > 0) {
        if (s->ipend == s->npend) {
            int rc = b64_quad(s);
            if (rc) return rc;
        }
        *dst++ = s->pend[s->ipend++];
        s->out++;
        n--;
    }
    return 0;
}

static int b_skip(rd *r, unsigned long long n)
{
    unsigned char tmp[256];
    while (n > 0) {
        size_t k = n > sizeof tmp ? sizeof tmp : (size_t)n;
        int rc = b_read(r, tmp, k);
        if (rc) return rc;
        n -= k;
    }
    return 0;
}

/* Starts a new base64 chunk (VTK encodes a compressed array's header and its blocks as two
 * chunks, each padded on its own): drops what is left of a padded quad. */
static void b64_chunk(fsrc *s)
{
    if (s->npend < 3) s->ipend = s->npend;
}

static unsigned long long word(const unsigned char *p, int nb, int big)
{
    unsigned long long u = 0;
    for (int i = 0; i < nb; i++) u |= (unsigned long long)p[big ? nb - 1 - i : i] << (8 * i);
    return u;
}

typedef struct zsrc {   /* VTK zlib blocks over another reader */
    rd                  r;
    rd                 *in;
    unsigned long long  nb, bs, last, *cs;
    unsigned long long  pos;          /* decoded position of the next byte to hand out */
    unsigned long long  have;         /* block held in `block`, or nb if none */
    unsigned long long  next_in;      /* block whose compressed bytes come next from `in` */
    unsigned char      *block, *cbuf;
    size_t              cmax;
    const char         *name;
    mural_error        *e;
} zsrc;

static int z_load(zsrc *z, unsigned long long b)
{
    int rc;
    for (; z->next_in < b; z->next_in++)   /* blocks wholly before: never inflated */
        if ((rc = z->in->skip(z->in, z->cs[z->next_in]))) return rc;
    if ((rc = z->in->read(z->in, z->cbuf, (size_t)z->cs[b]))) return rc;
    z->next_in = b + 1;
    unsigned long long want = b + 1 == z->nb ? z->last : z->bs;
    uLongf got = (uLongf)want;
    int zr = uncompress(z->block, &got, z->cbuf, (uLong)z->cs[b]);
    if (zr != Z_OK || got != want)
        return err_set(z->e, zr == Z_MEM_ERROR ? MURAL_ENOMEM : MURAL_EFORMAT, "%s: expected "
                       "zlib block %llu to inflate to %llu bytes, got %s", z->name, b, want,
                       zr == Z_OK ? "another size" : zr == Z_MEM_ERROR ? "out of memory"
                                                                       : "corrupt data");
    z->have = b;
    return 0;
}

static int z_read(rd *r, unsigned char *dst, size_t n)
{
    zsrc *z = (zsrc *)r;
    while (n > 0) {
        unsigned long long b = z->pos / z->bs, in = z->pos % z->bs;
        if (b >= z->nb) return err_set(z->e, MURAL_ETRUNC, "%s: expected more data than the "
                                       "zlib blocks hold", z->name);
        int rc;
        if (z->have != b && (rc = z_load(z, b))) return rc;
        unsigned long long len = (b + 1 == z->nb ? z->last : z->bs) - in;
        size_t k = len < n ? (size_t)len : n;
        memcpy(dst, z->block + in, k);
        dst += k;
        n -= k;
        z->pos += k;
    }
    return 0;
}

static int z_skip(rd *r, unsigned long long n)
{
    ((zsrc *)r)->pos += n;
    return 0;
}

/* Reads the block header ([count][size][last size][compressed sizes]) and checks it
 * against the grid's bytes and the bytes left (avail, in the reader's units) before
 * allocating the block buffers. */
static int z_open(zsrc *z, rd *in, int hb, int big, unsigned long long total,
                  unsigned long long avail, const char *name, mural_error *e)
{
    memset(z, 0, sizeof *z);
    z->r.read = z_read;
    z->r.skip = z_skip;
    z->in = in;
    z->name = name;
    z->e = e;
    unsigned char h[24];
    int rc = in->read(in, h, (size_t)(3 * hb));
    if (rc) return rc;
    z->nb = word(h, hb, big);
    z->bs = word(h + hb, hb, big);
    z->last = word(h + 2 * hb, hb, big);
    if (z->last == 0) z->last = z->bs;
    if (z->nb == 0 || z->bs == 0 || z->bs > BLOCK_MAX || z->last > z->bs ||
        z->nb > total || z->nb > avail / (unsigned long long)hb ||
        (z->nb - 1) * z->bs + z->last != total)
        return err_set(e, MURAL_EFORMAT, "%s: expected zlib blocks holding the grid's %llu "
                       "bytes, got %llu blocks of %llu (last %llu)", name, total, z->nb,
                       z->bs, z->last);
    z->cs = mem_alloc_array((size_t)z->nb, sizeof *z->cs);
    if (!z->cs) return err_set(e, MURAL_ENOMEM, "%s: out of memory", name);
    unsigned long long sum = 0;
    for (unsigned long long b = 0; b < z->nb; b++) {
        if ((rc = in->read(in, h, (size_t)hb))) return rc;
        z->cs[b] = word(h, hb, big);
        sum += z->cs[b];
        if (z->cs[b] == 0 || z->cs[b] > compressBound((uLong)z->bs) || sum > avail)
            return err_set(e, z->cs[b] == 0 || sum <= avail ? MURAL_EFORMAT : MURAL_ETRUNC,
                           "%s: expected compressed block sizes that fit the data, got %llu "
                           "for block %llu", name, z->cs[b], b);
        if (z->cs[b] > z->cmax) z->cmax = (size_t)z->cs[b];
    }
    z->have = z->nb;
    z->block = mem_alloc((size_t)z->bs);
    z->cbuf = mem_alloc(z->cmax);
    if (!z->block || !z->cbuf) return err_set(e, MURAL_ENOMEM, "%s: out of memory", name);
    return 0;
}

static void z_close(zsrc *z)
{
    mem_free(z->cs);
    mem_free(z->block);
    mem_free(z->cbuf);
}

/* ---- boxes ---- */

/* wide: room to read the stored samples packed (then box_finish narrows) */
static int box_alloc(volume *out, const vtk_info *in, const int lo[3], const int hi[3],
                     int wide, const char *name, mural_error *e)
{
    int r = volume_init(out, in->dim, lo, hi, in->type);
    size_t es = sample_size(in->stored), ls = volume_type_size(in->type);
    if (r == 0 && wide && es > ls) {
        void *w = mem_realloc(out->data, volume_bytes(out) / ls * es);
        if (w) out->data = w;
        else r = MURAL_ENOMEM;
    }
    if (r) {
        volume_fini(out);
        return err_set(e, r, "%s: cannot hold box of %d x %d x %d samples (%s)", name,
                       hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], err_str(r));
    }
    for (int a = 0; a < 3; a++) {
        out->spacing[a] = in->spacing[a];
        out->origin[a] = in->origin[a];
    }
    return 0;
}

static void box_finish(volume *out, const vtk_info *in)
{
    size_t ls = volume_type_size(in->type), n = volume_bytes(out) / ls;
    sample_convert(out->data, n, in->stored, in->big_endian);
    if (sample_size(in->stored) > ls) {
        void *s = mem_realloc(out->data, volume_bytes(out));
        if (s) out->data = s;
    }
}

/* Copies the box's rows (stored bytes, packed) from r, front to back. */
static int copy_rows(rd *r, const vtk_info *in, volume *out)
{
    const unsigned long long es = sample_size(in->stored), nx = (unsigned long long)in->dim[0],
                             ny = (unsigned long long)in->dim[1];
    const size_t bx = (size_t)((unsigned long long)(out->hi[0] - out->lo[0]) * es);
    unsigned char *dst = out->data;
    unsigned long long cur = 0;
    for (int k = out->lo[2]; k < out->hi[2]; k++)
        for (int j = out->lo[1]; j < out->hi[1]; j++) {
            unsigned long long off = (((unsigned long long)k * ny + (unsigned long long)j) * nx +
                                      (unsigned long long)out->lo[0]) * es;
            int rc = r->skip(r, off - cur);
            if (!rc) rc = r->read(r, dst, bx);
            if (rc) return rc;
            dst += bx;
            cur = off + bx;
        }
    return 0;
}

/* ASCII numbers: sample n of the grid is the n-th number from in->offset. */
static int load_ascii(FILE *f, const vtk_info *in, volume *out, const char *name, mural_error *e)
{
    const long long nx = in->dim[0], ny = in->dim[1];
    const long long last = ((long long)(out->hi[2] - 1) * ny + (out->hi[1] - 1)) * nx +
                           out->hi[0] - 1;
    unsigned long line = in->line;
    long long i = 0, j = 0, k = 0;
    char tok[80];
    for (long long n = 0; n <= last; n++) {
        int c, len = 0;
        while ((c = getc(f)) == ' ' || c == '\t' || c == '\r' || c == '\n')
            if (c == '\n') line++;
        const unsigned long tl = line;   /* the token's line */
        while (c != EOF && c != ' ' && c != '\t' && c != '\r' && c != '\n' && c != '<') {
            if (len + 1 < (int)sizeof tok) tok[len++] = (char)c;
            else len = (int)sizeof tok;   /* too long: never a valid number */
            c = getc(f);
        }
        if (c == '\n') line++;
        if (len == 0)
            return err_set(e, MURAL_ETRUNC, "%s:%lu: expected sample %lld of %lld, got %s",
                           name, line, n, (long long)in->dim[0] * in->dim[1] * in->dim[2],
                           c == '<' ? "the end of the DataArray" : "end of file");
        if (c == '<') ungetc(c, f);
        int inside = i >= out->lo[0] && i < out->hi[0] && j >= out->lo[1] && j < out->hi[1] &&
                     k >= out->lo[2] && k < out->hi[2];
        if (inside) {
            if (len >= (int)sizeof tok) tok[sizeof tok - 1] = 0;
            else tok[len] = 0;
            char *end;
            errno = 0;
            double d = in->stored == SMP_F32 ? (double)strtof(tok, &end) : strtod(tok, &end);
            int ok = len < (int)sizeof tok && end != tok && *end == 0;
            if (ok && in->stored == SMP_F64 && errno == ERANGE) ok = fabs(d) < 1;   /* underflow */
            if (ok && in->stored == SMP_F32 && errno == ERANGE) ok = fabs(d) < 1;
            if (ok && in->stored != SMP_F32 && in->stored != SMP_F64) {
                static const double lim[SMP_COUNT][2] = {
                    [SMP_U8] = { 0, 255 }, [SMP_I8] = { -128, 127 }, [SMP_U16] = { 0, 65535 },
                    [SMP_I16] = { -32768, 32767 }, [SMP_U32] = { 0, 4294967295.0 },
                    [SMP_I32] = { -2147483648.0, 2147483647.0 } };
                ok = d == floor(d) && d >= lim[in->stored][0] && d <= lim[in->stored][1];
            }
            if (!ok)
                return err_set(e, MURAL_EFORMAT, "%s:%lu: expected a %s value (sample %lld), "
                               "got '%.40s'", name, tl, sample_name(in->stored), n, tok);
            float fv = fabs(d) > FLT_MAX ? (d > 0 ? INFINITY : -INFINITY)
                                                        : (float)d;   /* as sample_convert */
            volume_set(out, (int)i, (int)j, (int)k, fv);
        }
        if (++i == nx) { i = 0; if (++j == ny) { j = 0; k++; } }
    }
    return 0;
}

/* ---- entry ---- */

static int load_raw(const char *path, const vtk_info *in, const int lo[3], const int hi[3],
                    FILE *f, long long size, volume *out, mural_error *e)
{
    nrrd_info ni;
    memset(&ni, 0, sizeof ni);
    const unsigned long long total = (unsigned long long)sample_size(in->stored) *
        (unsigned long long)in->dim[0] * (unsigned long long)in->dim[1] *
        (unsigned long long)in->dim[2];
    long long off = in->offset;
    if (in->xml) {   /* appended raw: a header word with the byte count first */
        unsigned char h[8];
        if (off > size - in->header_bytes || fseeko(f, (off_t)off, SEEK_SET) != 0 ||
            fread(h, 1, (size_t)in->header_bytes, f) != (size_t)in->header_bytes)
            return err_set(e, MURAL_ETRUNC, "%s: expected the appended data's byte count at "
                           "byte %lld, got end of file", path, off);
        unsigned long long got = word(h, in->header_bytes, in->big_endian);
        if (got != total)
            return err_set(e, MURAL_EFORMAT, "%s: byte %lld: expected the array's %llu bytes, "
                           "got a count of %llu", path, off, total, got);
        off += in->header_bytes;
    }
    for (int a = 0; a < 3; a++) {
        ni.dim[a] = in->dim[a];
        ni.spacing[a] = in->spacing[a];
        ni.origin[a] = in->origin[a];
    }
    ni.type = in->type;
    ni.stored = in->stored;
    ni.big_endian = in->big_endian;
    ni.data_offset = (size_t)off;
    ni.version = 4;
    return nrrd_load_info_box(path, &ni, lo, hi, out, e);
}

static int load_box(const char *path, const vtk_info *inp, const int lo[3], const int hi[3],
                    volume *out, mural_error *e)
{
    const vtk_info in = *inp;
    int rc = 0;
    for (int a = 0; a < 3; a++)
        if (lo[a] < 0 || hi[a] > in.dim[a] || lo[a] >= hi[a])
            return err_set(e, MURAL_EINVAL, "%s: expected a box inside %d x %d x %d, got axis "
                           "%d [%d, %d)", path, in.dim[0], in.dim[1], in.dim[2], a, lo[a], hi[a]);
    FILE *f = fopen(path, "rb");
    struct stat st;
    if (!f) return err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno));
    if (fstat(fileno(f), &st) != 0) {
        fclose(f);
        return err_set(e, MURAL_EIO, "%s: fstat failed", path);
    }
    const long long size = (long long)st.st_size, es = (long long)sample_size(in.stored);
    const long long nx = in.dim[0], ny = in.dim[1];
    /* bytes (decoded) up to the end of the box's last row */
    const long long need = (((long long)(hi[2] - 1) * ny + (hi[1] - 1)) * nx + hi[0]) * es;
    const long long avail = size - in.offset;
    if (in.layout == VTK_RAW) {
        rc = load_raw(path, &in, lo, hi, f, size, out, e);
        fclose(f);
        return rc;
    }
    if (avail < 0 || (in.layout == VTK_ASCII && avail < 2 * (need / es) - 1) ||
        (in.layout == VTK_B64 && avail / 4 * 3 < need))
        rc = err_set(e, MURAL_ETRUNC, "%s: expected data for %lld samples from byte %lld, got "
                     "a file of %lld bytes", path, need / es, in.offset, size);
    if (!rc && fseeko(f, (off_t)in.offset, SEEK_SET) != 0)
        rc = err_set(e, MURAL_EIO, "%s: seek failed", path);
    if (rc) {
        fclose(f);
        return rc;
    }
    fsrc s;
    memset(&s, 0, sizeof s);
    s.f = f;
    s.off = in.offset;
    s.size = size;
    s.name = path;
    s.e = e;
    s.b64 = in.layout == VTK_B64 || in.layout == VTK_B64_ZLIB;
    s.r.read = s.b64 ? b_read : f_read;
    s.r.skip = s.b64 ? b_skip : f_skip;
    zsrc z;
    memset(&z, 0, sizeof z);
    const unsigned long long total = (unsigned long long)(es * nx * ny * in.dim[2]);
    if (in.layout == VTK_ZLIB || in.layout == VTK_B64_ZLIB) {
        rc = z_open(&z, &s.r, in.header_bytes, in.big_endian, total,
                    (unsigned long long)(s.b64 ? avail / 4 * 3 : avail), path, e);
        if (s.b64) b64_chunk(&s);
    } else if (in.layout == VTK_B64) {
        unsigned char h[8];
        rc = s.r.read(&s.r, h, (size_t)in.header_bytes);
        if (!rc && word(h, in.header_bytes, in.big_endian) != total)
            rc = err_set(e, MURAL_EFORMAT, "%s: expected a byte count of %llu starting the "
                         "base64 data, got %llu", path, total,
                         word(h, in.header_bytes, in.big_endian));
    }
    if (!rc) rc = box_alloc(out, &in, lo, hi, in.layout != VTK_ASCII, path, e);
    if (!rc) {
        if (in.layout == VTK_ASCII) rc = load_ascii(f, &in, out, path, e);
        else rc = copy_rows(z.cs ? &z.r : &s.r, &in, out);
        if (!rc && in.layout != VTK_ASCII) box_finish(out, &in);
        if (rc) volume_fini(out);
    }
    z_close(&z);
    fclose(f);
    return rc;
}

int vtk_load_box(const char *path, const int lo[3], const int hi[3], volume *out,
                 mural_error *e)
{
    memset(out, 0, sizeof *out);
    vtk_info in;
    int rc = vtk_read_info(path, &in, e);
    return rc ? rc : load_box(path, &in, lo, hi, out, e);
}

int vtk_load(const char *path, volume *out, mural_error *e)
{
    vtk_info in;
    memset(out, 0, sizeof *out);
    int rc = vtk_read_info(path, &in, e);
    const int lo[3] = { 0, 0, 0 };
    return rc ? rc : load_box(path, &in, lo, in.dim, out, e);
}
