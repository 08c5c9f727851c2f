/* VTK legacy STRUCTURED_POINTS headers, the checks both VTK flavours share, and the
 * dispatch of vtk_read_info by the file's first bytes (core/vtk.h). */
#include "core/vtk.h"
#include "core/vtk_int.h"
#include "core/mem.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

sample_type vtk_type_name(const char *s)
{
    static const struct { const char *name; sample_type t; } names[] = {
        { "unsigned_char", SMP_U8 }, { "char", SMP_I8 }, { "signed_char", SMP_I8 },
        { "unsigned_short", SMP_U16 }, { "short", SMP_I16 }, { "unsigned_int", SMP_U32 },
        { "int", SMP_I32 }, { "float", SMP_F32 }, { "double", SMP_F64 },
        { "vtktypeuint8", SMP_U8 }, { "vtktypeint8", SMP_I8 }, { "vtktypeuint16", SMP_U16 },
        { "vtktypeint16", SMP_I16 }, { "vtktypeuint32", SMP_U32 }, { "vtktypeint32", SMP_I32 },
        { "vtktypefloat32", SMP_F32 }, { "vtktypefloat64", SMP_F64 },
        { "UInt8", SMP_U8 }, { "Int8", SMP_I8 }, { "UInt16", SMP_U16 }, { "Int16", SMP_I16 },
        { "UInt32", SMP_U32 }, { "Int32", SMP_I32 }, { "Float32", SMP_F32 },
        { "Float64", SMP_F64 },
    };
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (!strcmp(s, names[i].name)) return names[i].t;
    return SMP_NONE;
}

int vtk_check_grid(vtk_info *o, const char *name, unsigned long line, mural_error *e)
{
    long long n = 1;
    for (int a = 0; a < 3; a++) {
        if (o->dim[a] < 1 || o->dim[a] > VOLUME_MAX_DIM)
            return err_set(e, o->dim[a] < 1 ? MURAL_EFORMAT : MURAL_ERANGE, "%s:%lu: expected "
                           "dimensions 1..%d, got %d on axis %d", name, line, VOLUME_MAX_DIM,
                           o->dim[a], a);
        n *= o->dim[a];
        if (!(o->spacing[a] > 0) || !isfinite(o->spacing[a]))
            return err_set(e, MURAL_EUNSUP, "%s:%lu: expected spacings > 0, got %g on axis %d",
                           name, line, o->spacing[a], a);
        if (!isfinite(o->origin[a]))
            return err_set(e, MURAL_EFORMAT, "%s:%lu: expected a finite origin", name, line);
    }
    size_t es = sample_size(o->stored), ls = volume_type_size(sample_vol_type(o->stored));
    if (ls > es) es = ls;
    if (n > VOLUME_MAX_BYTES / (long long)es)
        return err_set(e, MURAL_ERANGE, "%s:%lu: expected at most %lld bytes of samples, got "
                       "%d x %d x %d samples of %zu bytes", name, line,
                       (long long)VOLUME_MAX_BYTES, o->dim[0], o->dim[1], o->dim[2], es);
    o->type = sample_vol_type(o->stored);
    return 0;
}

/* ---- legacy header ---- */

typedef struct lh {
    const char *b;
    size_t len, pos;
    unsigned long line;
    const char *name;
    mural_error *e;
    char l[512];
} lh;

/* The next line into h->l (without its end); 0 at the end of the buffer. */
static int line(lh *h)
{
    if (h->pos >= h->len) return 0;
    const char *nl = memchr(h->b + h->pos, '\n', h->len - h->pos);
    size_t end = nl ? (size_t)(nl - h->b) : h->len, n = end - h->pos;
    h->line++;
    size_t k = n < sizeof h->l - 1 ? n : sizeof h->l - 1;
    memcpy(h->l, h->b + h->pos, k);
    h->l[k] = 0;
    if (k && h->l[k - 1] == '\r') h->l[k - 1] = 0;
    for (size_t i = 0; i < k; i++)
        if (h->l[i] == 0) h->l[i] = 1;   /* a NUL byte: never a valid keyword */
    h->pos = nl ? end + 1 : h->len;
    return nl ? 1 : 2;                   /* 2: the last line had no newline */
}

static int bad(lh *h, int code, const char *what)
{
    return err_set(h->e, code, "%s:%lu: expected %s, got '%.60s'", h->name, h->line, what, h->l);
}

