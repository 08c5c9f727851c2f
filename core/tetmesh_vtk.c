/* VTK legacy unstructured grids (core/tetmesh.h): header, then sections in any order.
 *
 * ASCII values are white-space separated tokens; BINARY values are big-endian and start
 * right after the newline of the line that announces them.  Every count is checked against
 * the limits and against the bytes left (a value takes at least 2 bytes in ASCII, its size
 * in binary) before anything is allocated.  Attributes other than the chosen scalar are
 * read past (their size follows from their header line). */
#include "core/tetmesh.h"
#include "core/tetmesh_int.h"
#include "core/mem.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

typedef enum { T_U8, T_I8, T_U16, T_I16, T_U32, T_I32, T_U64, T_I64, T_F32, T_F64 } vtype;

static const struct { const char *name; vtype t; int size; } TYPES[] = {
    { "unsigned_char", T_U8, 1 },  { "char", T_I8, 1 },         { "unsigned_short", T_U16, 2 },
    { "short", T_I16, 2 },         { "unsigned_int", T_U32, 4 }, { "int", T_I32, 4 },
    { "unsigned_long", T_U64, 8 }, { "long", T_I64, 8 },         { "vtktypeint64", T_I64, 8 },
    { "vtktypeuint64", T_U64, 8 }, { "vtkIdType", T_I32, 4 },    { "float", T_F32, 4 },
    { "double", T_F64, 8 },
};

typedef struct vp {
    tmrd        r;
    int         binary;
    const char *want;       /* scalar array name or NULL */
    tetmesh    *m;
    size_t      npts, ncells;
    int         have_pts, have_cells, have_types, have_val;
    int         field_val;  /* 1: val came from a FIELD array (a SCALARS array replaces it) */
} vp;

static int type_of(vp *p, const char *w, vtype *t, int *size)
{
    for (size_t i = 0; i < sizeof TYPES / sizeof TYPES[0]; i++)
        if (!strcasecmp(w, TYPES[i].name)) {
            *t = TYPES[i].t;
            *size = TYPES[i].size;
            return 0;
        }
    return tmrd_fail(&p->r, MURAL_EUNSUP, "a data type (float, double, int, ...)", w);
}

/* Moves to the first byte of binary data: past the end of the header line. */
static void data_start(vp *p)
{
    if (p->binary) tmrd_eol(&p->r);
}

/* Checks count values of `size` bytes (binary) or >= 2 bytes (ASCII) fit in what is left. */
static int fits(vp *p, size_t count, size_t per, const char *what)
{
    size_t unit = p->binary ? per : 2, need;
    if (!mem_mul_ok(count, unit, &need) || need > tmrd_left(&p->r) + 1) {
        char got[64];
        snprintf(got, sizeof got, "%zu values in %zu bytes", count, tmrd_left(&p->r));
        return tmrd_fail(&p->r, MURAL_ERANGE, what, got);
    }
    return 0;
}

static int value(vp *p, vtype t, int size, double *out, const char *what)
{
    if (!p->binary) return tmrd_num(&p->r, out, what);
    tmrd *r = &p->r;
    if (tmrd_left(r) < (size_t)size) return tmrd_fail(r, MURAL_ETRUNC, what, "end of file");
    const uint8_t *b = r->b + r->pos;
    uint64_t u = 0;
    for (int i = 0; i < size; i++) u = u << 8 | b[i];
    r->pos += (size_t)size;
    double v;
    switch (t) {
    case T_U8: case T_U16: case T_U32: case T_U64: v = (double)u; break;
    case T_I8: v = (double)(int8_t)u; break;
    case T_I16: v = (double)(int16_t)u; break;
    case T_I32: v = (double)(int32_t)(uint32_t)u; break;
    case T_I64: v = (double)(int64_t)u; break;
    case T_F32: { uint32_t w = (uint32_t)u; float f; memcpy(&f, &w, 4); v = f; break; }
    default: memcpy(&v, &u, 8); break;
    }
    if (!isfinite(v)) {
        r->pos -= (size_t)size;
        return tmrd_fail(r, MURAL_EFORMAT, what, "a value that is not finite");
    }
    *out = v;
    return 0;
}

