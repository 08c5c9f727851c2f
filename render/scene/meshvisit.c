/* Mesh streams: one source per kind (builtin generator, PLY or OBJ parser over a read-only
 * file mapping), each pass adapting the parser's callbacks to mv_visitor.
 *
 * Why a mapping and not chunks: the parsers work on a byte range and report line numbers
 * and byte offsets from it; a mapping gives them the whole range without a private copy.
 * Its pages are clean and file-backed: the kernel shares them with the page cache and can
 * drop them under pressure, so they are not the node's memory (a node's RSS grows only by
 * the pages touched, and those are reclaimable).  A file truncated by someone else while
 * mapped would raise SIGBUS on the lost pages: every pass first checks the file still has
 * every mapped byte (MURAL_EIO if not); only a cut during a pass itself goes unnoticed.
 * Scene files are not meant to be written during a run. */
#include "render/scene/meshvisit.h"
#include "core/fileio.h"
#include "core/mem.h"
#include "core/mesh.h"
#include "core/obj.h"
#include "core/ply.h"
#include "core/stl.h"
#include "render/scene/genmesh.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

enum { K_BUILTIN, K_PLY, K_OBJ, K_STL };

struct mv_src {
    int            kind;
    char           path[2 * SCENE_PATH_MAX + 2];   /* the file, or the builtin's name */
    const uint8_t *map;
    size_t         len;
    int            fd;           /* the mapped file, kept open to check its size (with map) */
    mesh           held;         /* STL: the merged mesh, held from mv_open to mv_close */
    mv_info        info;
};

static int map_file(mv_src *m, mural_error *e)
{
    int fd = open(m->path, O_RDONLY);
    if (fd < 0)
        return err_set(e, errno == ENOENT ? MURAL_ENOENT : MURAL_EIO, "%s: %s", m->path,
                       strerror(errno));
    struct stat st;
    int rc = 0;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        rc = err_set(e, MURAL_EIO, "%s: not a readable regular file", m->path);
    } else if (st.st_size < 0 || (unsigned long long)st.st_size > MESH_FILE_MAX) {
        rc = err_set(e, MURAL_ERANGE, "%s: %lld bytes, expected at most %zu", m->path,
                     (long long)st.st_size, MESH_FILE_MAX);
    } else if (st.st_size > 0) {
        void *p = mmap(NULL, (size_t)st.st_size, PROT_READ, MAP_PRIVATE, fd, 0);
        if (p == MAP_FAILED) {
            rc = err_set(e, MURAL_EIO, "%s: cannot map: %s", m->path, strerror(errno));
        } else {
            m->map = p;
            m->len = (size_t)st.st_size;
            file_count_read(m->len);          /* mapped to be read through once */
            posix_madvise(p, m->len, POSIX_MADV_SEQUENTIAL);
        }
    }
    if (m->map) m->fd = fd;
    else close(fd);
    return rc;
}

/* 0 if the mapped file still holds every mapped byte.  Reading a page the file no longer
 * has would raise SIGBUS, so every pass checks first; a file cut during a pass itself is
 * not caught (doc/sort-last.md). */
static int still_whole(const mv_src *m, mural_error *e)
{
    struct stat st;
    if (!m->map) return 0;
    if (fstat(m->fd, &st) != 0 || st.st_size < 0 || (unsigned long long)st.st_size < m->len)
        return err_set(e, MURAL_EIO, "%s: changed while being read (now shorter)", m->path);
    return 0;
}

/* ---- PLY -------------------------------------------------------------------------------- */

typedef struct pass {
    mv_src           *m;
    const mv_visitor *v;
    size_t            nt;            /* triangles so far */
    int               any_col, all_n;   /* OBJ counting */
    int               counting;      /* the pass of mv_open that fills m->info */
    mural_error      *e;
} pass;

/* A later pass that disagrees with the counting pass (the file was rewritten in place): the
 * callbacks are promised indices below the counts, so the pass stops. */
static int changed(pass *p)
{
    return err_set(p->e, MURAL_EIO, "%s: changed while being read", p->m->path);
}

static int tri_ok(const pass *p, const uint32_t v[3], const uint32_t *vn)
{
    const mv_info *in = &p->m->info;
    if (p->nt >= in->ntris) return 0;
    for (int k = 0; k < 3; k++)
        if (v[k] >= in->nverts || (vn && vn[k] >= in->nnormals)) return 0;
    return 1;
}

