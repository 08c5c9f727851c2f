/* VTK sample loading (core/vtk.h): raw data through core/nrrd.h's box loader, everything
 * else through a forward-only byte reader stack (core/vtk_stream.c: the file, base64 text
 * over it, zlib blocks over either) from which only the box's rows are copied; ASCII
 * numbers are read one by one up to the box's last sample. */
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
        unsigned long long got = vtk_word(h, in->header_bytes, in->big_endian);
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
    s.r.read = s.b64 ? vtk_b_read : vtk_f_read;
    s.r.skip = s.b64 ? vtk_b_skip : vtk_f_skip;
    zsrc z;
    memset(&z, 0, sizeof z);
    const unsigned long long total = (unsigned long long)(es * nx * ny * in.dim[2]);
    if (in.layout == VTK_ZLIB || in.layout == VTK_B64_ZLIB) {
        rc = vtk_z_open(&z, &s.r, in.header_bytes, in.big_endian, total,
                    (unsigned long long)(s.b64 ? avail / 4 * 3 : avail), path, e);
        if (s.b64) vtk_b64_chunk(&s);
    } else if (in.layout == VTK_B64) {
        unsigned char h[8];
        rc = s.r.read(&s.r, h, (size_t)in.header_bytes);
        if (!rc && vtk_word(h, in.header_bytes, in.big_endian) != total)
            rc = err_set(e, MURAL_EFORMAT, "%s: expected a byte count of %llu starting the "
                         "base64 data, got %llu", path, total,
                         vtk_word(h, in.header_bytes, in.big_endian));
    }
    if (!rc) rc = box_alloc(out, &in, lo, hi, in.layout != VTK_ASCII, path, e);
    if (!rc) {
        if (in.layout == VTK_ASCII) rc = load_ascii(f, &in, out, path, e);
        else rc = copy_rows(z.cs ? &z.r : &s.r, &in, out);
        if (!rc && in.layout != VTK_ASCII) box_finish(out, &in);
        if (rc) volume_fini(out);
    }
    vtk_z_close(&z);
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
