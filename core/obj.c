/* OBJ reader: one pass over the lines hands positions, colours, normals and triangulated
 * face corners (position index, normal index) to a visitor (obj_visit).  The whole-mesh
 * loader's visitor collects them into growable arrays; a second step turns the corners into
 * mesh vertices, splitting a position that is used with different normals.
 *
 * The split uses, per position, the first (position, normal) pair seen, and a hash table only
 * for further pairs, so the common case (smooth meshes where each position has one normal)
 * costs two arrays of nverts words and no hashing. */
#include "core/obj.h"
#include "core/fileio.h"
#include "core/mem.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define NONE UINT32_MAX

typedef struct { void *p; size_t n, cap, size; } vec;   /* n items of size bytes */

static void *vec_push(vec *v, size_t k)
{
    if (v->cap - v->n < k) {
        size_t nc = v->cap < 256 ? 256 : v->cap;
        while (nc - v->n < k) nc *= 2;
        void *q = NULL;
        size_t bytes;
        if (mem_mul_ok(nc, v->size, &bytes)) q = mem_realloc(v->p, bytes);
        if (!q) return NULL;
        v->p = q;
        v->cap = nc;
    }
    void *r = (char *)v->p + v->n * v->size;
    v->n += k;
    return r;
}

typedef struct {
    const char *b;
    size_t len, pos;
    const char *name;
    mural_error *e;
    unsigned long line;
    const obj_visitor *vis;
    size_t nv, nvn, nvt, ntri;      /* statements so far */
} ctx;

/* Skips blanks, including backslash-newline continuations. */
static void blanks(ctx *c)
{
    while (c->pos < c->len) {
        char ch = c->b[c->pos];
        if (ch == ' ' || ch == '\t' || ch == '\r' || ch == '\f' || ch == '\v') { c->pos++; continue; }
        if (ch == '\\') {
            size_t p = c->pos + 1;
            if (p < c->len && c->b[p] == '\r') p++;
            if (p < c->len && c->b[p] == '\n') { c->pos = p + 1; c->line++; continue; }
        }
        break;
    }
}

