/* The XML part of a .vti (VTK ImageData) file (core/vtk.h): a scanner for the few tags and
 * attributes ImageData needs.  It reads tags in order, never the data: inline data is found
 * by its offset, appended data by the "_" after <AppendedData encoding="raw">. */
#include "core/vtk.h"
#include "core/vtk_int.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct xs {
    const char *b;
    size_t len, pos;
    const char *name;
    mural_error *e;
    char tag[64];              /* name of the current tag ("/Piece" for a closing one) */
    size_t attr, attr_end;     /* its attribute text */
    int empty;                 /* ends in "/>" */
} xs;

static unsigned long line_at(const xs *x, size_t pos)
{
    unsigned long n = 1;
    for (size_t i = 0; i < pos && i < x->len; i++) n += x->b[i] == '\n';
    return n;
}

static int bad(xs *x, int code, const char *what, const char *got)
{
    return err_set(x->e, code, "%s:%lu: expected %s, got %.60s", x->name, line_at(x, x->pos),
                   what, got);
}

/* Advances to the next tag (skipping text, comments, <?...?> declarations); 0 at the end. */
static int next_tag(xs *x)
{
    for (;;) {
        const char *lt = x->pos < x->len ? memchr(x->b + x->pos, '<', x->len - x->pos) : NULL;
        if (!lt) return 0;
        x->pos = (size_t)(lt - x->b);
        if (x->len - x->pos >= 4 && !memcmp(lt, "<!--", 4)) {
            size_t i = x->pos + 4;
            while (i + 3 <= x->len && memcmp(x->b + i, "-->", 3)) i++;
            if (i + 3 > x->len) return 0;
            x->pos = i + 3;
            continue;
        }
        size_t i = x->pos + 1, n = 0;
        while (i < x->len && (isalnum((unsigned char)x->b[i]) || x->b[i] == '/' ||
                              x->b[i] == '?' || x->b[i] == '_' || x->b[i] == '!')) {
            if (n + 1 < sizeof x->tag) x->tag[n++] = x->b[i];
            i++;
        }
        x->tag[n] = 0;
        /* the end of the tag: the first '>' outside quotes */
        char q = 0;
        size_t a = i;
        for (; i < x->len; i++) {
            char c = x->b[i];
            if (q) { if (c == q) q = 0; }
            else if (c == '"' || c == '\'') q = c;
            else if (c == '>') break;
        }
        if (i >= x->len) return 0;
        x->attr = a;
        x->attr_end = i;
        x->empty = i > a && x->b[i - 1] == '/';
        x->pos = i + 1;
        if (x->tag[0] == '?' || x->tag[0] == '!') continue;
        return 1;
    }
}

/* The value of attribute `key` of the current tag into out (cap bytes); 0 if absent, -1 if
 * too long. */
