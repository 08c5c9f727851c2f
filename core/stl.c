/* STL reader (core/stl.h): the binary and ASCII parsers behind one triangle callback, and
 * the loader that merges bit-identical corners through an open-addressing hash table. */
#include "core/stl.h"
#include "core/fileio.h"
#include "core/mem.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define STL_HEADER 80

static const char *nm(const char *name) { return name ? name : "<memory>"; }

static float le_float(const uint8_t *p)
{
    uint32_t u = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
                 (uint32_t)p[3] << 24;
    float f;
    memcpy(&f, &u, 4);
    return f;
}

static uint32_t le_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* ---- binary ---- */

static int visit_binary(const uint8_t *buf, size_t len, const char *name, stl_tri_fn tri,
                        void *ud, size_t *ntris, mural_error *e)
{
    uint32_t n = le_u32(buf + STL_HEADER);
    if (n > MESH_MAX_TRIS)
        return err_set(e, MURAL_ERANGE, "%s: byte 80: expected at most %u triangles, got %lu",
                       nm(name), MESH_MAX_TRIS, (unsigned long)n);
    unsigned long long need = 84ULL + 50ULL * n;
    if (len != need)
        return err_set(e, len < need ? MURAL_ETRUNC : MURAL_EFORMAT, "%s: expected %llu bytes "
                       "for the %lu triangles byte 80 counts (84 + 50 each), got %zu",
                       nm(name), need, (unsigned long)n, len);
    if (ntris) *ntris = n;
    for (uint32_t t = 0; t < n; t++) {
        const uint8_t *p = buf + 84 + 50 * (size_t)t + 12;
        float c[3][3];
        for (int v = 0; v < 3; v++)
            for (int a = 0; a < 3; a++) {
                c[v][a] = le_float(p + 12 * v + 4 * a);
                if (!isfinite(c[v][a]))
                    return err_set(e, MURAL_EFORMAT, "%s: byte %zu: expected a finite "
                                   "coordinate (triangle %lu), got %g", nm(name),
                                   (size_t)(p - buf) + 12 * v + 4 * a, (unsigned long)t,
                                   (double)c[v][a]);
            }
        if (tri) {
            int rc = tri(ud, t, (const float(*)[3])c);
            if (rc) return rc;
        }
    }
    return 0;
}

/* ---- ASCII ---- */

typedef struct lex {
    const uint8_t *b;
    size_t len, pos;
    unsigned long line, tokline;   /* the current line; the line of the last token */
    const char *name;
    mural_error *e;
    char tok[64];
    int toolong;
} lex;

/* Next whitespace-separated token into l->tok; 0 at the end of the input. */
static int next(lex *l)
{
    while (l->pos < l->len && isspace(l->b[l->pos])) {
        if (l->b[l->pos] == '\n') l->line++;
        l->pos++;
    }
    if (l->pos >= l->len) return 0;
    l->tokline = l->line;
    size_t n = 0;
    l->toolong = 0;
    while (l->pos < l->len && !isspace(l->b[l->pos])) {
        if (n + 1 < sizeof l->tok) l->tok[n++] = (char)l->b[l->pos];
        else l->toolong = 1;
        if (l->b[l->pos] == 0) l->toolong = 1;   /* a NUL is never part of a keyword */
        l->pos++;
    }
    l->tok[n] = 0;
    return 1;
}

/* The rest of the current line (a solid's name), skipped. */
static void skip_line(lex *l)
{
    while (l->pos < l->len && l->b[l->pos] != '\n') l->pos++;
}

static int is_kw(const lex *l, const char *kw)
{
    if (l->toolong) return 0;
    size_t i = 0;
    for (; kw[i] && l->tok[i]; i++)
        if (tolower((unsigned char)l->tok[i]) != kw[i]) return 0;
    return kw[i] == 0 && l->tok[i] == 0;
}

static int expect(lex *l, const char *what)
{
    if (!next(l))
        return err_set(l->e, MURAL_ETRUNC, "%s:%lu: expected %s, got end of file", nm(l->name),
                       l->tokline, what);
    if (!is_kw(l, what))
        return err_set(l->e, MURAL_EFORMAT, "%s:%lu: expected '%s', got '%.40s'", nm(l->name),
                       l->tokline, what, l->tok);
    return 0;
}

static int number(lex *l, const char *what, float *out)
{
    if (!next(l))
        return err_set(l->e, MURAL_ETRUNC, "%s:%lu: expected %s, got end of file", nm(l->name),
                       l->tokline, what);
    char *end;
    float f = strtof(l->tok, &end);
    if (l->toolong || end == l->tok || *end || !isfinite(f))
        return err_set(l->e, MURAL_EFORMAT, "%s:%lu: expected %s (a finite number), got "
                       "'%.40s'", nm(l->name), l->tokline, what, l->tok);
    *out = f;
    return 0;
}