static int skip_values(vp *p, vtype t, int size, size_t count, const char *what)
{
    int rc = fits(p, count, (size_t)size, what);
    data_start(p);
    double v;
    for (size_t i = 0; !rc && i < count; i++) rc = value(p, t, size, &v, what);
    return rc;
}

static int count_arg(vp *p, size_t *out, const char *what)
{
    long long n;
    int rc = tmrd_int(&p->r, 0, (long long)TETMESH_MAX_CELLS * 16, &n, what);
    *out = (size_t)n;
    return rc;
}

static int sec_points(vp *p)
{
    char w[64];
    vtype t;
    int size, rc;
    if (p->have_pts) return tmrd_fail(&p->r, MURAL_EFORMAT, "one POINTS section", "another");
    if ((rc = count_arg(p, &p->npts, "a point count")) ||
        (rc = tmrd_word(&p->r, w, sizeof w, "a point data type")) ||
        (rc = type_of(p, w, &t, &size)))
        return rc;
    if (p->npts > TETMESH_MAX_VERTS) return tmrd_fail(&p->r, MURAL_ERANGE, "fewer points", "more");
    if ((rc = fits(p, 3 * p->npts, (size_t)size, "a point count the file can hold"))) return rc;
    mem_free(p->m->pos);
    p->m->pos = mem_alloc_array(p->npts ? 3 * p->npts : 1, sizeof(float));
    if (!p->m->pos) return err_set(p->r.e, MURAL_ENOMEM, "%s: out of memory for %zu points",
                                   p->r.name, p->npts);
    data_start(p);
    for (size_t i = 0; i < 3 * p->npts; i++) {
        double v;
        if ((rc = value(p, t, size, &v, "a point coordinate"))) return rc;
        if (!(fabs(v) <= 3e38)) return tmrd_fail(&p->r, MURAL_ERANGE, "a coordinate within float range", "more");
        p->m->pos[i] = (float)v;
    }
    p->have_pts = 1;
    return 0;
}

static int sec_cells(vp *p, int major)
{
    size_t n, size;
    int rc;
    if (p->have_cells) return tmrd_fail(&p->r, MURAL_EFORMAT, "one CELLS section", "another");
    if ((rc = count_arg(p, &n, "a cell count")) || (rc = count_arg(p, &size, "a cell list size")))
        return rc;
    if (major >= 5)
        return tmrd_fail(&p->r, MURAL_EUNSUP, "a legacy file of version 2.0-4.2 (the 5.x "
                         "OFFSETS/CONNECTIVITY layout is not read; save as legacy 4.2)", "5.x");
    if (n > TETMESH_MAX_CELLS) return tmrd_fail(&p->r, MURAL_ERANGE, "fewer cells", "more");
    if (size != 5 * n) {
        char got[64];
        snprintf(got, sizeof got, "%zu (not 5 per cell)", size);
        return tmrd_fail(&p->r, MURAL_EUNSUP, "a cell list of tetrahedra only, 5 numbers a cell", got);
    }
    if ((rc = fits(p, size, 4, "a cell count the file can hold"))) return rc;
    mem_free(p->m->cell);
    p->m->cell = mem_alloc_array(n ? 4 * n : 1, sizeof(uint32_t));
    if (!p->m->cell) return err_set(p->r.e, MURAL_ENOMEM, "%s: out of memory for %zu cells",
                                    p->r.name, n);
    p->ncells = n;
    data_start(p);
    for (size_t c = 0; c < n; c++) {
        double v;
        if ((rc = value(p, T_I32, 4, &v, "a cell's point count"))) return rc;
        if (v != 4) {
            char got[80];
            snprintf(got, sizeof got, "%g points in cell %zu", v, c);
            return tmrd_fail(&p->r, MURAL_EUNSUP, "4 points a cell (tetrahedra only)", got);
        }
        for (int k = 0; k < 4; k++) {
            if ((rc = value(p, T_I32, 4, &v, "a point index"))) return rc;
            if (!(v >= 0 && v < 4294967295.0 && v == floor(v))) {
                char got[80];
                snprintf(got, sizeof got, "%g in cell %zu", v, c);
                return tmrd_fail(&p->r, MURAL_EFORMAT, "a point index >= 0", got);
            }
            p->m->cell[4 * c + k] = (uint32_t)v;
        }
    }
    p->have_cells = 1;
    return 0;
}

