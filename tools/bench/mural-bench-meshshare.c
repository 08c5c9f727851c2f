/* Benchmark for render/scene/meshshare.h: what a sort-last mesh node's filtering load costs next to
 * loading the whole mesh (render/scene/load.h), and what it holds.
 *
 * Usage: mural-bench-meshshare [MESH] [P] [repeats]   (default tests/data/bunny.ply, 8, 5;
 * MESH is a .ply, .obj or builtin:NAME, lit Gouraud so a mesh without normals gets them)
 * Prints the whole load's median time (the baseline of this run), the master's grid scan,
 * then per leaf the median share load time and its ratio to the baseline, the triangles and
 * bytes held (as a fraction of the whole mesh's) and the peak transient bytes.  Not a test:
 * it never fails on a slow number. */
#include "core/clock.h"
#include "core/err.h"
#include "core/mem.h"
#include "render/scene/load.h"
#include "render/scene/meshshare.h"
#include "render/partition/partition.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *t, int n)
{
    qsort(t, (size_t)n, sizeof t[0], cmp);
    return t[n / 2];
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "tests/data/bunny.ply";
    int P = argc > 2 ? atoi(argv[2]) : 8, reps = argc > 3 ? atoi(argv[3]) : 5;
    if (P < 1 || P > 64 || reps < 1 || reps > 64) {
        fprintf(stderr, "mural-bench-meshshare: P 1..64, repeats 1..64\n");
        return 2;
    }
    char text[600];
    snprintf(text, sizeof text, "mesh %s\n  shading gouraud\n", path);
    scene s;
    mural_error e = { 0, "" };
    int rc = scene_parse(text, strlen(text), "bench", &s, &e);
    double t[64], base;
    size_t whole = 0, ntris = 0;
    for (int i = 0; !rc && i < reps; i++) {
        mesh m;
        double t0 = clock_now();
        if ((rc = load_mesh(&s, 0, &m, &e)) != 0) break;
        t[i] = clock_now() - t0;
        whole = mesh_bytes(&m);
        ntris = m.ntris;
        mesh_fini(&m);
    }
    if (rc) { fprintf(stderr, "mural-bench-meshshare: %s\n", err_text(&e, rc)); return 1; }
    base = median(t, reps);
    printf("%s: whole load %.2f ms (baseline), %zu triangles, %zu bytes\n", path, base * 1e3,
           ntris, whole);
    ms_grid g;
    double *w = NULL;
    for (int i = 0; !rc && i < reps; i++) {
        mem_free(w);
        double t0 = clock_now();
        rc = ms_scan(&s, MS_GRID_MAX, &g, &w, &e);
        t[i] = clock_now() - t0;
    }
    part_tree tr;
    if (!rc) rc = part_kd_cells(g.n, w, P, &tr, &e);
    mem_free(w);
    if (rc) { fprintf(stderr, "mural-bench-meshshare: %s\n", err_text(&e, rc)); return 1; }
    double scan = median(t, reps);
    printf("  master grid scan %dx%dx%d: %.2f ms  ratio %.3f\n", g.n[0], g.n[1], g.n[2],
           scan * 1e3, scan / base);
    for (int l = 0; l < P && !rc; l++) {
        ms_stats st;
        for (int i = 0; !rc && i < reps; i++) {
            mesh *m;
            double t0 = clock_now();
            if ((rc = ms_load_share(&s, &g, tr.box[l], &m, &st, &e)) != 0) break;
            t[i] = clock_now() - t0;
            if (i == reps - 1) {
                double part = (double)st.tris / (double)ntris, held = (double)mesh_bytes(&m[0]);
                printf("  leaf %d: %.2f ms  ratio %.3f  %zu triangles (%.3f), %.0f bytes (%.3f "
                       "of the whole, %.3f of its triangles' share), peak transient %zu bytes\n",
                       l, median(t, reps) * 1e3, median(t, reps) / base, st.tris, part, held,
                       held / (double)whole, held / (part * (double)whole), st.peak_bytes);
            }
            load_free_meshes(m, 1);
        }
    }
    part_tree_fini(&tr);
    if (rc) { fprintf(stderr, "mural-bench-meshshare: %s\n", err_text(&e, rc)); return 1; }
    return 0;
}
