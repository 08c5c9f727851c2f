/* mural-bench-iso: an isosurface mesh for the benchmarks (scripts/bench-parallel.sh), so a
 * large real mesh need not be committed.
 *
 *   mural-bench-iso VOLUME.nhdr ISO STEP OUT.ply      (STEP: N, or NX,NY,NZ per axis)
 *
 * Marching tetrahedra over the grid sampled every STEP samples: each cell is cut into the six
 * tetrahedra of its Kuhn triangulation (the paths from corner 000 to 111 along the three
 * axes in every order; neighbouring cells then cut their shared faces the same way, so the
 * surface has no cracks), and each tetrahedron whose corners straddle ISO contributes one
 * triangle (one corner apart) or two (two and two), with vertices interpolated on its
 * edges.  Vertices on the same grid edge are shared (a hash of edge keys), so the loader's
 * smooth normals give Gouraud shading.  Triangles face away from the inside (>= ISO).
 * Positions are in world units (spacing, origin), as Mural places the volume.  Prints the
 * counts.  Exit status 0, 1 on failure, 2 on bad usage. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/mem.h"
#include "core/mesh.h"
#include "core/nrrd.h"
#include "core/ply.h"

typedef struct iso {
    const volume *v;
    int           n[3];      /* lattice points per axis */
    int           step[3];   /* samples between lattice points, per axis */
    float         level;
    uint64_t     *keys;      /* hash of edge key + 1 (0 = empty) */
    uint32_t     *vals;
    size_t        cap;
    float        *pos;
    size_t        nv, vcap;
    uint32_t     *tri;
    size_t        nt, tcap;
} iso;

static float val(const iso *s, int i, int j, int k)
{
    return volume_get(s->v, i * s->step[0], j * s->step[1], k * s->step[2]);
}

static uint64_t lat(const iso *s, int i, int j, int k)
{
    return ((uint64_t)k * (uint64_t)s->n[1] + (uint64_t)j) * (uint64_t)s->n[0] + (uint64_t)i;
}

static int grow(void **p, size_t *cap, size_t need, size_t each)
{
    if (need <= *cap) return 0;
    size_t nc = *cap ? *cap * 2 : 1 << 16;
    while (nc < need) nc *= 2;
    void *q = mem_realloc(*p, nc * each);
    if (!q) return -1;
    *p = q;
    *cap = nc;
    return 0;
}

/* The vertex on the edge between lattice points a and b (values fa >= level > fb or the
 * other way round), made once. */
static long edge_vertex(iso *s, const int a[3], const int b[3], float fa, float fb)
{
    uint64_t ka = lat(s, a[0], a[1], a[2]), kb = lat(s, b[0], b[1], b[2]);
    if (ka > kb) { uint64_t t = ka; ka = kb; kb = t; }
    /* the exact key of the edge (+1: 0 marks an empty slot), hashed by multiplication */
    uint64_t full = ka * ((uint64_t)s->n[0] * s->n[1] * s->n[2]) + kb + 1;
    size_t h = (size_t)((full * 0x9E3779B97F4A7C15ull) >> 20) & (s->cap - 1);
    while (s->keys[h]) {
        if (s->keys[h] == full) return s->vals[h];
        h = (h + 1) & (s->cap - 1);
    }
    if (s->nv * 2 >= s->cap) return -1;           /* table too full: caller grows it */
    if (grow((void **)&s->pos, &s->vcap, 3 * (s->nv + 1), sizeof(float))) return -1;
    float t = (s->level - fa) / (fb - fa);
    for (int d = 0; d < 3; d++) {
        double ga = a[d] * s->step[d], gb = b[d] * s->step[d];
        s->pos[3 * s->nv + (size_t)d] =
            (float)(s->v->origin[d] + s->v->spacing[d] * (ga + t * (gb - ga)));
    }
    s->keys[h] = full;
    s->vals[h] = (uint32_t)s->nv;
    return (long)s->nv++;
}

/* Adds triangle (a, b, c) facing away from the inside point `in` (world position). */
static int add_tri(iso *s, long a, long b, long c, const double in[3])
{
    if (a < 0 || b < 0 || c < 0) return -1;
    if (grow((void **)&s->tri, &s->tcap, 3 * (s->nt + 1), sizeof(uint32_t))) return -1;
    const float *pa = s->pos + 3 * a, *pb = s->pos + 3 * b, *pc = s->pos + 3 * c;
    double u[3], w[3], nrm[3], d = 0;
    for (int k = 0; k < 3; k++) { u[k] = pb[k] - pa[k]; w[k] = pc[k] - pa[k]; }
    nrm[0] = u[1] * w[2] - u[2] * w[1];
    nrm[1] = u[2] * w[0] - u[0] * w[2];
    nrm[2] = u[0] * w[1] - u[1] * w[0];
    for (int k = 0; k < 3; k++) d += nrm[k] * (pa[k] - in[k]);
    uint32_t *t = s->tri + 3 * s->nt;
    t[0] = (uint32_t)a;
    t[1] = (uint32_t)(d >= 0 ? b : c);
    t[2] = (uint32_t)(d >= 0 ? c : b);
    s->nt++;
    return 0;
}