static int sec_types(vp *p)
{
    size_t n;
    int rc;
    if ((rc = count_arg(p, &n, "a cell type count"))) return rc;
    if (!p->have_cells || n != p->ncells) {
        char got[64];
        snprintf(got, sizeof got, "%zu", n);
        return tmrd_fail(&p->r, MURAL_EFORMAT, "CELLS before CELL_TYPES, with as many cells", got);
    }
    if ((rc = fits(p, n, 4, "a type count the file can hold"))) return rc;
    data_start(p);
    for (size_t c = 0; c < n; c++) {
        double v;
        if ((rc = value(p, T_I32, 4, &v, "a cell type"))) return rc;
        if (v != 10) {
            char got[80];
            snprintf(got, sizeof got, "type %g for cell %zu", v, c);
            return tmrd_fail(&p->r, MURAL_EUNSUP, "cell type 10 (VTK_TETRA; other cell types "
                             "are not supported)", got);
        }
    }
    p->have_types = 1;
    return 0;
}

/* Reads n values as the scalar (use = 1) or past them. */
static int scalar_values(vp *p, vtype t, int size, size_t n, int use)
{
    if (!use) return skip_values(p, t, size, n, "a point value");
    int rc = fits(p, n, (size_t)size, "a value count the file can hold");
    if (rc) return rc;
    float *val = mem_alloc_array(n ? n : 1, sizeof *val);
    if (!val) return err_set(p->r.e, MURAL_ENOMEM, "%s: out of memory", p->r.name);
    data_start(p);
    for (size_t i = 0; i < n; i++) {
        double v;
        if ((rc = value(p, t, size, &v, "a point value"))) break;
        if (!(fabs(v) <= 3e38)) {
            rc = tmrd_fail(&p->r, MURAL_ERANGE, "a value within float range", "more");
            break;
        }
        val[i] = (float)v;
    }
    if (rc) {
        mem_free(val);
        return rc;
    }
    mem_free(p->m->val);
    p->m->val = val;
    return 0;
}

static int attr_scalars(vp *p, size_t n, int point)
{
    char name[256], w[64];
    vtype t;
    int size, rc;
    long long nc = 1;
    if ((rc = tmrd_word(&p->r, name, sizeof name, "an array name")) ||
        (rc = tmrd_word(&p->r, w, sizeof w, "a data type")) || (rc = type_of(p, w, &t, &size)))
        return rc;
    /* an optional component count on the same line */
    size_t save = p->r.pos;
    long save_line = p->r.line;
    while (p->r.pos < p->r.len && (p->r.b[p->r.pos] == ' ' || p->r.b[p->r.pos] == '\t')) p->r.pos++;
    if (p->r.pos < p->r.len && p->r.b[p->r.pos] >= '0' && p->r.b[p->r.pos] <= '9') {
        if ((rc = tmrd_int(&p->r, 1, 4, &nc, "1 to 4 components"))) return rc;
    } else {
        p->r.pos = save;
        p->r.line = save_line;
    }
    /* LOOKUP_TABLE name, optional */
    save = p->r.pos;
    save_line = p->r.line;
    if (tmrd_word(&p->r, w, sizeof w, "LOOKUP_TABLE") == 0 && !strcasecmp(w, "LOOKUP_TABLE")) {
        if ((rc = tmrd_word(&p->r, w, sizeof w, "a lookup table name"))) return rc;
    } else {
        p->r.pos = save;
        p->r.line = save_line;
    }
    int use = point && nc == 1 && (!p->have_val || p->field_val) &&
              (!p->want || !strcmp(p->want, name));
    if (use) {
        p->have_val = 1;
        p->field_val = 0;
    }
    return scalar_values(p, t, size, n * (size_t)nc, use);
}

