/* PLY reader: header parsing, size checks before allocation, and the body decoder for the
 * three encodings, handing records to a visitor (ply_visit).  The whole-mesh loader
 * (ply_parse, ply_load) is one such visitor, in core/ply_load.c; the writer lives in
 * core/ply_write.c.
 *
 * Shape of the work: the header is parsed into a small table of elements and properties, each
 * property tagged with the role it plays (x, nx, red, face indices, or skip).  Before anything
 * is allocated, every element's smallest possible record size times its count is checked
 * against the bytes that follow the header, so a header that promises 2^31 vertices in a short
 * file fails at once.  The body is then decoded in one pass; binary values go through one
 * switch on the scalar type (cheap next to the memory traffic), ascii tokens through a
 * strict per-line tokenizer so errors can name a line. */
#include "core/ply.h"
#include "core/mem.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { T_I8 = 1, T_U8, T_I16, T_U16, T_I32, T_U32, T_F32, T_F64 };
static const struct { const char *old, *sized; int size; } types[] = {
    { "", "", 0 },
    { "char", "int8", 1 },     { "uchar", "uint8", 1 },   { "short", "int16", 2 },
    { "ushort", "uint16", 2 }, { "int", "int32", 4 },     { "uint", "uint32", 4 },
    { "float", "float32", 4 }, { "double", "float64", 8 },
};

enum { R_SKIP = 0, R_X, R_Y, R_Z, R_NX, R_NY, R_NZ, R_R, R_G, R_B, R_A, R_IDX };

#define MAX_ELEMS 32
#define MAX_PROPS 64
#define NAME_LEN 32

typedef struct { char name[NAME_LEN]; int type, ctype, role; } prop;   /* ctype != 0: list */
typedef struct { char name[NAME_LEN]; uint64_t count; int nprops; prop p[MAX_PROPS]; } elem;

typedef struct {
    const uint8_t *buf;
    size_t len, pos;
    const char *name;
    mural_error *e;
    int fmt;
    unsigned long line;          /* current line (header and ascii body), 1-based */
    int nel, vel, fel;           /* element count, vertex and face element index or -1 */
    elem el[MAX_ELEMS];
    const ply_visitor *vis;      /* where records go */
    size_t nv;                   /* vertex count (indices must be below it) */
    int has_n, has_c;
    float rp[3], rn[3];          /* the vertex record being read */
    uint8_t rcol[4];
} ctx;

/* ---- header ---------------------------------------------------------------------------- */

typedef struct { const char *s; size_t n; } tok;

static int tok_is(tok t, const char *s) { return strlen(s) == t.n && memcmp(t.s, s, t.n) == 0; }

static int type_of(tok t)
{
    for (int i = 1; i <= T_F64; i++)
        if (tok_is(t, types[i].old) || tok_is(t, types[i].sized)) return i;
    return 0;
}

/* Splits the next header line into up to max tokens; returns the token count or -1 at EOF. */
static int header_line(ctx *c, tok *tk, int max, int *over)
{
    if (c->pos >= c->len) return -1;
    const char *s = (const char *)c->buf + c->pos;
    const char *nl = memchr(s, '\n', c->len - c->pos);
    if (!nl) return -1;
    c->pos += (size_t)(nl - s) + 1;
    c->line++;
    int n = 0;
    *over = 0;
    while (s < nl) {
        while (s < nl && (*s == ' ' || *s == '\t' || *s == '\r')) s++;
        if (s == nl) break;
        const char *b = s;
        while (s < nl && *s != ' ' && *s != '\t' && *s != '\r') s++;
        if (n == max) { *over = 1; break; }
        tk[n].s = b; tk[n].n = (size_t)(s - b); n++;
    }
    return n;
}

static void tok_copy(char *dst, tok t)
{
    size_t n = t.n < NAME_LEN - 1 ? t.n : NAME_LEN - 1;
    memcpy(dst, t.s, n);
    dst[n] = '\0';
}

static int role_of(const char *el, const char *p, int list)
{
    static const char *const vnames[] = { "x", "y", "z", "nx", "ny", "nz",
                                          "red", "green", "blue", "alpha" };
    if (!strcmp(el, "vertex") && !list)
        for (int i = 0; i < 10; i++) if (!strcmp(p, vnames[i])) return R_X + i;
    if (!strcmp(el, "face") && list && (!strcmp(p, "vertex_indices") || !strcmp(p, "vertex_index")))
        return R_IDX;
    return R_SKIP;
}

