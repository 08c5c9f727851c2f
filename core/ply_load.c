/* PLY whole-mesh loader: ply_parse and ply_load are a visitor (core/ply.c's ply_visit) that
 * fills a mesh: vertex arrays sized from the header, triangles from one per face, grown by
 * doubling when polygons make more, trimmed at the end. */
#include "core/ply.h"
#include "core/fileio.h"
#include "core/mem.h"

#include <string.h>

typedef struct { mesh *m; size_t cap; const char *name; mural_error *e; } fill;

static int fill_begin(void *ud, size_t nverts, size_t nfaces, int has_n, int has_c)
{
    fill *f = ud;
    mesh *m = f->m;
    if (nverts > 0) {
        if (mesh_init(m, nverts, 0, has_n, has_c))
            return err_set(f->e, MURAL_ENOMEM, "%s: out of memory for %zu vertices", f->name,
                           nverts);
        if (has_c) memset(m->col, 255, m->nverts * 4);
        mem_free(m->tri);   /* mesh_init gave a placeholder; faces are sized below */
        m->tri = NULL;
    }
    if (nfaces > 0) {
        /* one triangle per face to start with; polygons grow the array */
        size_t n = nfaces > MESH_MAX_TRIS ? MESH_MAX_TRIS : nfaces;
        m->tri = mem_alloc_array(n * 3, sizeof(uint32_t));
        if (!m->tri) return err_set(f->e, MURAL_ENOMEM, "%s: out of memory", f->name);
        f->cap = n;
    }
    return 0;
}

static int fill_vertex(void *ud, size_t i, const float pos[3], const float *nrm,
                       const uint8_t *col)
{
    mesh *m = ((fill *)ud)->m;
    memcpy(m->pos + 3 * i, pos, 3 * sizeof *pos);
    if (m->nrm && nrm) memcpy(m->nrm + 3 * i, nrm, 3 * sizeof *nrm);
    if (m->col && col) memcpy(m->col + 4 * i, col, 4);
    return 0;
}

static int fill_tri(void *ud, const uint32_t t[3])
{
    fill *f = ud;
    mesh *m = f->m;
    if (m->ntris == f->cap) {
        if (m->ntris >= MESH_MAX_TRIS)
            return err_set(f->e, MURAL_ERANGE, "%s: more than %u triangles", f->name, MESH_MAX_TRIS);
        size_t nc = f->cap < 1024 ? 1024 : 2 * f->cap;
        if (nc > MESH_MAX_TRIS) nc = MESH_MAX_TRIS;
        uint32_t *q = mem_realloc(m->tri, nc * 3 * sizeof *q);
        if (!q) return err_set(f->e, MURAL_ENOMEM, "%s: out of memory for triangles", f->name);
        m->tri = q;
        f->cap = nc;
    }
    memcpy(m->tri + 3 * m->ntris++, t, 3 * sizeof *t);
    return 0;
}

int ply_parse(const uint8_t *buf, size_t len, const char *name, mesh *out, mural_error *e)
{
    if (!out) return err_set(e, MURAL_EINVAL, "ply_parse: NULL mesh");
    memset(out, 0, sizeof *out);
    fill f = { out, 0, name ? name : "<memory>", e };
    ply_visitor v = { &f, fill_begin, fill_vertex, fill_tri };
    int rc = ply_visit(buf, len, name, &v, e);
    if (!rc && f.cap > out->ntris && out->ntris > 0) {   /* give back what skipped faces left */
        uint32_t *t = mem_realloc(out->tri, out->ntris * 3 * sizeof *t);
        if (t) out->tri = t;
    } else if (!rc && out->ntris == 0) {
        mem_free(out->tri);
        out->tri = NULL;
    }
    if (rc) mesh_fini(out);
    return rc;
}

int ply_load(const char *path, mesh *out, mural_error *e)
{
    return mesh_load_file(path, ply_parse, out, e);
}
