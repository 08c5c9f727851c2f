/* PLY writer: one header, then the body in any of the three encodings through a 64 KiB
 * buffer.  Binary values are stored byte by byte in the requested order, so the output does not
 * depend on the host's byte order. */
#include "core/ply.h"
#include "core/mem.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

typedef struct { FILE *f; int fmt, bad; size_t n; char b[65536]; } wbuf;

static void wflush(wbuf *w)
{
    if (w->n && fwrite(w->b, 1, w->n, w->f) != w->n) w->bad = 1;
    w->n = 0;
}

static void wbytes(wbuf *w, const void *p, size_t n)
{
    if (w->n + n > sizeof w->b) wflush(w);
    memcpy(w->b + w->n, p, n);
    w->n += n;
}

/* Appends a 4-byte word (ascii: its decimal or %.9g text) and the separator sep. */
static void wword(wbuf *w, uint32_t u, int is_float, char sep)
{
    if (w->fmt == PLY_ASCII) {
        char t[48];
        int k;
        if (is_float) { float f; memcpy(&f, &u, 4); k = snprintf(t, sizeof t, "%.9g%c", f, sep); }
        else k = snprintf(t, sizeof t, "%lu%c", (unsigned long)u, sep);
        wbytes(w, t, (size_t)k);
        return;
    }
    uint8_t b[4];
    for (int i = 0; i < 4; i++)
        b[w->fmt == PLY_BINARY_LE ? i : 3 - i] = (uint8_t)(u >> (8 * i));
    wbytes(w, b, 4);
}

static void wbyte(wbuf *w, uint8_t v, char sep)
{
    if (w->fmt == PLY_ASCII) {
        char t[8];
        int k = snprintf(t, sizeof t, "%u%c", (unsigned)v, sep);
        wbytes(w, t, (size_t)k);
    } else {
        wbytes(w, &v, 1);
    }
}

static void wfloat(wbuf *w, float f, char sep)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    wword(w, u, 1, sep);
}

int ply_write(const char *path, const mesh *m, int format, mural_error *e)
{
    static const char *const fmts[] = { "ascii", "binary_little_endian", "binary_big_endian" };
    if (!path || !m || format < PLY_ASCII || format > PLY_BINARY_BE)
        return err_set(e, MURAL_EINVAL, "ply_write: bad argument");
    if (m->nverts > UINT32_MAX || (m->nverts && !m->pos) || (m->ntris && !m->tri))
        return err_set(e, MURAL_EINVAL, "ply_write: malformed mesh");
    for (size_t i = 0; i < 3 * m->ntris; i++)
        if (m->tri[i] >= m->nverts)
            return err_set(e, MURAL_EINVAL, "ply_write: triangle %zu has index %lu >= %zu",
                           i / 3, (unsigned long)m->tri[i], m->nverts);
    wbuf *w = mem_alloc(sizeof *w);
    if (!w) return err_set(e, MURAL_ENOMEM, "ply_write: out of memory");
    w->f = fopen(path, "wb");
    if (!w->f) {
        int rc = err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno));
        mem_free(w);
        return rc;
    }
    w->fmt = format; w->bad = 0; w->n = 0;
    char h[512];
    int k = snprintf(h, sizeof h, "ply\nformat %s 1.0\ncomment written by mural\n"
                     "element vertex %zu\nproperty float x\nproperty float y\nproperty float z\n"
                     "%s%selement face %zu\nproperty list uchar uint vertex_indices\nend_header\n",
                     fmts[format], m->nverts,
                     m->nrm ? "property float nx\nproperty float ny\nproperty float nz\n" : "",
                     m->col ? "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                              "property uchar alpha\n" : "",
                     m->ntris);
    wbytes(w, h, (size_t)k);
    for (size_t i = 0; i < m->nverts; i++) {
        int more = m->nrm || m->col;
        wfloat(w, m->pos[3 * i], ' ');
        wfloat(w, m->pos[3 * i + 1], ' ');
        wfloat(w, m->pos[3 * i + 2], more ? ' ' : '\n');
        if (m->nrm) {
            wfloat(w, m->nrm[3 * i], ' ');
            wfloat(w, m->nrm[3 * i + 1], ' ');
            wfloat(w, m->nrm[3 * i + 2], m->col ? ' ' : '\n');
        }
        if (m->col)
            for (int c = 0; c < 4; c++) wbyte(w, m->col[4 * i + (size_t)c], c < 3 ? ' ' : '\n');
    }
    for (size_t t = 0; t < m->ntris; t++) {
        wbyte(w, 3, ' ');
        for (int c = 0; c < 3; c++) wword(w, m->tri[3 * t + (size_t)c], 0, c < 2 ? ' ' : '\n');
    }
    wflush(w);
    int bad = w->bad;
    if (fclose(w->f) != 0) bad = 1;
    mem_free(w);
    if (bad) return err_set(e, MURAL_EIO, "%s: write failed: %s", path, strerror(errno));
    return 0;
}