static int ply_begin(void *ud, size_t nverts, size_t nfaces, int has_n, int has_c)
{
    pass *p = ud;
    (void)nfaces;
    if (!p->counting) {
        const mv_info *in = &p->m->info;
        return nverts != in->nverts || has_n != in->has_nrm || has_c != in->has_col ? changed(p)
                                                                                    : 0;
    }
    p->m->info.nverts = nverts;
    p->m->info.has_nrm = has_n;
    p->m->info.has_col = has_c;
    return 0;
}

static int ply_vertex(void *ud, size_t i, const float pos[3], const float *nrm,
                      const uint8_t *col)
{
    pass *p = ud;
    return p->v->vertex ? p->v->vertex(p->v->ud, i, pos, nrm, col) : 0;
}

static int ply_tri(void *ud, const uint32_t t[3])
{
    pass *p = ud;
    if (!p->counting && !tri_ok(p, t, NULL)) return changed(p);
    if (!p->v->tri) { p->nt++; return 0; }
    return p->v->tri(p->v->ud, p->nt++, t, NULL);
}

/* ---- OBJ -------------------------------------------------------------------------------- */

static uint8_t u8col(float f)   /* as core/obj.c stores "v x y z r g b" colours */
{
    return f > 0 ? (f < 1 ? (uint8_t)(f * 255 + 0.5f) : 255) : 0;
}

static int obj_v(void *ud, unsigned long line, size_t i, const float pos[3], const float *rgb)
{
    pass *p = ud;
    (void)line;
    if (!p->v) {                                  /* counting */
        if (rgb) p->any_col = 1;
        p->m->info.nverts++;
        return 0;
    }
    if (i >= p->m->info.nverts || (rgb && !p->m->info.has_col)) return changed(p);
    if (!p->v->vertex) return 0;
    uint8_t c[4] = { 255, 255, 255, 255 };
    if (rgb)
        for (int k = 0; k < 3; k++) c[k] = u8col(rgb[k]);
    return p->v->vertex(p->v->ud, i, pos, NULL, p->m->info.has_col ? c : NULL);
}

static int obj_vn(void *ud, unsigned long line, size_t i, const float nrm[3])
{
    pass *p = ud;
    (void)line;
    if (!p->v) { p->m->info.nnormals++; return 0; }
    if (!p->m->info.corner_nrm) return 0;
    if (i >= p->m->info.nnormals) return changed(p);
    if (!p->v->normal) return 0;
    return p->v->normal(p->v->ud, i, nrm);
}

static int obj_tri(void *ud, unsigned long line, const uint32_t v[3], const uint32_t vn[3])
{
    pass *p = ud;
    (void)line;
    if (!p->v) {
        if (vn[0] == OBJ_NONE || vn[1] == OBJ_NONE || vn[2] == OBJ_NONE) p->all_n = 0;
        p->m->info.ntris++;
        return 0;
    }
    if (!tri_ok(p, v, p->m->info.corner_nrm ? vn : NULL)) return changed(p);
    if (!p->v->tri) { p->nt++; return 0; }
    return p->v->tri(p->v->ud, p->nt++, v, p->m->info.corner_nrm ? vn : NULL);
}

/* ---- builtin ---------------------------------------------------------------------------- */

static int gen_tri(void *ud, const uint32_t t[3])
{
    pass *p = ud;
    return p->v->tri(p->v->ud, p->nt++, t, NULL);
}

static int gen_vertex(void *ud, size_t i, const float pos[3], const float *nrm,
                      const uint8_t *col)
{
    pass *p = ud;
    return p->v->vertex(p->v->ud, i, pos, nrm, col);
}

/* ---- STL -------------------------------------------------------------------------------- */

/* An STL has no vertex list to stream: mv_open merges the corners into a held mesh (the
 * vertex records are its merged vertices), and each pass walks that mesh. */
static int stl_pass(const mv_src *m, const mv_visitor *v)
{
    const mesh *h = &m->held;
    for (size_t i = 0; v->vertex && i < h->nverts; i++) {
        int rc = v->vertex(v->ud, i, h->pos + 3 * i, NULL, NULL);
        if (rc) return rc;
    }
    for (size_t t = 0; v->tri && t < h->ntris; t++) {
        int rc = v->tri(v->ud, t, h->tri + 3 * t, NULL);
        if (rc) return rc;
    }
    return 0;
}