static void world(const iso *s, const int p[3], double out[3])
{
    for (int d = 0; d < 3; d++) out[d] = s->v->origin[d] + s->v->spacing[d] * p[d] * s->step[d];
}

static int tetra(iso *s, int p[4][3], const float f[4])
{
    int in[4], nin = 0, out[4], nout = 0;
    for (int k = 0; k < 4; k++) {
        if (f[k] >= s->level) in[nin++] = k;
        else out[nout++] = k;
    }
    if (nin == 0 || nout == 0) return 0;
    double c[3];
    if (nin == 1 || nout == 1) {
        int lone = nin == 1 ? in[0] : out[0];
        const int *others = nin == 1 ? out : in;
        long v[3];
        for (int k = 0; k < 3; k++)
            v[k] = edge_vertex(s, p[lone], p[others[k]], f[lone], f[others[k]]);
        world(s, p[nin == 1 ? in[0] : others[0]], c);
        return add_tri(s, v[0], v[1], v[2], c);
    }
    long v00 = edge_vertex(s, p[in[0]], p[out[0]], f[in[0]], f[out[0]]);
    long v01 = edge_vertex(s, p[in[0]], p[out[1]], f[in[0]], f[out[1]]);
    long v11 = edge_vertex(s, p[in[1]], p[out[1]], f[in[1]], f[out[1]]);
    long v10 = edge_vertex(s, p[in[1]], p[out[0]], f[in[1]], f[out[0]]);
    world(s, p[in[0]], c);
    double c2[3];
    world(s, p[in[1]], c2);
    for (int d = 0; d < 3; d++) c[d] = 0.5 * (c[d] + c2[d]);
    if (add_tri(s, v00, v01, v11, c)) return -1;
    return add_tri(s, v00, v11, v10, c);
}

static int run(iso *s)
{
    static const int perm[6][3] = { { 0, 1, 2 }, { 0, 2, 1 }, { 1, 0, 2 },
                                    { 1, 2, 0 }, { 2, 0, 1 }, { 2, 1, 0 } };
    for (int k = 0; k + 1 < s->n[2]; k++)
        for (int j = 0; j + 1 < s->n[1]; j++)
            for (int i = 0; i + 1 < s->n[0]; i++) {
                float cf[8];
                int lo = 1, hi = 1;
                for (int c = 0; c < 8; c++) {
                    cf[c] = val(s, i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1));
                    if (cf[c] >= s->level) lo = 0; else hi = 0;
                }
                if (lo || hi) continue;
                for (int t = 0; t < 6; t++) {
                    int p[4][3], cur[3] = { i, j, k }, ci = 0;
                    float f[4];
                    for (int q = 0; q < 4; q++) {
                        if (q > 0) { cur[perm[t][q - 1]]++; ci |= 1 << perm[t][q - 1]; }
                        memcpy(p[q], cur, sizeof cur);
                        f[q] = cf[ci];
                    }
                    if (tetra(s, p, f)) return -1;
                }
            }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: mural-bench-iso VOLUME.nhdr ISO N|NX,NY,NZ OUT.ply\n");
        return 2;
    }
    iso s;
    memset(&s, 0, sizeof s);
    s.level = strtof(argv[2], NULL);
    int used = 0;
    if (sscanf(argv[3], "%d,%d,%d%n", &s.step[0], &s.step[1], &s.step[2], &used) == 3 && !argv[3][used]) {
    } else if (sscanf(argv[3], "%d%n", &s.step[0], &used) == 1 && !argv[3][used]) {
        s.step[1] = s.step[2] = s.step[0];
    } else {
        used = -1;
    }
    for (int d = 0; d < 3; d++)
        if (used < 0 || s.step[d] < 1 || s.step[d] > 64) {
            fprintf(stderr, "mural-bench-iso: STEP is N or NX,NY,NZ, each 1..64\n");
            return 2;
        }
    mural_error e = { 0, "" };
    volume v;
    if (nrrd_load(argv[1], &v, &e)) { fprintf(stderr, "mural-bench-iso: %s\n", e.msg); return 1; }
    s.v = &v;
    for (int d = 0; d < 3; d++) s.n[d] = (v.dim[d] - 1) / s.step[d] + 1;
    s.cap = (size_t)1 << 24;                      /* 16 Mi slots: up to 8 M vertices */
    s.keys = mem_calloc(s.cap, sizeof *s.keys);
    s.vals = mem_alloc_array(s.cap, sizeof *s.vals);
    int rc = 1;
    if (s.keys && s.vals && run(&s) == 0) {
        mesh m = { s.nv, s.nt, s.pos, NULL, NULL, s.tri };
        if (ply_write(argv[4], &m, PLY_BINARY_LE, &e) == 0) {
            printf("%zu vertices, %zu triangles\n", s.nv, s.nt);
            rc = 0;
        } else {
            fprintf(stderr, "mural-bench-iso: %s\n", e.msg);
        }
    } else {
        fprintf(stderr, "mural-bench-iso: out of memory\n");
    }
    mem_free(s.keys);
    mem_free(s.vals);
    mem_free(s.pos);
    mem_free(s.tri);
    volume_fini(&v);
    return rc;
}