static int parse_header(ctx *c)
{
    tok t[8];
    int over, n = header_line(c, t, 8, &over);
    if (n != 1 || !tok_is(t[0], "ply"))
        return err_set(c->e, MURAL_EFORMAT, "%s:1: expected \"ply\" magic line", c->name);
    c->fmt = -1;
    c->vel = c->fel = -1;
    for (;;) {
        n = header_line(c, t, 8, &over);
        if (n < 0)
            return err_set(c->e, MURAL_ETRUNC, "%s:%lu: header ends without end_header",
                           c->name, c->line + 1);
        if (n == 0) continue;
        if (tok_is(t[0], "comment") || tok_is(t[0], "obj_info")) continue;
        if (over) goto bad;
        if (tok_is(t[0], "end_header")) {
            if (n != 1) goto bad;
            break;
        }
        if (tok_is(t[0], "format")) {
            if (n != 3 || c->fmt >= 0) goto bad;
            if (tok_is(t[1], "ascii")) c->fmt = PLY_ASCII;
            else if (tok_is(t[1], "binary_little_endian")) c->fmt = PLY_BINARY_LE;
            else if (tok_is(t[1], "binary_big_endian")) c->fmt = PLY_BINARY_BE;
            else
                return err_set(c->e, MURAL_EFORMAT, "%s:%lu: expected ascii, binary_little_endian"
                               " or binary_big_endian, got \"%.*s\"", c->name, c->line,
                               (int)t[1].n, t[1].s);
            if (!tok_is(t[2], "1.0"))
                return err_set(c->e, MURAL_EUNSUP, "%s:%lu: PLY version \"%.*s\" (expected 1.0)",
                               c->name, c->line, (int)t[2].n, t[2].s);
        } else if (tok_is(t[0], "element")) {
            if (n != 3 || c->fmt < 0) goto bad;
            if (c->nel == MAX_ELEMS)
                return err_set(c->e, MURAL_ERANGE, "%s:%lu: more than %d elements",
                               c->name, c->line, MAX_ELEMS);
            elem *el = &c->el[c->nel];
            tok_copy(el->name, t[1]);
            uint64_t v = 0;
            if (t[2].n == 0) goto bad;
            for (size_t i = 0; i < t[2].n; i++) {
                char ch = t[2].s[i];
                if (ch < '0' || ch > '9')
                    return err_set(c->e, MURAL_EFORMAT, "%s:%lu: expected an element count, got "
                                   "\"%.*s\"", c->name, c->line, (int)t[2].n, t[2].s);
                v = v * 10 + (uint64_t)(ch - '0');
                if (v > UINT32_MAX)
                    return err_set(c->e, MURAL_ERANGE, "%s:%lu: element count %.*s is absurd",
                                   c->name, c->line, (int)t[2].n, t[2].s);
            }
            el->count = v;
            if (!strcmp(el->name, "vertex") || !strcmp(el->name, "face")) {
                int *which = el->name[0] == 'v' ? &c->vel : &c->fel;
                if (*which >= 0)
                    return err_set(c->e, MURAL_EFORMAT, "%s:%lu: second \"%s\" element",
                                   c->name, c->line, el->name);
                *which = c->nel;
            }
            c->nel++;
        } else if (tok_is(t[0], "property")) {
            if (c->nel == 0)
                return err_set(c->e, MURAL_EFORMAT, "%s:%lu: property before any element",
                               c->name, c->line);
            elem *el = &c->el[c->nel - 1];
            if (el->nprops == MAX_PROPS)
                return err_set(c->e, MURAL_ERANGE, "%s:%lu: more than %d properties in \"%s\"",
                               c->name, c->line, MAX_PROPS, el->name);
            prop *p = &el->p[el->nprops];
            int list = n >= 2 && tok_is(t[1], "list");
            if (n != (list ? 5 : 3)) goto bad;
            p->ctype = list ? type_of(t[2]) : 0;
            p->type = type_of(t[list ? 3 : 1]);
            if (!p->type || (list && !p->ctype))
                return err_set(c->e, MURAL_EFORMAT, "%s:%lu: expected a PLY scalar type "
                               "(char .. double, int8 .. float64)", c->name, c->line);
            tok_copy(p->name, t[n - 1]);
            p->role = role_of(el->name, p->name, list);
            for (int k = 0; k < el->nprops; k++)   /* the first of duplicates wins */
                if (el->p[k].role == p->role) p->role = R_SKIP;
            el->nprops++;
        } else {
            return err_set(c->e, MURAL_EFORMAT, "%s:%lu: unknown header keyword \"%.*s\"",
                           c->name, c->line, (int)(t[0].n > 40 ? 40 : t[0].n), t[0].s);
        }
    }
    if (c->fmt < 0)
        return err_set(c->e, MURAL_EFORMAT, "%s: header has no format line", c->name);
    return 0;
bad:
    return err_set(c->e, MURAL_EFORMAT, "%s:%lu: malformed \"%.*s\" header line", c->name,
                   c->line, (int)(t[0].n > 40 ? 40 : t[0].n), t[0].s);
}