/* A non-blank line (skipping blank ones); ETRUNC at the end. */
static int content(lh *h, const char *what)
{
    for (;;) {
        if (!line(h))
            return err_set(h->e, MURAL_ETRUNC, "%s:%lu: expected %s, got end of file", h->name,
                           h->line, what);
        const char *p = h->l;
        while (isspace((unsigned char)*p)) p++;
        if (*p) return 0;
    }
}

static int nums(const char *s, int n, double *out)
{
    for (int i = 0; i < n; i++) {
        char *end;
        errno = 0;
        out[i] = strtod(s, &end);
        if (end == s || errno == ERANGE || !isfinite(out[i])) return -1;
        s = end;
    }
    while (isspace((unsigned char)*s)) s++;
    return *s ? -1 : 0;
}

/* The keyword at the start of h->l (upper-cased into kw) and the rest after it. */
static const char *keyword(lh *h, char *kw, size_t cap)
{
    const char *p = h->l;
    while (isspace((unsigned char)*p)) p++;
    size_t n = 0;
    while (*p && !isspace((unsigned char)*p)) {
        if (n + 1 < cap) kw[n++] = (char)toupper((unsigned char)*p);
        p++;
    }
    kw[n] = 0;
    return p;
}

int vtk_parse_legacy(const char *buf, size_t len, const char *name, vtk_info *o, mural_error *e)
{
    memset(o, 0, sizeof *o);
    lh h = { buf, len, 0, 0, name ? name : "vtk", e, { 0 } };
    int r;
    for (int a = 0; a < 3; a++) o->spacing[a] = 1.0;
    o->big_endian = 1;
    if (!line(&h) || strncmp(h.l, "# vtk DataFile Version", 22) != 0)
        return bad(&h, MURAL_EFORMAT, "'# vtk DataFile Version ...' on line 1");
    if (!line(&h))
        return err_set(e, MURAL_ETRUNC, "%s:1: expected a title line, got end of file", h.name);
    if ((r = content(&h, "ASCII or BINARY"))) return r;
    char kw[32];
    const char *rest = keyword(&h, kw, sizeof kw);
    while (isspace((unsigned char)*rest)) rest++;
    if (*rest || (strcmp(kw, "ASCII") && strcmp(kw, "BINARY")))
        return bad(&h, MURAL_EFORMAT, "ASCII or BINARY");
    o->layout = !strcmp(kw, "ASCII") ? VTK_ASCII : VTK_RAW;
    if ((r = content(&h, "DATASET STRUCTURED_POINTS"))) return r;
    rest = keyword(&h, kw, sizeof kw);
    if (strcmp(kw, "DATASET")) return bad(&h, MURAL_EFORMAT, "DATASET");
    {
        char ds[40];
        if (sscanf(rest, " %39s", ds) != 1) return bad(&h, MURAL_EFORMAT, "a dataset type");
        if (strcmp(ds, "STRUCTURED_POINTS"))
            return bad(&h, MURAL_EUNSUP, "DATASET STRUCTURED_POINTS (image data; other "
                       "datasets unsupported)");
    }
    int seen_dim = 0, seen_sp = 0, seen_org = 0;
    double dims[3] = { 0, 0, 0 };
    long long npoints = -1;
    for (;;) {
        if ((r = content(&h, "DIMENSIONS, SPACING, ORIGIN or POINT_DATA"))) return r;
        rest = keyword(&h, kw, sizeof kw);
        double v[3];
        if (!strcmp(kw, "DIMENSIONS")) {
            if (seen_dim++ || nums(rest, 3, v) ||
                v[0] != floor(v[0]) || v[1] != floor(v[1]) || v[2] != floor(v[2]) ||
                v[0] < 1 || v[1] < 1 || v[2] < 1 || v[0] > 1e9 || v[1] > 1e9 || v[2] > 1e9)
                return bad(&h, MURAL_EFORMAT, "DIMENSIONS with three integers >= 1, once");
            memcpy(dims, v, sizeof dims);
            for (int a = 0; a < 3; a++) o->dim[a] = v[a] > VOLUME_MAX_DIM ? VOLUME_MAX_DIM + 1
                                                                           : (int)v[a];
        } else if (!strcmp(kw, "SPACING") || !strcmp(kw, "ASPECT_RATIO")) {
            if (seen_sp++ || nums(rest, 3, v))
                return bad(&h, MURAL_EFORMAT, "SPACING with three numbers, once");
            if (!(v[0] > 0 && v[1] > 0 && v[2] > 0))
                return bad(&h, MURAL_EUNSUP, "SPACING with three numbers > 0 (mirrored grids "
                           "unsupported)");
            memcpy(o->spacing, v, sizeof v);
        } else if (!strcmp(kw, "ORIGIN")) {
            if (seen_org++ || nums(rest, 3, v))
                return bad(&h, MURAL_EFORMAT, "ORIGIN with three numbers, once");
            memcpy(o->origin, v, sizeof v);
        } else if (!strcmp(kw, "POINT_DATA")) {
            if (nums(rest, 1, v) || v[0] != floor(v[0]) || v[0] < 1 || v[0] > 1e18)
                return bad(&h, MURAL_EFORMAT, "POINT_DATA with a point count");
            npoints = (long long)v[0];
            break;
        } else if (!strcmp(kw, "CELL_DATA") || !strcmp(kw, "FIELD")) {
            return bad(&h, MURAL_EUNSUP, "POINT_DATA (cell and field data unsupported)");
        } else {
            return bad(&h, MURAL_EFORMAT, "DIMENSIONS, SPACING, ORIGIN or POINT_DATA");
        }
    }
    if (!seen_dim)
        return err_set(e, MURAL_EFORMAT, "%s:%lu: expected DIMENSIONS before POINT_DATA",
                       h.name, h.line);
    unsigned long grid_line = h.line;
    if (dims[0] * dims[1] * dims[2] != (double)npoints)
        return bad(&h, MURAL_EFORMAT, "POINT_DATA equal to the product of DIMENSIONS");
    if ((r = content(&h, "SCALARS name type"))) return r;
    rest = keyword(&h, kw, sizeof kw);
    if (strcmp(kw, "SCALARS"))
        return bad(&h, strcmp(kw, "VECTORS") && strcmp(kw, "COLOR_SCALARS") &&
                       strcmp(kw, "NORMALS") && strcmp(kw, "TENSORS") && strcmp(kw, "FIELD")
                       ? MURAL_EFORMAT : MURAL_EUNSUP, "SCALARS (the only attribute read)");
    char sname[256], stype[64];
    int ncomp = 1, got = sscanf(rest, " %255s %63s %d", sname, stype, &ncomp);
    if (got < 2) return bad(&h, MURAL_EFORMAT, "SCALARS name type [components]");
    if (got == 3 && ncomp != 1) return bad(&h, MURAL_EUNSUP, "one component");
    o->stored = vtk_type_name(stype);
    if (o->stored == SMP_NONE)
        return bad(&h, strcmp(stype, "bit") && strcmp(stype, "long") &&
                       strcmp(stype, "unsigned_long") && strncmp(stype, "vtktype", 7)
                       ? MURAL_EFORMAT : MURAL_EUNSUP,
                   "a scalar type char, unsigned_char, short, unsigned_short, int, "
                   "unsigned_int, float or double");
    if ((r = content(&h, "LOOKUP_TABLE name"))) return r;
    rest = keyword(&h, kw, sizeof kw);
    if (strcmp(kw, "LOOKUP_TABLE")) return bad(&h, MURAL_EFORMAT, "LOOKUP_TABLE name");
    if (h.pos >= h.len && o->layout == VTK_RAW && buf[len - 1] != '\n')
        return err_set(e, MURAL_ETRUNC, "%s:%lu: expected the samples after LOOKUP_TABLE, got "
                       "end of file", h.name, h.line);
    o->offset = (long long)h.pos;
    o->line = h.line + 1;
    return vtk_check_grid(o, h.name, grid_line, e);
}

/* ---- reading a header from a file ---- */

int vtk_read_info(const char *path, vtk_info *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    FILE *f = fopen(path, "rb");
    if (!f) return err_set(e, errno == ENOENT ? MURAL_ENOENT : MURAL_EIO, "%s: %s", path,
                           strerror(errno));
    char *buf = mem_alloc(VTK_HEADER_MAX);
    if (!buf) {
        fclose(f);
        return err_set(e, MURAL_ENOMEM, "%s: out of memory", path);
    }
    size_t n = fread(buf, 1, VTK_HEADER_MAX, f);
    int rc = ferror(f) ? err_set(e, MURAL_EIO, "%s: read failed", path) : 0;
    fclose(f);
    if (!rc) {
        if (n >= 5 && !memcmp(buf, "# vtk", 5)) rc = vtk_parse_legacy(buf, n, path, out, e);
        else rc = vtk_parse_xml(buf, n, path, out, e);
        /* a header cut by the read limit rather than the file */
        if (rc == MURAL_ETRUNC && n == VTK_HEADER_MAX)
            rc = err_set(e, MURAL_ERANGE, "%s: expected a header under %d bytes", path,
                         VTK_HEADER_MAX);
    }
    mem_free(buf);
    return rc;
}