/* Next token on the logical line (0 length at its end or at a comment). */
static size_t token(ctx *c, const char **s)
{
    blanks(c);
    size_t st = c->pos;
    while (c->pos < c->len) {
        char ch = c->b[c->pos];
        if (ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n' || ch == '\f' || ch == '\v') break;
        if (ch == '#') break;
        if (ch == '\\' && c->pos + 1 < c->len &&
            (c->b[c->pos + 1] == '\n' || c->b[c->pos + 1] == '\r')) break;
        c->pos++;
    }
    *s = c->b + st;
    return c->pos - st;
}

/* Moves to the start of the next line (past comments); counts the line. */
static void next_line(ctx *c)
{
    const char *nl = c->pos < c->len ? memchr(c->b + c->pos, '\n', c->len - c->pos) : NULL;
    c->pos = nl ? (size_t)(nl - c->b) + 1 : c->len;
    c->line++;
}

static int num(const char *s, size_t n, float *out)
{
    char tmp[64];
    if (n == 0 || n >= sizeof tmp) return -1;
    memcpy(tmp, s, n);
    tmp[n] = '\0';
    char *end;
    double d = strtod(tmp, &end);
    if (*end || !isfinite(d) || !isfinite((float)d)) return -1;
    *out = (float)d;
    return 0;
}

static int bad(ctx *c, const char *what, const char *s, size_t n)
{
    return err_set(c->e, MURAL_EFORMAT, "%s:%lu: expected %s, got \"%.*s\"", c->name, c->line,
                   what, (int)(n > 40 ? 40 : n), s);
}


/* Reads up to max floats on the line; returns the count or a negative code. */
static int floats(ctx *c, float *f, int max, const char *what)
{
    int k = 0;
    const char *s;
    size_t n;
    while ((n = token(c, &s)) > 0) {
        if (k == max || num(s, n, &f[k]) != 0) return bad(c, what, s, n);
        k++;
    }
    return k;
}

static int stmt_v(ctx *c)
{
    float f[6];
    int k = floats(c, f, 6, "3, 4 or 6 numbers after v");
    if (k < 0) return k;
    if (k != 3 && k != 4 && k != 6)
        return err_set(c->e, MURAL_EFORMAT, "%s:%lu: expected 3, 4 or 6 numbers after v, got %d",
                       c->name, c->line, k);
    if (c->nv >= MESH_MAX_VERTS)
        return err_set(c->e, MURAL_ERANGE, "%s:%lu: more than %u vertices", c->name, c->line,
                       MESH_MAX_VERTS);
    size_t i = c->nv++;
    return c->vis->vertex ? c->vis->vertex(c->vis->ud, c->line, i, f, k == 6 ? f + 3 : NULL) : 0;
}

/* Parses an index field [start, end) of a corner against count; 1-based or negative. */
static int index_of(ctx *c, const char *s, size_t n, size_t count, const char *kind,
                    const char *tok, size_t tn, uint32_t *out)
{
    size_t i = 0;
    int neg = 0;
    if (n && (s[0] == '-' || s[0] == '+')) { neg = s[0] == '-'; i = 1; }
    if (i == n) return bad(c, "a face corner v, v/vt, v/vt/vn or v//vn", tok, tn);
    uint64_t v = 0;
    for (; i < n; i++) {
        if (s[i] < '0' || s[i] > '9') return bad(c, "a face corner v, v/vt, v/vt/vn or v//vn", tok, tn);
        v = v * 10 + (uint64_t)(s[i] - '0');
        if (v > (uint64_t)1 << 40) break;
    }
    if (v == 0 || v > count)
        return err_set(c->e, MURAL_EFORMAT, "%s:%lu: %s index %s%llu in \"%.*s\" does not name "
                       "one of the %zu defined so far", c->name, c->line, kind, neg ? "-" : "",
                       (unsigned long long)v, (int)(tn > 40 ? 40 : tn), tok, count);
    *out = (uint32_t)(neg ? count - v : v - 1);
    return 0;
}

static int corner(ctx *c, const char *s, size_t n, uint32_t *v, uint32_t *vn)
{
    const char *f[3];
    size_t fl[3], nf = 0, st = 0;
    for (size_t i = 0; i <= n; i++)
        if (i == n || s[i] == '/') {
            if (nf == 3) return bad(c, "a face corner v, v/vt, v/vt/vn or v//vn", s, n);
            f[nf] = s + st; fl[nf++] = i - st; st = i + 1;
        }
    int rc = index_of(c, f[0], fl[0], c->nv, "vertex", s, n, v);
    uint32_t dummy;
    if (!rc && nf >= 2 && fl[1]) rc = index_of(c, f[1], fl[1], c->nvt, "texture", s, n, &dummy);
    if (!rc && nf == 2 && fl[1] == 0) return bad(c, "a face corner v, v/vt, v/vt/vn or v//vn", s, n);
    *vn = NONE;
    if (!rc && nf == 3) rc = index_of(c, f[2], fl[2], c->nvn, "normal", s, n, vn);
    return rc;
}

static int stmt_f(ctx *c)
{
    const char *s;
    size_t n, k = 0;
    uint32_t v0 = 0, n0 = 0, vp = 0, np = 0;
    unsigned long line = c->line;
    while ((n = token(c, &s)) > 0) {
        uint32_t v, vn;
        int rc = corner(c, s, n, &v, &vn);
        if (rc) return rc;
        if (k >= 2) {
            if (c->ntri >= MESH_MAX_TRIS)
                return err_set(c->e, MURAL_ERANGE, "%s:%lu: more than %u triangles", c->name,
                               c->line, MESH_MAX_TRIS);
            c->ntri++;
            uint32_t tv[3] = { v0, vp, v }, tn[3] = { n0, np, vn };
            if (c->vis->tri && (rc = c->vis->tri(c->vis->ud, c->line, tv, tn)) != 0) return rc;
        }
        if (k == 0) { v0 = v; n0 = vn; }
        vp = v; np = vn;
        k++;
    }
    if (k < 3)
        return err_set(c->e, MURAL_EFORMAT, "%s:%lu: expected at least 3 corners after f, got %zu",
                       c->name, line, k);
    return 0;
}

static int statement(ctx *c)
{
    static const char *const ignored[] = {
        "o", "g", "s", "usemtl", "mtllib", "l", "p", "vp", "cstype", "deg", "bmat", "step",
        "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con", "mg",
        "bevel", "c_interp", "d_interp", "lod", "maplib", "usemap", "shadow_obj", "trace_obj",
        "ctech", "stech", "call", "csh",
    };
    const char *s;
    size_t n = token(c, &s);
    if (n == 0) return 0;
    if (n == 1 && s[0] == 'v') return stmt_v(c);
    if (n == 1 && s[0] == 'f') return stmt_f(c);
    if (n == 2 && s[0] == 'v' && s[1] == 'n') {
        float f[3];
        int k = floats(c, f, 3, "3 numbers after vn");
        if (k < 0) return k;
        if (k != 3) return bad(c, "3 numbers after vn", "", 0);
        size_t i = c->nvn++;
        return c->vis->normal ? c->vis->normal(c->vis->ud, c->line, i, f) : 0;
    }
    if (n == 2 && s[0] == 'v' && s[1] == 't') {
        float f[3];
        int k = floats(c, f, 3, "1 to 3 numbers after vt");
        if (k < 0) return k;
        if (k == 0) return bad(c, "1 to 3 numbers after vt", "", 0);
        c->nvt++;
        return 0;
    }
    for (size_t i = 0; i < sizeof ignored / sizeof ignored[0]; i++)
        if (strlen(ignored[i]) == n && !memcmp(ignored[i], s, n)) return 1;   /* rest skipped */
    return bad(c, "an OBJ statement (v, vn, vt, f, o, g, s, usemtl, ...)", s, n);
}

/* ---- the whole-mesh loader: a visitor that collects, then corners to mesh ---------------- */

typedef struct {
    const char *name;
    mural_error *e;
    vec pos3, col3, nrm3, cv, cn;   /* floats, floats, floats, corner v, corner vn */
    int any_col, all_n;
} fill;

static int fill_nomem(fill *f, unsigned long line)
{
    if (!line) return err_set(f->e, MURAL_ENOMEM, "%s: out of memory", f->name);
    return err_set(f->e, MURAL_ENOMEM, "%s:%lu: out of memory", f->name, line);
}


typedef struct { uint64_t *key; uint32_t *val; size_t cap, n; } htab;

static uint64_t hmix(uint64_t k)
{
    k ^= k >> 33; k *= 0xff51afd7ed558ccdULL; k ^= k >> 33;
    return k;
}

/* Finds key; inserts it with value *val if absent.  Returns 1 found, 0 inserted, -1 no memory. */
static int h_get(htab *h, uint64_t key, uint32_t *val)
{
    if (2 * (h->n + 1) > h->cap) {
        size_t nc = h->cap ? 2 * h->cap : 1024;
        htab g = { mem_calloc(nc, sizeof(uint64_t)), mem_alloc_array(nc, sizeof(uint32_t)), nc, 0 };
        if (!g.key || !g.val) { mem_free(g.key); mem_free(g.val); return -1; }
        for (size_t i = 0; i < h->cap; i++)
            if (h->key[i]) {
                size_t j = hmix(h->key[i]) & (nc - 1);
                while (g.key[j]) j = (j + 1) & (nc - 1);
                g.key[j] = h->key[i]; g.val[j] = h->val[i]; g.n++;
            }
        mem_free(h->key); mem_free(h->val);
        *h = g;
    }
    key++;   /* 0 marks an empty slot; keys are < 2^64 - 1 */
    size_t j = hmix(key) & (h->cap - 1);
    while (h->key[j]) {
        if (h->key[j] == key) { *val = h->val[j]; return 1; }
        j = (j + 1) & (h->cap - 1);
    }
    h->key[j] = key; h->val[j] = *val; h->n++;
    return 0;
}

static uint8_t u8col(float f)
{
    return f > 0 ? (f < 1 ? (uint8_t)(f * 255 + 0.5f) : 255) : 0;
}

static int build(fill *c, mesh *out)
{
    size_t np = c->pos3.n / 3, nc = c->cv.n;
    const float *P = c->pos3.p, *C = c->col3.p, *N = c->nrm3.p;
    uint32_t *cv = c->cv.p, *cn = c->cn.p;
    int split = nc > 0 && c->all_n;
    uint32_t *src = NULL, *srcn = NULL, *first_n = NULL, *first_o = NULL;
    htab h = { 0 };
    int rc = 0;
    size_t nv = np;
    if (split) {   /* map corners to (v, vn) vertices; cv is rewritten in place */
        first_n = mem_alloc_array(np ? np : 1, sizeof *first_n);
        first_o = mem_alloc_array(np ? np : 1, sizeof *first_o);
        src = mem_alloc_array(nc, sizeof *src);
        srcn = mem_alloc_array(nc, sizeof *srcn);
        if (!first_n || !first_o || !src || !srcn) { rc = fill_nomem(c, 0); goto done; }
        for (size_t i = 0; i < np; i++) first_n[i] = NONE;
        nv = 0;
        for (size_t i = 0; i < nc; i++) {
            uint32_t v = cv[i], n = cn[i], o = (uint32_t)nv;
            if (first_n[v] == NONE) { first_n[v] = n; first_o[v] = o; }
            else if (first_n[v] == n) { cv[i] = first_o[v]; continue; }
            else {
                int f = h_get(&h, (uint64_t)v << 32 | n, &o);
                if (f < 0) { rc = fill_nomem(c, 0); goto done; }
                if (f) { cv[i] = o; continue; }
            }
            src[nv] = v; srcn[nv] = n; cv[i] = o; nv++;
        }
    }
    if ((rc = mesh_init(out, nv, nc / 3, split, c->any_col)) != 0) {
        rc = rc == MURAL_ERANGE ? err_set(c->e, rc, "%s: %zu vertices after splitting by normal "
                                          "is over the limit", c->name, nv) : fill_nomem(c, 0);
        goto done;
    }
    for (size_t i = 0; i < nv; i++) {
        size_t s = split ? src[i] : i;
        memcpy(out->pos + 3 * i, P + 3 * s, 3 * sizeof(float));
        if (split) memcpy(out->nrm + 3 * i, N + 3 * (size_t)srcn[i], 3 * sizeof(float));
        if (c->any_col) {
            for (int k = 0; k < 3; k++) out->col[4 * i + (size_t)k] = u8col(C[3 * s + (size_t)k]);
            out->col[4 * i + 3] = 255;
        }
    }
    if (nc) memcpy(out->tri, cv, nc * sizeof *cv);
    else { mem_free(out->tri); out->tri = NULL; }
done:
    mem_free(first_n); mem_free(first_o); mem_free(src); mem_free(srcn);
    mem_free(h.key); mem_free(h.val);
    return rc;
}

int obj_visit(const uint8_t *buf, size_t len, const char *name, const obj_visitor *v,
              mural_error *e)
{
    if (!v) return err_set(e, MURAL_EINVAL, "obj_visit: NULL visitor");
    if (!buf && len) return err_set(e, MURAL_EINVAL, "obj_parse: NULL buffer");
    ctx c;
    memset(&c, 0, sizeof c);
    c.b = (const char *)buf; c.len = len; c.e = e; c.line = 1; c.vis = v;
    c.name = name ? name : "<memory>";
    int rc = 0;
    while (c.pos < c.len) {
        rc = statement(&c);
        if (rc < 0) break;
        if (rc == 0) {   /* a parsed statement must end the line (or start a comment) */
            const char *s;
            size_t n = token(&c, &s);
            if (n) { rc = bad(&c, "end of line", s, n); break; }
        }
        rc = 0;
        next_line(&c);
    }
    return rc;
}

static int fill_v(void *ud, unsigned long line, size_t i, const float pos[3], const float *rgb)
{
    fill *f = ud;
    (void)i;
    float *p = vec_push(&f->pos3, 3), *q = vec_push(&f->col3, 3);
    if (!p || !q) return fill_nomem(f, line);
    memcpy(p, pos, 3 * sizeof *p);
    if (rgb) { memcpy(q, rgb, 3 * sizeof *q); f->any_col = 1; }
    else q[0] = q[1] = q[2] = 1;
    return 0;
}

static int fill_vn(void *ud, unsigned long line, size_t i, const float nrm[3])
{
    fill *f = ud;
    (void)i;
    float *p = vec_push(&f->nrm3, 3);
    if (!p) return fill_nomem(f, line);
    memcpy(p, nrm, 3 * sizeof *p);
    return 0;
}

static int fill_tri(void *ud, unsigned long line, const uint32_t v[3], const uint32_t vn[3])
{
    fill *f = ud;
    uint32_t *a = vec_push(&f->cv, 3), *b = vec_push(&f->cn, 3);
    if (!a || !b) return fill_nomem(f, line);
    memcpy(a, v, 3 * sizeof *a);
    memcpy(b, vn, 3 * sizeof *b);
    if (vn[0] == NONE || vn[1] == NONE || vn[2] == NONE) f->all_n = 0;
    return 0;
}

int obj_parse(const uint8_t *buf, size_t len, const char *name, mesh *out, mural_error *e)
{
    if (!out) return err_set(e, MURAL_EINVAL, "obj_parse: NULL mesh");
    memset(out, 0, sizeof *out);
    fill c;
    memset(&c, 0, sizeof c);
    c.e = e;
    c.name = name ? name : "<memory>";
    c.pos3.size = c.col3.size = c.nrm3.size = sizeof(float);
    c.cv.size = c.cn.size = sizeof(uint32_t);
    c.all_n = 1;
    obj_visitor v = { &c, fill_v, fill_vn, fill_tri };
    int rc = obj_visit(buf, len, name, &v, e);
    if (!rc) rc = build(&c, out);
    if (rc) mesh_fini(out);
    mem_free(c.pos3.p); mem_free(c.col3.p); mem_free(c.nrm3.p);
    mem_free(c.cv.p); mem_free(c.cn.p);
    return rc;
}

int obj_load(const char *path, mesh *out, mural_error *e)
{
    return mesh_load_file(path, obj_parse, out, e);
}