static int visit_ascii(const uint8_t *buf, size_t len, const char *name, stl_tri_fn tri,
                       void *ud, size_t *ntris, mural_error *e)
{
    lex l = { buf, len, 0, 1, 1, name, e, { 0 }, 0 };
    size_t t = 0;
    int rc, in_solid = 0;
    while (next(&l)) {
        if (!in_solid) {
            if (!is_kw(&l, "solid"))
                return err_set(e, MURAL_EFORMAT, "%s:%lu: expected 'solid', got '%.40s'",
                               nm(name), l.tokline, l.tok);
            skip_line(&l);
            in_solid = 1;
            continue;
        }
        if (is_kw(&l, "endsolid")) {
            skip_line(&l);
            in_solid = 0;
            continue;
        }
        if (!is_kw(&l, "facet"))
            return err_set(e, MURAL_EFORMAT, "%s:%lu: expected 'facet' or 'endsolid', got "
                           "'%.40s'", nm(name), l.tokline, l.tok);
        float nrm[3], c[3][3];
        if ((rc = expect(&l, "normal")) || (rc = number(&l, "a normal's x", &nrm[0])) ||
            (rc = number(&l, "a normal's y", &nrm[1])) ||
            (rc = number(&l, "a normal's z", &nrm[2])) || (rc = expect(&l, "outer")) ||
            (rc = expect(&l, "loop")))
            return rc;
        for (int v = 0; v < 3; v++)
            if ((rc = expect(&l, "vertex")) || (rc = number(&l, "a vertex x", &c[v][0])) ||
                (rc = number(&l, "a vertex y", &c[v][1])) ||
                (rc = number(&l, "a vertex z", &c[v][2])))
                return rc;
        if ((rc = expect(&l, "endloop")) || (rc = expect(&l, "endfacet"))) return rc;
        if (t >= MESH_MAX_TRIS)
            return err_set(e, MURAL_ERANGE, "%s:%lu: expected at most %u triangles, got more",
                           nm(name), l.tokline, MESH_MAX_TRIS);
        if (tri && (rc = tri(ud, t, (const float(*)[3])c))) return rc;
        t++;
    }
    if (in_solid)
        return err_set(e, MURAL_ETRUNC, "%s:%lu: expected 'endsolid', got end of file",
                       nm(name), l.tokline);
    if (ntris) *ntris = t;
    return 0;
}

static int starts_solid(const uint8_t *buf, size_t len)
{
    size_t i = 0;
    while (i < len && isspace(buf[i])) i++;
    if (len - i < 5) return 0;
    static const char s[] = "solid";
    for (int k = 0; k < 5; k++)
        if (tolower(buf[i + k]) != s[k]) return 0;
    return i + 5 == len || isspace(buf[i + 5]);
}

int stl_visit(const uint8_t *buf, size_t len, const char *name, stl_tri_fn tri, void *ud,
              size_t *ntris, mural_error *e)
{
    if (ntris) *ntris = 0;
    if (!buf && len) return err_set(e, MURAL_EINVAL, "stl: NULL buffer");
    if (len >= 84 && 84ULL + 50ULL * le_u32(buf + STL_HEADER) == len)
        return visit_binary(buf, len, name, tri, ud, ntris, e);
    if (starts_solid(buf, len)) return visit_ascii(buf, len, name, tri, ud, ntris, e);
    if (len >= 84) return visit_binary(buf, len, name, tri, ud, ntris, e);   /* says why */
    return err_set(e, len ? MURAL_EFORMAT : MURAL_ETRUNC, "%s: expected an STL file ('solid' "
                   "or an 84-byte binary header), got %zu bytes", nm(name), len);
}

/* ---- merging loader ---- */

typedef struct merge {
    float    *pos;
    size_t    nverts, cap;
    uint32_t *tri;
    size_t    ntris, tcap;
    uint32_t *slot;          /* hash table of vertex index + 1; 0 = empty */
    size_t    nslots;        /* a power of two */
    const char *name;
    mural_error *e;
} merge;

static size_t hash3(const uint32_t k[3])
{
    uint64_t h = 1469598103934665603ULL;
    for (int a = 0; a < 3; a++) {
        h ^= k[a];
        h *= 1099511628211ULL;
        h ^= h >> 29;
    }
    return (size_t)h;
}

static void key_of(const float p[3], uint32_t k[3])
{
    for (int a = 0; a < 3; a++) {
        float f = p[a] + 0.0f;   /* -0 -> +0 */
        memcpy(&k[a], &f, 4);
    }
}

