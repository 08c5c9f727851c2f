/* Mesh storage helpers. */
#include "core/mesh.h"
#include "core/fileio.h"
#include "core/err.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

int mesh_init(mesh *m, size_t nverts, size_t ntris, int with_normals, int with_colors)
{
    memset(m, 0, sizeof *m);
    if (nverts > MESH_MAX_VERTS || ntris > MESH_MAX_TRIS) return MURAL_ERANGE;
    m->nverts = nverts;
    m->ntris = ntris;
    m->pos = mem_alloc_array(nverts * 3, sizeof(float));
    m->tri = mem_alloc_array(ntris * 3, sizeof(uint32_t));
    if (with_normals) m->nrm = mem_alloc_array(nverts * 3, sizeof(float));
    if (with_colors) m->col = mem_alloc(nverts * 4);
    if (!m->pos || !m->tri || (with_normals && !m->nrm) || (with_colors && !m->col)) {
        mesh_fini(m);
        return MURAL_ENOMEM;
    }
    return 0;
}

void mesh_fini(mesh *m)
{
    if (!m) return;
    mem_free(m->pos);
    mem_free(m->nrm);
    mem_free(m->col);
    mem_free(m->tri);
    memset(m, 0, sizeof *m);
}

box3 mesh_bounds(const mesh *m)
{
    box3 b = box3_empty();
    for (size_t i = 0; i < m->nverts; i++)
        b = box3_add(b, v3(m->pos[3 * i], m->pos[3 * i + 1], m->pos[3 * i + 2]));
    return b;
}

int mesh_validate(const mesh *m)
{
    for (size_t i = 0; i < 3 * m->ntris; i++)
        if (m->tri[i] >= m->nverts) return MURAL_EFORMAT;
    for (size_t i = 0; i < 3 * m->nverts; i++)
        if (!isfinite(m->pos[i])) return MURAL_EFORMAT;
    return 0;
}

int mesh_compute_normals(mesh *m)
{
    if (!m->nrm) {
        m->nrm = mem_alloc_array(m->nverts * 3, sizeof(float));
        if (!m->nrm) return MURAL_ENOMEM;
    }
    memset(m->nrm, 0, m->nverts * 3 * sizeof(float));
    for (size_t t = 0; t < m->ntris; t++) {
        const uint32_t *ix = m->tri + 3 * t;
        if (ix[0] >= m->nverts || ix[1] >= m->nverts || ix[2] >= m->nverts) continue;
        vec3 p[3];
        for (int k = 0; k < 3; k++)
            p[k] = v3(m->pos[3 * ix[k]], m->pos[3 * ix[k] + 1], m->pos[3 * ix[k] + 2]);
        vec3 n = v3_cross(v3_sub(p[1], p[0]), v3_sub(p[2], p[0]));   /* |n| = 2 * area */
        for (int k = 0; k < 3; k++) {
            float *d = m->nrm + 3 * ix[k];
            d[0] += n.x; d[1] += n.y; d[2] += n.z;
        }
    }
    for (size_t i = 0; i < m->nverts; i++) {
        vec3 n = v3_norm(v3(m->nrm[3 * i], m->nrm[3 * i + 1], m->nrm[3 * i + 2]));
        m->nrm[3 * i] = n.x; m->nrm[3 * i + 1] = n.y; m->nrm[3 * i + 2] = n.z;
    }
    return 0;
}

size_t mesh_bytes(const mesh *m)
{
    return m->nverts * 3 * sizeof(float) * (m->nrm ? 2 : 1) + (m->col ? m->nverts * 4 : 0) +
           m->ntris * 3 * sizeof(uint32_t);
}

int mesh_load_file(const char *path, mesh_parse_fn parse, mesh *out, mural_error *e)
{
    if (!out || !path || !parse) return err_set(e, MURAL_EINVAL, "mesh load: NULL argument");
    memset(out, 0, sizeof *out);
    uint8_t *buf;
    size_t n;
    int rc = file_read_all(path, MESH_FILE_MAX, &buf, &n, e);
    if (rc) return rc;
    rc = parse(buf, n, path, out, e);
    mem_free(buf);
    return rc;
}
