/* The forward-only byte readers of the VTK loader (core/vtk_int.h): a file from an offset,
 * base64 text over a file, and VTK's zlib blocks over either, inflating only the blocks a
 * read reaches. */
#include "core/vtk_int.h"
#include "core/mem.h"

#include <stdio.h>
#include <string.h>
#include <zlib.h>

#define BLOCK_MAX (1ULL << 30)   /* largest zlib block accepted, bytes */


int vtk_f_read(rd *r, unsigned char *dst, size_t n)
{
    fsrc *s = (fsrc *)r;
    if (fread(dst, 1, n, s->f) != n)
        return err_set(s->e, ferror(s->f) ? MURAL_EIO : MURAL_ETRUNC, "%s: expected %zu more "
                       "bytes at byte %lld, got end of file", s->name, n, s->off);
    s->off += (long long)n;
    return 0;
}

int vtk_f_skip(rd *r, unsigned long long n)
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

int vtk_b_read(rd *r, unsigned char *dst, size_t n)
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

int vtk_b_skip(rd *r, unsigned long long n)
{
    unsigned char tmp[256];
    while (n > 0) {
        size_t k = n > sizeof tmp ? sizeof tmp : (size_t)n;
        int rc = vtk_b_read(r, tmp, k);
        if (rc) return rc;
        n -= k;
    }
    return 0;
}

/* Starts a new base64 chunk (VTK encodes a compressed array's header and its blocks as two
 * chunks, each padded on its own): drops what is left of a padded quad. */
void vtk_b64_chunk(fsrc *s)
{
    if (s->npend < 3) s->ipend = s->npend;
}

unsigned long long vtk_word(const unsigned char *p, int nb, int big)
{
    unsigned long long u = 0;
    for (int i = 0; i < nb; i++) u |= (unsigned long long)p[big ? nb - 1 - i : i] << (8 * i);
    return u;
}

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
int vtk_z_open(zsrc *z, rd *in, int hb, int big, unsigned long long total,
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
    z->nb = vtk_word(h, hb, big);
    z->bs = vtk_word(h + hb, hb, big);
    z->last = vtk_word(h + 2 * hb, hb, big);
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
        z->cs[b] = vtk_word(h, hb, big);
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

void vtk_z_close(zsrc *z)
{
    mem_free(z->cs);
    mem_free(z->block);
    mem_free(z->cbuf);
}