static int attr_field(vp *p, size_t n, int point)
{
    char name[256], w[64];
    long long na, nc, nt;
    int rc;
    if ((rc = tmrd_word(&p->r, name, sizeof name, "a field name")) ||
        (rc = tmrd_int(&p->r, 0, 1 << 20, &na, "an array count")))
        return rc;
    for (long long a = 0; a < na; a++) {
        vtype t;
        int size;
        if ((rc = tmrd_word(&p->r, name, sizeof name, "an array name")) ||
            (rc = tmrd_int(&p->r, 1, 1 << 16, &nc, "a component count")) ||
            (rc = tmrd_int(&p->r, 0, (long long)TETMESH_MAX_CELLS * 4, &nt, "a tuple count")) ||
            (rc = tmrd_word(&p->r, w, sizeof w, "a data type")) || (rc = type_of(p, w, &t, &size)))
            return rc;
        size_t count;
        if (!mem_mul_ok((size_t)nc, (size_t)nt, &count))
            return tmrd_fail(&p->r, MURAL_ERANGE, "a smaller array", name);
        int use = point && nc == 1 && (size_t)nt == n && !p->have_val &&
                  (!p->want || !strcmp(p->want, name));
        if (use) {
            p->have_val = 1;
            p->field_val = 1;
        }
        if ((rc = scalar_values(p, t, size, count, use))) return rc;
    }
    return 0;
}

/* The attribute arrays of POINT_DATA / CELL_DATA, until a section keyword or the end. */
static int sec_data(vp *p, int point, char *w, size_t cap)
{
    size_t n;
    int rc;
    if ((rc = count_arg(p, &n, "a value count"))) return rc;
    if (point && (!p->have_pts || n != p->npts)) {
        char got[64];
        snprintf(got, sizeof got, "%zu", n);
        return tmrd_fail(&p->r, MURAL_EFORMAT, "POINTS before POINT_DATA, with as many points", got);
    }
    for (;;) {
        if (!tmrd_skip(&p->r)) { w[0] = '\0'; return 0; }
        if ((rc = tmrd_word(&p->r, w, cap, "an attribute"))) return rc;
        char nm[256], ty[64];
        vtype t;
        int size;
        long long k;
        if (!strcasecmp(w, "SCALARS")) {
            rc = attr_scalars(p, n, point);
        } else if (!strcasecmp(w, "FIELD")) {
            rc = attr_field(p, n, point);
        } else if (!strcasecmp(w, "VECTORS") || !strcasecmp(w, "NORMALS") || !strcasecmp(w, "TENSORS")) {
            int per = !strcasecmp(w, "TENSORS") ? 9 : 3;
            rc = tmrd_word(&p->r, nm, sizeof nm, "an array name");
            if (!rc) rc = tmrd_word(&p->r, ty, sizeof ty, "a data type");
            if (!rc) rc = type_of(p, ty, &t, &size);
            if (!rc) rc = skip_values(p, t, size, n * (size_t)per, "a value");
        } else if (!strcasecmp(w, "TEXTURE_COORDINATES")) {
            rc = tmrd_word(&p->r, nm, sizeof nm, "an array name");
            if (!rc) rc = tmrd_int(&p->r, 1, 3, &k, "a dimension 1-3");
            if (!rc) rc = tmrd_word(&p->r, ty, sizeof ty, "a data type");
            if (!rc) rc = type_of(p, ty, &t, &size);
            if (!rc) rc = skip_values(p, t, size, n * (size_t)k, "a value");
        } else if (!strcasecmp(w, "COLOR_SCALARS")) {
            rc = tmrd_word(&p->r, nm, sizeof nm, "an array name");
            if (!rc) rc = tmrd_int(&p->r, 1, 4, &k, "1 to 4 values");
            if (!rc) rc = p->binary ? skip_values(p, T_U8, 1, n * (size_t)k, "a colour")
                                    : skip_values(p, T_F32, 4, n * (size_t)k, "a colour");
        } else if (!strcasecmp(w, "LOOKUP_TABLE")) {
            rc = tmrd_word(&p->r, nm, sizeof nm, "a table name");
            if (!rc) rc = tmrd_int(&p->r, 0, 1 << 24, &k, "a table size");
            if (!rc) rc = p->binary ? skip_values(p, T_U8, 1, 4 * (size_t)k, "a colour")
                                    : skip_values(p, T_F32, 4, 4 * (size_t)k, "a colour");
        } else {
            return 0;   /* a section keyword: the caller's */
        }
        if (rc) return rc;
    }
}