/* Smallest possible encoded record of el, and the sanity checks on the roles. */
static int check_elements(ctx *c)
{
    uint64_t need = 0;
    for (int i = 0; i < c->nel; i++) {
        elem *el = &c->el[i];
        uint64_t rec = 0;
        int have[R_IDX + 1] = { 0 };
        for (int k = 0; k < el->nprops; k++) {
            const prop *p = &el->p[k];
            have[p->role] = 1;
            rec += c->fmt == PLY_ASCII ? 2 : (uint64_t)types[p->ctype ? p->ctype : p->type].size;
        }
        if (i == c->vel && !(have[R_X] && have[R_Y] && have[R_Z]))
            return err_set(c->e, MURAL_EFORMAT, "%s: vertex element lacks x, y or z", c->name);
        if (i == c->fel && !have[R_IDX])
            return err_set(c->e, MURAL_EFORMAT, "%s: face element lacks a vertex_indices list",
                           c->name);
        need += rec * el->count;   /* < 2^6 * 2^3 * 2^32 per element: no overflow */
    }
    if (c->vel < 0 && c->fel >= 0 && c->el[c->fel].count > 0)
        return err_set(c->e, MURAL_EFORMAT, "%s: faces but no vertex element", c->name);
    size_t left = c->len - c->pos;
    /* an ascii file may omit the final newline */
    if (need > (uint64_t)left + (c->fmt == PLY_ASCII))
        return err_set(c->e, MURAL_ETRUNC, "%s: header declares at least %llu bytes of data but "
                       "only %zu follow", c->name, (unsigned long long)need, left);
    if (c->vel >= 0 && c->el[c->vel].count > MESH_MAX_VERTS)
        return err_set(c->e, MURAL_ERANGE, "%s: %llu vertices is over the limit %u", c->name,
                       (unsigned long long)c->el[c->vel].count, MESH_MAX_VERTS);
    return 0;
}

/* ---- body values ------------------------------------------------------------------------ */

static uint16_t ld16(const uint8_t *p, int be)
{
    return be ? (uint16_t)(p[0] << 8 | p[1]) : (uint16_t)(p[1] << 8 | p[0]);
}

static uint32_t ld32(const uint8_t *p, int be)
{
    return be ? (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]
              : (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0];
}

/* One binary scalar as a double (exact for every integer type). */
static double bin_value(const uint8_t *p, int type, int be)
{
    switch (type) {
    case T_I8:  return (int8_t)p[0];
    case T_U8:  return p[0];
    case T_I16: return (int16_t)ld16(p, be);
    case T_U16: return ld16(p, be);
    case T_I32: return (int32_t)ld32(p, be);
    case T_U32: return ld32(p, be);
    case T_F32: { uint32_t w = ld32(p, be); float f; memcpy(&f, &w, 4); return f; }
    default: {
        uint64_t u = be ? (uint64_t)ld32(p, 1) << 32 | ld32(p + 4, 1)
                        : (uint64_t)ld32(p + 4, 0) << 32 | ld32(p, 0);
        double d;
        memcpy(&d, &u, 8);
        return d;
    }
    }
}