static int rehash(merge *m, size_t nslots)
{
    uint32_t *s = mem_calloc(nslots, sizeof *s);
    if (!s) return err_set(m->e, MURAL_ENOMEM, "%s: out of memory merging vertices", nm(m->name));
    for (size_t v = 0; v < m->nverts; v++) {
        uint32_t k[3];
        key_of(m->pos + 3 * v, k);
        size_t h = hash3(k) & (nslots - 1);
        while (s[h]) h = (h + 1) & (nslots - 1);
        s[h] = (uint32_t)v + 1;
    }
    mem_free(m->slot);
    m->slot = s;
    m->nslots = nslots;
    return 0;
}

static int grow(void **p, size_t *cap, size_t need, size_t elem, const char *name,
                mural_error *e)
{
    if (need <= *cap) return 0;
    size_t c = *cap ? *cap : 64;
    while (c < need) c *= 2;
    void *q = mem_realloc(*p, c * elem);
    if (!q) return err_set(e, MURAL_ENOMEM, "%s: out of memory", nm(name));
    *p = q;
    *cap = c;
    return 0;
}

static int vertex_index(merge *m, const float p[3], uint32_t *out)
{
    uint32_t k[3];
    key_of(p, k);
    size_t h = hash3(k) & (m->nslots - 1);
    for (; m->slot[h]; h = (h + 1) & (m->nslots - 1)) {
        uint32_t k2[3];
        key_of(m->pos + 3 * (size_t)(m->slot[h] - 1), k2);
        if (k[0] == k2[0] && k[1] == k2[1] && k[2] == k2[2]) {
            *out = m->slot[h] - 1;
            return 0;
        }
    }
    if (m->nverts >= MESH_MAX_VERTS)
        return err_set(m->e, MURAL_ERANGE, "%s: expected at most %u vertices, got more",
                       nm(m->name), MESH_MAX_VERTS);
    int rc = grow((void **)&m->pos, &m->cap, m->nverts + 1, 3 * sizeof(float), m->name, m->e);
    if (rc) return rc;
    for (int a = 0; a < 3; a++) m->pos[3 * m->nverts + a] = p[a] + 0.0f;
    m->slot[h] = (uint32_t)m->nverts + 1;
    *out = (uint32_t)m->nverts++;
    if (2 * m->nverts > m->nslots) return rehash(m, 2 * m->nslots);
    return 0;
}

static int merge_tri(void *ud, size_t t, const float c[3][3])
{
    merge *m = ud;
    (void)t;
    int rc = grow((void **)&m->tri, &m->tcap, m->ntris + 1, 3 * sizeof(uint32_t), m->name, m->e);
    for (int v = 0; !rc && v < 3; v++) rc = vertex_index(m, c[v], &m->tri[3 * m->ntris + v]);
    if (!rc) m->ntris++;
    return rc;
}

int stl_parse(const uint8_t *buf, size_t len, const char *name, mesh *out, mural_error *e)
{
    if (!out) return err_set(e, MURAL_EINVAL, "stl: NULL mesh");
    memset(out, 0, sizeof *out);
    merge m = { NULL, 0, 0, NULL, 0, 0, NULL, 0, name, e };
    size_t n = 0;
    /* the count first (no callback): a bad file fails before anything is allocated */
    int rc = stl_visit(buf, len, name, NULL, NULL, &n, e);
    size_t slots = 64;
    while (!rc && slots < 2 * n && slots < ((size_t)1 << 30)) slots *= 2;
    if (!rc) rc = rehash(&m, slots);
    if (!rc) rc = grow((void **)&m.tri, &m.tcap, n ? n : 1, 3 * sizeof(uint32_t), name, e);
    if (!rc) rc = stl_visit(buf, len, name, merge_tri, &m, NULL, e);
    mem_free(m.slot);
    if (rc) {
        mem_free(m.pos);
        mem_free(m.tri);
        return rc;
    }
    /* hand the arrays over, trimmed to size (mesh_fini frees them with mem_free) */
    out->nverts = m.nverts;
    out->ntris = m.ntris;
    out->pos = m.nverts ? mem_realloc(m.pos, 3 * sizeof(float) * m.nverts) : NULL;
    if (!out->pos) out->pos = m.pos;   /* a failed shrink keeps the larger block */
    out->tri = m.ntris ? mem_realloc(m.tri, 3 * sizeof(uint32_t) * m.ntris) : NULL;
    if (!out->tri) out->tri = m.tri;
    if (!m.nverts) { mem_free(out->pos); out->pos = mem_alloc(1); }
    if (!m.ntris) { mem_free(out->tri); out->tri = mem_alloc(1); }
    if (!out->pos || !out->tri) {
        mesh_fini(out);
        return err_set(e, MURAL_ENOMEM, "%s: out of memory", nm(name));
    }
    return 0;
}

int stl_load(const char *path, mesh *out, mural_error *e)
{
    return mesh_load_file(path, stl_parse, out, e);
}