static int header(vp *p, int *major)
{
    tmrd *r = &p->r;
    static const char magic[] = "# vtk DataFile Version";
    size_t ml = sizeof magic - 1;
    if (r->len < ml || memcmp(r->b, magic, ml))
        return tmrd_fail(r, MURAL_EFORMAT, "'# vtk DataFile Version' (a VTK legacy file)", "other bytes");
    r->pos = ml;
    double ver;
    int rc = tmrd_num(r, &ver, "a version number");
    if (rc) return rc;
    if (!(ver >= 1 && ver < 100)) return tmrd_fail(r, MURAL_EFORMAT, "a version number 1 to 99", "another");
    *major = (int)ver;
    tmrd_eol(r);   /* rest of line 1 */
    tmrd_eol(r);   /* the title line */
    char w[64];
    if ((rc = tmrd_word(r, w, sizeof w, "ASCII or BINARY"))) return rc;
    if (!strcasecmp(w, "BINARY")) p->binary = 1;
    else if (strcasecmp(w, "ASCII")) return tmrd_fail(r, MURAL_EFORMAT, "ASCII or BINARY", w);
    return 0;
}

static int body(vp *p)
{
    int major = 0, rc = header(p, &major);
    char w[64];
    if (rc) return rc;
    if ((rc = tmrd_word(&p->r, w, sizeof w, "DATASET")) ) return rc;
    if (strcasecmp(w, "DATASET")) return tmrd_fail(&p->r, MURAL_EFORMAT, "DATASET", w);
    if ((rc = tmrd_word(&p->r, w, sizeof w, "a dataset kind"))) return rc;
    if (strcasecmp(w, "UNSTRUCTURED_GRID"))
        return tmrd_fail(&p->r, MURAL_EUNSUP, "DATASET UNSTRUCTURED_GRID", w);
    int pending = 0;
    for (;;) {
        if (!pending) {
            if (!tmrd_skip(&p->r)) break;
            if ((rc = tmrd_word(&p->r, w, sizeof w, "a section"))) return rc;
        }
        pending = 0;
        if (!strcasecmp(w, "POINTS")) rc = sec_points(p);
        else if (!strcasecmp(w, "CELLS")) rc = sec_cells(p, major);
        else if (!strcasecmp(w, "CELL_TYPES")) rc = sec_types(p);
        else if (!strcasecmp(w, "POINT_DATA") || !strcasecmp(w, "CELL_DATA")) {
            rc = sec_data(p, !strcasecmp(w, "POINT_DATA"), w, sizeof w);
            if (!rc && !w[0]) break;
            pending = 1;
        } else if (!strcasecmp(w, "FIELD")) rc = attr_field(p, 0, 0);
        else if (!strcasecmp(w, "METADATA")) {
            /* VTK 5 metadata: lines up to an empty one */
            tmrd_eol(&p->r);
            while (p->r.pos < p->r.len && p->r.b[p->r.pos] != '\n') tmrd_eol(&p->r);
        } else return tmrd_fail(&p->r, MURAL_EFORMAT, "POINTS, CELLS, CELL_TYPES, POINT_DATA, "
                                "CELL_DATA or FIELD", w);
        if (rc) return rc;
    }
    if (!p->have_pts || !p->have_cells || !p->have_types)
        return tmrd_fail(&p->r, MURAL_EFORMAT, "POINTS, CELLS and CELL_TYPES sections", "end of file");
    if (!p->have_val)
        return tmrd_fail(&p->r, MURAL_EFORMAT, p->want ? "the named POINT_DATA scalar array"
                         : "a 1-component POINT_DATA scalar array", "end of file");
    for (size_t c = 0; c < 4 * p->ncells; c++)
        if (p->m->cell[c] >= p->npts) {
            char got[80];
            snprintf(got, sizeof got, "index %u in cell %zu", p->m->cell[c], c / 4);
            return err_set(p->r.e, MURAL_EFORMAT, "%s: expected point indices < %zu, got %s",
                           p->r.name, p->npts, got);
        }
    return 0;
}

int tetmesh_parse_vtk(const uint8_t *buf, size_t len, const char *name, const char *scalar,
                      tetmesh *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    vp p;
    memset(&p, 0, sizeof p);
    tmrd_init(&p.r, buf, len, name, 0, e);
    p.want = scalar;
    p.m = out;
    int rc = body(&p);
    if (rc) {
        tetmesh_fini(out);
        return rc;
    }
    out->nverts = p.npts;
    out->ncells = p.ncells;
    return 0;
}