/* Where the next value is, for messages. */
static int val_err(ctx *c, int code, const elem *el, uint64_t rec, const prop *p,
                   const char *what)
{
    if (c->fmt == PLY_ASCII)
        return err_set(c->e, code, "%s:%lu: %s %s \"%s\" of %s %llu", c->name, c->line, what,
                       p->ctype ? "list" : "property", p->name, el->name,
                       (unsigned long long)rec);
    return err_set(c->e, code, "%s: byte %zu: %s %s \"%s\" of %s %llu", c->name, c->pos, what,
                   p->ctype ? "list" : "property", p->name, el->name, (unsigned long long)rec);
}

/* Next ascii token on the current line; 0 at end of line. */
static size_t ascii_tok(ctx *c, const char **s)
{
    const char *b = (const char *)c->buf;
    while (c->pos < c->len && (b[c->pos] == ' ' || b[c->pos] == '\t' || b[c->pos] == '\r'))
        c->pos++;
    size_t st = c->pos;
    while (c->pos < c->len && b[c->pos] != ' ' && b[c->pos] != '\t' && b[c->pos] != '\r' &&
           b[c->pos] != '\n')
        c->pos++;
    *s = b + st;
    return c->pos - st;
}

static int ascii_value(const char *s, size_t n, int type, double *out)
{
    char tmp[64];
    if (n == 0 || n >= sizeof tmp) return -1;
    memcpy(tmp, s, n);
    tmp[n] = '\0';
    char *end;
    errno = 0;
    if (type == T_F32 || type == T_F64) {
        *out = strtod(tmp, &end);
        return *end || (type == T_F32 && !isfinite((float)*out) && isfinite(*out)) ? -1 : 0;
    }
    long long v = strtoll(tmp, &end, 10);
    if (*end || errno) return -1;
    static const long long lo[] = { 0, -128, 0, -32768, 0, INT32_MIN, 0 };
    static const long long hi[] = { 0, 127, 255, 32767, 65535, INT32_MAX, UINT32_MAX };
    if (v < lo[type] || v > hi[type]) return -1;
    *out = (double)v;
    return 0;
}

static void skip_blank(ctx *c)
{
    const char *b = (const char *)c->buf;
    size_t p = c->pos;
    for (;;) {
        while (p < c->len && (b[p] == ' ' || b[p] == '\t' || b[p] == '\r')) p++;
        if (p >= c->len || b[p] != '\n') break;
        c->pos = ++p;
        c->line++;
    }
}

/* Reads one value of type at the cursor into *v. */
static int value(ctx *c, int type, const elem *el, uint64_t rec, const prop *p, double *v)
{
    if (c->fmt == PLY_ASCII) {
        const char *s;
        size_t n = ascii_tok(c, &s);
        if (n == 0)
            return c->pos >= c->len
                       ? val_err(c, MURAL_ETRUNC, el, rec, p, "file ends, expected a value for")
                       : val_err(c, MURAL_EFORMAT, el, rec, p, "line ends, expected a value for");
        if (ascii_value(s, n, type, v) != 0)
            return err_set(c->e, MURAL_EFORMAT, "%s:%lu: expected %s for %s \"%s\" of %s %llu, "
                           "got \"%.*s\"", c->name, c->line, types[type].old,
                           p->ctype ? "list" : "property", p->name, el->name,
                           (unsigned long long)rec, (int)(n > 40 ? 40 : n), s);
        return 0;
    }
    int sz = types[type].size;
    if (c->len - c->pos < (size_t)sz)
        return val_err(c, MURAL_ETRUNC, el, rec, p, "file ends inside");
    *v = bin_value(c->buf + c->pos, type, c->fmt == PLY_BINARY_BE);
    c->pos += (size_t)sz;
    return 0;
}

/* ---- body ------------------------------------------------------------------------------- */

/* Hands triangle (a, b, c) to the visitor. */
static int emit_tri(ctx *c, uint32_t a, uint32_t b, uint32_t d)
{
    if (!c->vis->tri) return 0;
    uint32_t t[3] = { a, b, d };
    return c->vis->tri(c->vis->ud, t);
}

