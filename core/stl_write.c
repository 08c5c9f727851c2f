/* STL writer (core/stl.h): binary little-endian or ASCII with %.9g coordinates. */
#include "core/stl.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static void put_f(unsigned char *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    for (int i = 0; i < 4; i++) p[i] = (unsigned char)(u >> (8 * i));
}

static void facet_normal(const mesh *m, size_t t, float n[3])
{
    const float *a = m->pos + 3 * m->tri[3 * t], *b = m->pos + 3 * m->tri[3 * t + 1],
                *c = m->pos + 3 * m->tri[3 * t + 2];
    double u[3], v[3];
    for (int k = 0; k < 3; k++) { u[k] = b[k] - a[k]; v[k] = c[k] - a[k]; }
    double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2],
           z = u[0] * v[1] - u[1] * v[0], l = sqrt(x * x + y * y + z * z);
    n[0] = l > 0 ? (float)(x / l) : 0;
    n[1] = l > 0 ? (float)(y / l) : 0;
    n[2] = l > 0 ? (float)(z / l) : 0;
}

int stl_write(const char *path, const mesh *m, int binary, mural_error *e)
{
    if (!path || !m || (m->ntris && (!m->pos || !m->tri)) || m->ntris > UINT32_MAX)
        return err_set(e, MURAL_EINVAL, "stl_write: bad arguments");
    for (size_t i = 0; i < 3 * m->ntris; i++)
        if (m->tri[i] >= m->nverts) return err_set(e, MURAL_EINVAL, "stl_write: bad index");
    FILE *f = fopen(path, "wb");
    if (!f) return err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno));
    int bad = 0;
    if (binary) {
        unsigned char h[84] = "binary STL written by Mural";
        uint32_t n = (uint32_t)m->ntris;
        for (int i = 0; i < 4; i++) h[80 + i] = (unsigned char)(n >> (8 * i));
        bad |= fwrite(h, 1, 84, f) != 84;
        for (size_t t = 0; t < m->ntris && !bad; t++) {
            unsigned char r[50] = { 0 };
            float nrm[3];
            facet_normal(m, t, nrm);
            for (int k = 0; k < 3; k++) put_f(r + 4 * k, nrm[k]);
            for (int v = 0; v < 3; v++)
                for (int k = 0; k < 3; k++)
                    put_f(r + 12 + 12 * v + 4 * k, m->pos[3 * m->tri[3 * t + v] + k]);
            bad |= fwrite(r, 1, 50, f) != 50;
        }
    } else {
        bad |= fprintf(f, "solid mural\n") < 0;
        for (size_t t = 0; t < m->ntris && !bad; t++) {
            float nrm[3];
            facet_normal(m, t, nrm);
            bad |= fprintf(f, "  facet normal %.9g %.9g %.9g\n    outer loop\n", nrm[0], nrm[1],
                           nrm[2]) < 0;
            for (int v = 0; v < 3; v++) {
                const float *p = m->pos + 3 * m->tri[3 * t + v];
                bad |= fprintf(f, "      vertex %.9g %.9g %.9g\n", p[0], p[1], p[2]) < 0;
            }
            bad |= fprintf(f, "    endloop\n  endfacet\n") < 0;
        }
        bad |= fprintf(f, "endsolid mural\n") < 0;
    }
    if (fclose(f) != 0) bad = 1;
    if (bad) return err_set(e, MURAL_EIO, "%s: write failed: %s", path, strerror(errno));
    return 0;
}
