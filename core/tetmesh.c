/* Tetrahedral meshes: allocation with the limits checked first, validation, bounds, the
 * mean edge length, sub-meshes, and the loader that picks a format by suffix. */
#include "core/tetmesh.h"
#include "core/fileio.h"
#include "core/mem.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int tetmesh_init(tetmesh *m, size_t nverts, size_t ncells)
{
    memset(m, 0, sizeof *m);
    if (nverts > TETMESH_MAX_VERTS || ncells > TETMESH_MAX_CELLS) return MURAL_ERANGE;
    m->pos = mem_alloc_array(nverts ? 3 * nverts : 1, sizeof *m->pos);
    m->val = mem_alloc_array(nverts ? nverts : 1, sizeof *m->val);
    m->cell = mem_alloc_array(ncells ? 4 * ncells : 1, sizeof *m->cell);
    if (!m->pos || !m->val || !m->cell) {
        tetmesh_fini(m);
        return MURAL_ENOMEM;
    }
    m->nverts = nverts;
    m->ncells = ncells;
    return 0;
}

void tetmesh_fini(tetmesh *m)
{
    if (!m) return;
    mem_free(m->pos);
    mem_free(m->val);
    mem_free(m->cell);
    memset(m, 0, sizeof *m);
}

size_t tetmesh_bytes(const tetmesh *m)
{
    return m->nverts * 4 * sizeof(float) + m->ncells * 4 * sizeof(uint32_t);
}

int tetmesh_validate(const tetmesh *m)
{
    for (size_t i = 0; i < 4 * m->ncells; i++)
        if (m->cell[i] >= m->nverts) return MURAL_EFORMAT;
    for (size_t i = 0; i < 3 * m->nverts; i++)
        if (!isfinite(m->pos[i])) return MURAL_EFORMAT;
    for (size_t i = 0; i < m->nverts; i++)
        if (!isfinite(m->val[i])) return MURAL_EFORMAT;
    return 0;
}

box3 tetmesh_bounds(const tetmesh *m)
{
    box3 b = box3_empty();
    for (size_t i = 0; i < m->nverts; i++)
        b = box3_add(b, v3(m->pos[3 * i], m->pos[3 * i + 1], m->pos[3 * i + 2]));
    return b;
}

void tetmesh_range(const tetmesh *m, float *lo, float *hi)
{
    float a = 0, b = 0;
    for (size_t i = 0; i < m->nverts; i++) {
        float v = m->val[i];
        if (i == 0 || v < a) a = v;
        if (i == 0 || v > b) b = v;
    }
    *lo = a;
    *hi = b;
}

double tetmesh_mean_edge(const tetmesh *m)
{
    static const int ed[6][2] = { { 0, 1 }, { 0, 2 }, { 0, 3 }, { 1, 2 }, { 1, 3 }, { 2, 3 } };
    double sum = 0;
    for (size_t c = 0; c < m->ncells; c++)
        for (int k = 0; k < 6; k++) {
            const float *a = m->pos + 3 * (size_t)m->cell[4 * c + ed[k][0]];
            const float *b = m->pos + 3 * (size_t)m->cell[4 * c + ed[k][1]];
            double dx = (double)a[0] - b[0], dy = (double)a[1] - b[1], dz = (double)a[2] - b[2];
            sum += sqrt(dx * dx + dy * dy + dz * dz);
        }
    return m->ncells ? sum / (6.0 * (double)m->ncells) : 0.0;
}

int tetmesh_subset(const tetmesh *src, const uint8_t *keep, tetmesh *out)
{
    memset(out, 0, sizeof *out);
    uint32_t *map = mem_alloc_array(src->nverts ? src->nverts : 1, sizeof *map);
    if (!map) return MURAL_ENOMEM;
    for (size_t i = 0; i < src->nverts; i++) map[i] = UINT32_MAX;
    size_t nc = 0, nv = 0;
    for (size_t c = 0; c < src->ncells; c++) {
        if (!keep[c]) continue;
        nc++;
        for (int k = 0; k < 4; k++) map[src->cell[4 * c + k]] = 0;
    }
    for (size_t i = 0; i < src->nverts; i++)
        if (map[i] == 0) map[i] = (uint32_t)nv++;
    int rc = tetmesh_init(out, nv, nc);
    if (rc) {
        mem_free(map);
        return rc;
    }
    for (size_t i = 0; i < src->nverts; i++) {
        if (map[i] == UINT32_MAX) continue;
        memcpy(out->pos + 3 * (size_t)map[i], src->pos + 3 * i, 3 * sizeof(float));
        out->val[map[i]] = src->val[i];
    }
    size_t j = 0;
    for (size_t c = 0; c < src->ncells; c++) {
        if (!keep[c]) continue;
        for (int k = 0; k < 4; k++) out->cell[4 * j + k] = map[src->cell[4 * c + k]];
        j++;
    }
    mem_free(map);
    return 0;
}

static int load_tetgen(const char *path, int attr, tetmesh *out, mural_error *e)
{
    size_t n = strlen(path), stem = n - (file_has_suffix(path, ".node") ? 5 : 4);
    char npath[4096], epath[4096];
    if (stem + 6 > sizeof npath) return err_set(e, MURAL_EINVAL, "%s: path too long", path);
    memcpy(npath, path, stem);
    memcpy(epath, path, stem);
    strcpy(npath + stem, ".node");
    strcpy(epath + stem, ".ele");
    uint8_t *nb = NULL, *eb = NULL;
    size_t nl = 0, el = 0;
    int rc = file_read_all(npath, TETMESH_FILE_MAX, &nb, &nl, e);
    if (!rc) rc = file_read_all(epath, TETMESH_FILE_MAX, &eb, &el, e);
    if (!rc) rc = tetmesh_parse_tetgen(nb, nl, eb, el, npath, attr, out, e);
    mem_free(nb);
    mem_free(eb);
    return rc;
}

int tetmesh_load(const char *path, int attr, tetmesh *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (!path) return err_set(e, MURAL_EINVAL, "tetmesh: no path");
    if (file_has_suffix(path, ".node") || file_has_suffix(path, ".ele"))
        return load_tetgen(path, attr, out, e);
    if (!file_has_suffix(path, ".vtk"))
        return err_set(e, MURAL_EUNSUP, "%s: expected a .vtk, .node or .ele file", path);
    uint8_t *buf = NULL;
    size_t len = 0;
    int rc = file_read_all(path, TETMESH_FILE_MAX, &buf, &len, e);
    if (!rc) rc = tetmesh_parse_vtk(buf, len, path, NULL, out, e);
    mem_free(buf);
    return rc;
}