/* Starts a vertex record (colours default to opaque white) / hands a finished one on. */
static void vertex_begin(ctx *c) { memset(c->rcol, 255, sizeof c->rcol); }
static int vertex_end(ctx *c, uint64_t r)
{
    if (!c->vis->vertex) return 0;
    return c->vis->vertex(c->vis->ud, (size_t)r, c->rp, c->has_n ? c->rn : NULL,
                          c->has_c ? c->rcol : NULL);
}

static int bad_index(ctx *c, const elem *el, uint64_t rec, const prop *p, double v, size_t nv)
{
    char what[96];
    snprintf(what, sizeof what, "vertex index %.0f not in [0, %zu) in", v, nv);
    return val_err(c, MURAL_EFORMAT, el, rec, p, what);
}

static int read_list(ctx *c, const elem *el, uint64_t rec, const prop *p)
{
    double v;
    int rc = value(c, p->ctype, el, rec, p, &v);
    if (rc) return rc;
    if (!(v >= 0 && v == floor(v) && v <= UINT32_MAX))
        return val_err(c, MURAL_EFORMAT, el, rec, p, "bad item count for");
    uint64_t n = (uint64_t)v;
    size_t min = c->fmt == PLY_ASCII ? 2 : (size_t)types[p->type].size;
    if (n > (c->len - c->pos) / min + 1)
        return val_err(c, MURAL_ETRUNC, el, rec, p, "item count runs past the end in");
    int idx = p->role == R_IDX;
    uint32_t first = 0, prev = 0;
    size_t nv = c->nv;
    for (uint64_t k = 0; k < n; k++) {
        if ((rc = value(c, p->type, el, rec, p, &v))) return rc;
        if (!idx) continue;
        if (!(v >= 0 && v < (double)nv && v == floor(v))) return bad_index(c, el, rec, p, v, nv);
        uint32_t ix = (uint32_t)v;
        if (k == 0) first = ix;
        if (k >= 2 && (rc = emit_tri(c, first, prev, ix))) return rc;
        prev = ix;
    }
    return 0;
}

static uint8_t unit_col(double v, int type)
{
    if (type == T_F32 || type == T_F64) v = v * 255.0 + 0.5;
    if (!(v > 0)) return 0;
    return v >= 255 ? 255 : (uint8_t)v;
}

/* Stores a vertex property value of record r. */
static int store(ctx *c, const elem *el, uint64_t r, const prop *p, double v)
{
    if (p->role <= R_Z) {
        float f = (float)v;
        if (!isfinite(f)) return val_err(c, MURAL_EFORMAT, el, r, p, "non-finite coordinate in");
        c->rp[p->role - R_X] = f;
    } else if (p->role <= R_NZ) {
        c->rn[p->role - R_NX] = (float)v;
    } else {
        c->rcol[p->role - R_R] = unit_col(v, p->type);
    }
    return 0;
}

/* The binary decoder for one element: a local cursor, one size check per value or list, and
 * a dedicated loop for 32-bit face indices (the bulk of a big mesh). */
static int read_binary(ctx *c, const elem *el, int isv)
{
    const int be = c->fmt == PLY_BINARY_BE;
    const uint8_t *b = c->buf;
    const size_t len = c->len, nv = c->nv;
    size_t pos = c->pos;
    int rc = 0;
    if (el->nprops == 0) return 0;   /* empty records, however many: nothing to read */
    for (uint64_t r = 0; r < el->count; r++) {
        if (isv) vertex_begin(c);
        for (int k = 0; k < el->nprops; k++) {
            const prop *p = &el->p[k];
            size_t sz = (size_t)types[p->ctype ? p->ctype : p->type].size;
            if (len - pos < sz) { c->pos = pos; return val_err(c, MURAL_ETRUNC, el, r, p, "file ends inside"); }
            double v = bin_value(b + pos, p->ctype ? p->ctype : p->type, be);
            pos += sz;
            if (!p->ctype) {
                if (isv && p->role != R_SKIP && (c->pos = pos - sz, rc = store(c, el, r, p, v)))
                    return rc;
                continue;
            }
            c->pos = pos - sz;
            if (!(v >= 0 && v == floor(v) && v <= UINT32_MAX))
                return val_err(c, MURAL_EFORMAT, el, r, p, "bad item count for");
            uint64_t n = (uint64_t)v;
            sz = (size_t)types[p->type].size;
            if (n > (len - pos) / sz)
                return val_err(c, MURAL_ETRUNC, el, r, p, "item count runs past the end in");
            if (p->role != R_IDX) { pos += (size_t)n * sz; continue; }
            uint32_t first = 0, prev = 0, ix;
            for (uint64_t q = 0; q < n; q++, pos += sz) {
                if (p->type == T_I32 || p->type == T_U32) {   /* negative int32 wraps high */
                    ix = ld32(b + pos, be);
                    if (ix >= nv) {
                        c->pos = pos;
                        return bad_index(c, el, r, p, p->type == T_I32 ? (double)(int32_t)ix : ix, nv);
                    }
                } else {
                    v = bin_value(b + pos, p->type, be);
                    if (!(v >= 0 && v < (double)nv && v == floor(v))) {
                        c->pos = pos;
                        return bad_index(c, el, r, p, v, nv);
                    }
                    ix = (uint32_t)v;
                }
                if (q == 0) first = ix;
                if (q >= 2 && (rc = emit_tri(c, first, prev, ix))) { c->pos = pos; return rc; }
                prev = ix;
            }
        }
        if (isv && (rc = vertex_end(c, r))) { c->pos = pos; return rc; }
    }
    c->pos = pos;
    return 0;
}