static int attr(const xs *x, const char *key, char *out, size_t cap)
{
    size_t kl = strlen(key), i = x->attr;
    out[0] = 0;
    while (i < x->attr_end) {
        while (i < x->attr_end && isspace((unsigned char)x->b[i])) i++;
        size_t k0 = i;
        while (i < x->attr_end && x->b[i] != '=' && !isspace((unsigned char)x->b[i])) i++;
        size_t k1 = i;
        while (i < x->attr_end && isspace((unsigned char)x->b[i])) i++;
        if (i >= x->attr_end || x->b[i] != '=') { i++; continue; }
        i++;
        while (i < x->attr_end && isspace((unsigned char)x->b[i])) i++;
        if (i >= x->attr_end || (x->b[i] != '"' && x->b[i] != '\'')) return 0;
        char q = x->b[i++];
        size_t v0 = i;
        while (i < x->attr_end && x->b[i] != q) i++;
        size_t v1 = i++;
        if (k1 - k0 == kl && !memcmp(x->b + k0, key, kl)) {
            if (v1 - v0 + 1 > cap) return -1;
            memcpy(out, x->b + v0, v1 - v0);
            out[v1 - v0] = 0;
            return 1;
        }
    }
    return 0;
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

static int extent(xs *x, const char *key, long long ext[6])
{
    char v[256];
    double d[6];
    int r = attr(x, key, v, sizeof v);
    if (r <= 0 || nums(v, 6, d)) return bad(x, MURAL_EFORMAT, "an extent of 6 integers", key);
    for (int i = 0; i < 6; i++) {
        if (d[i] != floor(d[i]) || fabs(d[i]) > 1e15)
            return bad(x, MURAL_EFORMAT, "an extent of 6 integers", v);
        ext[i] = (long long)d[i];
    }
    for (int a = 0; a < 3; a++)
        if (ext[2 * a + 1] < ext[2 * a])
            return bad(x, MURAL_EFORMAT, "an extent with lo <= hi on each axis", v);
    return 0;
}

int vtk_parse_xml(const char *buf, size_t len, const char *name, vtk_info *o, mural_error *e)
{
    memset(o, 0, sizeof *o);
    xs x = { buf, len, 0, name ? name : "vti", e, { 0 }, 0, 0, 0 };
    char v[256] = "", want[256] = "";
    int rc, compressed = 0, in_point = 0, found = 0, appended = 0;
    long long ext[6], aoff = 0;
    unsigned long grid_line = 1;
    o->xml = 1;
    o->header_bytes = 4;
    for (int a = 0; a < 3; a++) o->spacing[a] = 1.0;
    if (!next_tag(&x) || strcmp(x.tag, "VTKFile"))
        return bad(&x, MURAL_EFORMAT, "<VTKFile> (a .vti file)", x.tag[0] ? x.tag : "no tag");
    if (attr(&x, "type", v, sizeof v) <= 0 || strcmp(v, "ImageData"))
        return bad(&x, MURAL_EUNSUP, "VTKFile type=\"ImageData\"", v);
    if (attr(&x, "byte_order", v, sizeof v) > 0) {
        if (!strcmp(v, "BigEndian")) o->big_endian = 1;
        else if (strcmp(v, "LittleEndian")) return bad(&x, MURAL_EFORMAT, "byte_order "
                                                       "LittleEndian or BigEndian", v);
    }
    if (attr(&x, "header_type", v, sizeof v) > 0) {
        if (!strcmp(v, "UInt64")) o->header_bytes = 8;
        else if (strcmp(v, "UInt32")) return bad(&x, MURAL_EUNSUP, "header_type UInt32 or UInt64", v);
    }
    if (attr(&x, "compressor", v, sizeof v) > 0) {
        if (strcmp(v, "vtkZLibDataCompressor"))
            return bad(&x, MURAL_EUNSUP, "compressor vtkZLibDataCompressor (or none)", v);
        compressed = 1;
    }
    if (!next_tag(&x) || strcmp(x.tag, "ImageData"))
        return bad(&x, MURAL_EFORMAT, "<ImageData>", x.tag);
    grid_line = line_at(&x, x.pos);
    if ((rc = extent(&x, "WholeExtent", ext))) return rc;
    for (int a = 0; a < 3; a++) {
        long long d = ext[2 * a + 1] - ext[2 * a] + 1;
        o->dim[a] = d > VOLUME_MAX_DIM ? VOLUME_MAX_DIM + 1 : (int)d;
    }
    double d3[3];
    if (attr(&x, "Origin", v, sizeof v) > 0) {
        if (nums(v, 3, d3)) return bad(&x, MURAL_EFORMAT, "Origin with three numbers", v);
        memcpy(o->origin, d3, sizeof d3);
    }
    if (attr(&x, "Spacing", v, sizeof v) > 0) {
        if (nums(v, 3, d3)) return bad(&x, MURAL_EFORMAT, "Spacing with three numbers", v);
        memcpy(o->spacing, d3, sizeof d3);
    }
    if (attr(&x, "Direction", v, sizeof v) > 0) {
        double m[9];
        if (nums(v, 9, m)) return bad(&x, MURAL_EFORMAT, "Direction with nine numbers", v);
        for (int i = 0; i < 9; i++)
            if (m[i] != (i % 4 == 0 ? 1.0 : 0.0))
                return bad(&x, MURAL_EUNSUP, "Direction the identity (rotated grids unsupported)", v);
    }
    for (int a = 0; a < 3; a++) o->origin[a] += (double)ext[2 * a] * o->spacing[a];
    int pieces = 0;
    while (!found) {
        if (!next_tag(&x))
            return err_set(e, MURAL_ETRUNC, "%s:%lu: expected a point-data DataArray, got end "
                           "of file", x.name, line_at(&x, x.pos));
        if (!strcmp(x.tag, "Piece")) {
            long long pe[6];
            if (++pieces > 1) return bad(&x, MURAL_EUNSUP, "one Piece", "a second one");
            if ((rc = extent(&x, "Extent", pe))) return rc;
            if (memcmp(pe, ext, sizeof pe))
                return bad(&x, MURAL_EUNSUP, "a Piece covering the WholeExtent", "a part");
        } else if (!strcmp(x.tag, "PointData")) {
            in_point = !x.empty;
            if (attr(&x, "Scalars", v, sizeof v) > 0) snprintf(want, sizeof want, "%s", v);
        } else if (!strcmp(x.tag, "/PointData")) {
            return bad(&x, MURAL_EFORMAT, want[0] ? "the PointData array named by Scalars"
                                                  : "a DataArray in PointData", "none");
        } else if (!strcmp(x.tag, "/Piece") || !strcmp(x.tag, "/ImageData")) {
            return bad(&x, MURAL_EUNSUP, "point data (cell data only, or none)", x.tag);
        } else if (!strcmp(x.tag, "DataArray") && in_point) {
            if (want[0] && (attr(&x, "Name", v, sizeof v) <= 0 || strcmp(v, want))) continue;
            found = 1;
            grid_line = line_at(&x, x.pos);
            if (attr(&x, "type", v, sizeof v) <= 0 || (o->stored = vtk_type_name(v)) == SMP_NONE)
                return bad(&x, strstr(v, "64") || !strcmp(v, "Bit") ? MURAL_EUNSUP : MURAL_EFORMAT,
                           "a DataArray type Int8, UInt8, Int16, UInt16, Int32, UInt32, "
                           "Float32 or Float64", v);
            if (attr(&x, "NumberOfComponents", v, sizeof v) > 0 && strcmp(v, "1"))
                return bad(&x, MURAL_EUNSUP, "one component", v);
            if (attr(&x, "format", v, sizeof v) <= 0)
                return bad(&x, MURAL_EFORMAT, "a DataArray format", "none");
            if (!strcmp(v, "appended")) {
                char ov[64];
                double od;
                if (attr(&x, "offset", ov, sizeof ov) <= 0 || nums(ov, 1, &od) || od < 0 ||
                    od != floor(od) || od > 1e18)
                    return bad(&x, MURAL_EFORMAT, "an appended DataArray offset", ov);
                aoff = (long long)od;
                appended = 1;
                o->layout = compressed ? VTK_ZLIB : VTK_RAW;
            } else if (!strcmp(v, "binary")) {
                o->layout = compressed ? VTK_B64_ZLIB : VTK_B64;
            } else if (!strcmp(v, "ascii")) {
                o->layout = VTK_ASCII;
            } else {
                return bad(&x, MURAL_EFORMAT, "format appended, binary or ascii", v);
            }
            if (!appended) {
                if (x.empty) return bad(&x, MURAL_EFORMAT, "DataArray content", "/>");
                o->offset = (long long)x.pos;
                o->line = line_at(&x, x.pos);
            }
        }
    }
    if (appended) {
        while (next_tag(&x) && strcmp(x.tag, "AppendedData")) {}
        if (strcmp(x.tag, "AppendedData"))
            return err_set(e, MURAL_ETRUNC, "%s:%lu: expected <AppendedData>, got end of file",
                           x.name, line_at(&x, x.pos));
        if (attr(&x, "encoding", v, sizeof v) <= 0 ||
            (strcmp(v, "raw") && strcmp(v, "base64")))
            return bad(&x, MURAL_EUNSUP, "AppendedData encoding=\"raw\" or \"base64\"", v);
        if (!strcmp(v, "base64"))   /* the offset counts base64 characters after the '_' */
            o->layout = compressed ? VTK_B64_ZLIB : VTK_B64;
        size_t i = x.pos;
        while (i < len && isspace((unsigned char)buf[i])) i++;
        if (i >= len) return err_set(e, MURAL_ETRUNC, "%s: expected '_' starting the appended "
                                     "data, got end of file", x.name);
        if (buf[i] != '_') return bad(&x, MURAL_EFORMAT, "'_' starting the appended data", "other");
        o->offset = (long long)i + 1 + aoff;
    }
    return vtk_check_grid(o, x.name, grid_line, e);
}