static int stl_open(mv_src *m, mural_error *e)
{
    int rc = map_file(m, e);
    if (rc) return rc;
    rc = stl_parse(m->map, m->len, m->path, &m->held, e);
    if (m->map) {   /* parsed: the mapping is not needed any more */
        munmap((void *)(uintptr_t)m->map, m->len);
        close(m->fd);
        m->map = NULL;
    }
    if (rc) return rc;
    m->info.nverts = m->held.nverts;
    m->info.ntris = m->held.ntris;
    return 0;
}

/* ---- sources ---------------------------------------------------------------------------- */

static int run(mv_src *m, pass *p, mural_error *e)
{
    if (m->kind == K_PLY) {
        ply_visitor v = { p, ply_begin, ply_vertex, ply_tri };
        return ply_visit(m->map, m->len, m->path, &v, e);
    }
    obj_visitor v = { p, obj_v, obj_vn, obj_tri };
    return obj_visit(m->map, m->len, m->path, &v, e);
}

int mv_open(const scene *s, int index, mv_src **out, mural_error *e)
{
    *out = NULL;
    if (!s || index < 0 || index >= s->nmeshes || index >= SCENE_MAX_MESHES)
        return err_set(e, MURAL_EINVAL, "load: no mesh %d in the scene", index);
    const char *path = s->mesh[index].path;
    mv_src *m = mem_calloc(1, sizeof *m);
    if (!m) return err_set(e, MURAL_ENOMEM, "out of memory");
    int rc = 0;
    if (strncmp(path, "builtin:", 8) == 0) {
        m->kind = K_BUILTIN;
        snprintf(m->path, sizeof m->path, "%s", path + 8);
        genmesh_counts n;
        if ((rc = genmesh_info(m->path, &n, e)) == 0) {
            m->info.nverts = n.nverts;
            m->info.ntris = n.ntris;
            m->info.has_nrm = n.normals;
            m->info.has_col = n.colors;
        }
    } else if (scene_resolve(s, path, m->path, sizeof m->path)) {
        rc = err_set(e, MURAL_ERANGE, "%s: path too long", path);
    } else if (file_has_suffix(path, ".stl")) {
        m->kind = K_STL;
        rc = stl_open(m, e);
    } else if (!file_has_suffix(path, ".ply") && !file_has_suffix(path, ".obj")) {
        rc = err_set(e, MURAL_EUNSUP, "%s: unknown mesh type (expected .ply, .obj, .stl or "
                     "builtin:)", path);
    } else {
        m->kind = file_has_suffix(path, ".ply") ? K_PLY : K_OBJ;
        if ((rc = map_file(m, e)) == 0) {
            pass p = { m, NULL, 0, 0, 1, 1, e };
            mv_visitor none = { NULL, NULL, NULL, NULL };
            if (m->kind == K_PLY) p.v = &none;
            rc = run(m, &p, e);
            if (m->kind == K_PLY) m->info.ntris = p.nt;
            if (m->kind == K_OBJ) {
                m->info.has_col = p.any_col;
                m->info.corner_nrm = m->info.ntris > 0 && p.all_n;
                if (!m->info.corner_nrm) m->info.nnormals = 0;
            }
            if (!rc && m->info.ntris > MESH_MAX_TRIS)
                rc = err_set(e, MURAL_ERANGE, "%s: more than %u triangles", m->path, MESH_MAX_TRIS);
        }
    }
    if (rc) { mv_close(m); return rc; }
    *out = m;
    return 0;
}

void mv_close(mv_src *m)
{
    if (!m) return;
    if (m->map) {
        munmap((void *)(uintptr_t)m->map, m->len);
        close(m->fd);
    }
    mesh_fini(&m->held);
    mem_free(m);
}

const mv_info *mv_get_info(const mv_src *m) { return &m->info; }

int mv_pass(mv_src *m, const mv_visitor *v, mural_error *e)
{
    if (!m || !v) return err_set(e, MURAL_EINVAL, "mv_pass: NULL argument");
    pass p = { m, v, 0, 0, 1, 0, e };
    if (m->kind == K_STL) return stl_pass(m, v);
    if (m->kind != K_BUILTIN) {
        int rc = still_whole(m, e);
        return rc ? rc : run(m, &p, e);
    }
    genmesh_visitor g = { &p, v->vertex ? gen_vertex : NULL, v->tri ? gen_tri : NULL };
    return genmesh_visit(m->path, &g, e);
}