static int read_body(ctx *c)
{
    for (int i = 0; i < c->nel; i++) {
        const elem *el = &c->el[i];
        int isv = i == c->vel, rc;
        if (c->fmt != PLY_ASCII) {
            if ((rc = read_binary(c, el, isv))) return rc;
            continue;
        }
        /* records of an element without properties are empty (their count, up to 2^32,
         * is not bounded by the data): after the first, which must end the data, each
         * would do nothing */
        uint64_t count = el->nprops ? el->count : el->count > 0;
        for (uint64_t r = 0; r < count; r++) {
            skip_blank(c);   /* a record starts a line */
            if (isv) vertex_begin(c);
            for (int k = 0; k < el->nprops; k++) {
                const prop *p = &el->p[k];
                if (p->ctype) {
                    if ((rc = read_list(c, el, r, p))) return rc;
                    continue;
                }
                double v;
                if ((rc = value(c, p->type, el, r, p, &v))) return rc;
                if (isv && p->role != R_SKIP && (rc = store(c, el, r, p, v))) return rc;
            }
            if (isv && (rc = vertex_end(c, r))) return rc;
            const char *s;
            size_t n = ascii_tok(c, &s);
            if (n)
                return err_set(c->e, MURAL_EFORMAT, "%s:%lu: expected end of %s %llu, got "
                               "\"%.*s\"", c->name, c->line, el->name,
                               (unsigned long long)r, (int)(n > 40 ? 40 : n), s);
            if (c->pos < c->len) { c->pos++; c->line++; }
        }
    }
    return 0;
}

int ply_visit(const uint8_t *buf, size_t len, const char *name, const ply_visitor *v,
              mural_error *e)
{
    if (!v) return err_set(e, MURAL_EINVAL, "ply_visit: NULL visitor");
    if (!buf && len) return err_set(e, MURAL_EINVAL, "ply_parse: NULL buffer");
    ctx *c = mem_calloc(1, sizeof *c);
    if (!c) return err_set(e, MURAL_ENOMEM, "ply_parse: out of memory");
    c->buf = buf; c->len = len; c->e = e; c->vis = v;
    c->name = name ? name : "<memory>";
    int rc = parse_header(c);
    if (!rc) rc = check_elements(c);
    if (rc) goto done;
    c->line++;   /* from here on: the line the cursor is on */
    if (c->vel >= 0) {
        const elem *ve = &c->el[c->vel];
        int have[R_IDX + 1] = { 0 };
        for (int k = 0; k < ve->nprops; k++) have[ve->p[k].role] = 1;
        c->has_n = have[R_NX] && have[R_NY] && have[R_NZ];
        c->has_c = have[R_R] && have[R_G] && have[R_B];
        c->nv = (size_t)ve->count;
    }
    size_t nf = c->fel >= 0 ? (size_t)c->el[c->fel].count : 0;
    if (v->begin && (rc = v->begin(v->ud, c->nv, nf, c->has_n, c->has_c)) != 0) goto done;
    rc = read_body(c);
done:
    mem_free(c);
    return rc;
}
