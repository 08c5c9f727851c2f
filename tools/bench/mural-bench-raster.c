/* mural-bench-raster: software rasterizer against OSMesa on the same mesh at 1024 x 1024, a
 * small mesh (the built-in sphere, 36,864 triangles) and a 4-million-triangle one (the
 * built-in "big" sphere).  Prints triangles per second and the ratio against OSMesa measured
 * in the same run (the machine is shared: ratios, not absolute times, are the result).
 * Each figure is the best of R timed renders after one warm-up render. */
#include "render/renderer.h"
#include "render/osmesa/osmesa.h"
#include "render/scene/scenes.h"
#include "render/scene/load.h"
#include "core/clock.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *f)
{
    fprintf(f, "usage: mural-bench-raster [--size N] [--reps-small R] [--reps-big R] [--skip-big]\n"
               "Renders the built-in 'sphere' and 'big' meshes at N x N (default 1024) with the\n"
               "rasterizer (1 thread and all CPUs) and OSMesa; prints triangles per second and\n"
               "ratios.  Exit 0, or 1 if a render failed, 2 on bad usage.\n");
}

/* best wall seconds of reps renders; -1 on failure */
static double time_renderer(const renderer *r, const scene *s, const mesh *m, pool *p, int reps,
                            char *driver, size_t dlen)
{
    renderer_input in = { s, m, NULL, p, 0, { 0, 0, 0 }, { 0, 0, 0 }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    mural_error e = { 0 };
    void *st;
    if (r->prepare(&in, &st, &e)) {
        fprintf(stderr, "mural-bench-raster: %s: %s\n", r->name, e.msg);
        return -1;
    }
    img_rect full = { 0, 0, s->width, s->height };
    double best = -1;
    for (int i = 0; i <= reps; i++) {
        image im;
        double t0 = clock_now();
        int rc = r->render(st, &s->cam, s->width, s->height, full, &im, &e);
        double t = clock_now() - t0;
        if (rc) {
            fprintf(stderr, "mural-bench-raster: %s: %s\n", r->name, err_text(&e, rc));
            r->destroy(st);
            return -1;
        }
        image_fini(&im);
        if (i > 0 && (best < 0 || t < best)) best = t;
    }
    if (driver && !strcmp(r->name, "osmesa")) osmesa_driver(st, driver, dlen);
    r->destroy(st);
    return best;
}

int main(int argc, char **argv)
{
    int size = 1024, reps_small = 10, reps_big = 3, skip_big = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help")) { usage(stdout); return 0; }
        if (!strcmp(argv[i], "--skip-big")) { skip_big = 1; continue; }
        if (i + 1 >= argc) { usage(stderr); return 2; }
        int v = atoi(argv[i + 1]);
        if (!strcmp(argv[i], "--size") && v >= 16 && v <= 8192) size = v;
        else if (!strcmp(argv[i], "--reps-small") && v >= 1 && v <= 1000) reps_small = v;
        else if (!strcmp(argv[i], "--reps-big") && v >= 1 && v <= 100) reps_big = v;
        else { fprintf(stderr, "mural-bench-raster: bad option %s %s\n", argv[i], argv[i + 1]); return 2; }
        i++;
    }
    const char *names[2] = { "sphere", "big" };
    pool *p1 = NULL, *pn = NULL;
    if (pool_create(1, &p1) || pool_create(0, &pn)) { fprintf(stderr, "mural-bench-raster: no threads\n"); return 1; }
    const renderer *ras = renderer_find("raster"), *gl = renderer_find("osmesa");
    int status = 0;
    char driver[256] = "";
    printf("size %dx%d, %d CPUs; best of N renders after a warm-up\n", size, size, pool_size(pn));
    printf("%-7s %10s %-16s %10s %14s %10s\n", "mesh", "triangles", "renderer", "ms/frame",
           "Mtri/s", "vs osmesa");
    for (int k = 0; k < 2; k++) {
        if (k == 1 && skip_big) break;
        scene s;
        mural_error e = { 0 };
        mesh *m;
        scenes_get(names[k], &s);
        s.width = s.height = size;
        if (load_meshes(&s, &m, &e)) { fprintf(stderr, "mural-bench-raster: %s\n", e.msg); return 1; }
        double tris = (double)m[0].ntris;
        int reps = k ? reps_big : reps_small;
        double tg = gl->available ? time_renderer(gl, &s, m, NULL, reps, driver, sizeof driver) : -1;
        double t1 = time_renderer(ras, &s, m, p1, reps, NULL, 0);
        double tn = time_renderer(ras, &s, m, pn, reps, NULL, 0);
        if (t1 < 0 || tn < 0 || (gl->available && tg < 0)) status = 1;
        struct { const char *who; double t; } row[3] = {
            { "osmesa", tg }, { "raster 1 thread", t1 }, { "raster all CPUs", tn } };
        for (int i = 0; i < 3; i++) {
            if (row[i].t < 0) { printf("%-7s %10.0f %-16s %10s\n", names[k], tris, row[i].who, "n/a"); continue; }
            printf("%-7s %10.0f %-16s %10.2f %14.2f", names[k], tris, row[i].who, row[i].t * 1e3,
                   tris / row[i].t / 1e6);
            if (tg > 0) printf(" %9.2fx\n", tg / row[i].t);
            else printf(" %10s\n", "n/a");
        }
        load_free_meshes(m, s.nmeshes);
    }
    if (driver[0]) printf("osmesa driver: %s\n", driver);
    printf("vs osmesa = OSMesa time / this renderer's time (above 1: faster than OSMesa)\n");
    pool_destroy(p1);
    pool_destroy(pn);
    return status;
}
