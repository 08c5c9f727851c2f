/* mural-bench-tiles: what one render call of the software rasterizer costs as a function of
 * the tile, i.e. the fixed per-call overhead a sort-first node pays for every tile.
 *
 * For each scene (the test suite's skewed scene: one sphere in the upper right corner at
 * 320x240; the built-in 'skewed' and 'mesh' scenes) it times, on the calling thread, a 1x1
 * tile in the emptiest quadrant, that empty quadrant, the quadrant holding the most geometry,
 * the full frame, and the 16 tiles of a 4x4 grid.  "cold" calls follow a call with another
 * camera (nothing of the previous call can be reused); "warm" calls repeat the previous call's
 * camera (the case of a node rendering several tiles of one frame in a row).  Each figure is
 * the best of R repeats.  Printed ratios are against the full frame measured in the same run:
 * tile / full, and the 4x4 grid's summed time over one full frame (the sort-first overhead of
 * splitting the screen into 16 tasks: 1.00 would be free). */
#include "tools/lib/opts.h"
#include "render/renderer.h"
#include "render/scene/scenes.h"
#include "render/scene/load.h"
#include "core/clock.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char corner_scene[] =
    "image 320 240\n"
    "eye 0 0 4\nfov 40\nnear 0.5\nfar 10\n"
    "mesh builtin:sphere\n  scale 0.35\n  translate 0.95 0.62 0\n";

typedef struct bench {
    const renderer *r;
    void           *st;
    const scene    *s;
    camera          other;     /* a camera different from s->cam */
    int             reps;
} bench;

static void usage(FILE *f)
{
    fprintf(f, "usage: mural-bench-tiles [--reps R] [--mallopt]\n"
               "Times one rasterizer call per tile size (1x1, empty quadrant, full quadrant, full\n"
               "frame, 4x4 grid) on three scenes, cold and warm; prints ms and ratios against\n"
               "the full frame.  --mallopt: keep freed memory in the heap, as mural-node does.\n"
               "Exit 0, or 1 if a render failed, 2 on bad usage.\n");
}

static int call(bench *b, const camera *c, img_rect t, image *keep)
{
    image im;
    mural_error e = { 0 };
    int rc = renderer_render(b->r, b->st, c, b->s->width, b->s->height, t, &im, &e);
    if (rc) { fprintf(stderr, "mural-bench-tiles: %s\n", err_text(&e, rc)); return -1; }
    if (keep) *keep = im;
    else image_fini(&im);
    return 0;
}

/* best seconds of one call on tile t; warm: after a call with the same camera */
static double time_tile(bench *b, img_rect t, int warm)
{
    double best = -1;
    img_rect one = { 0, 0, 1, 1 };
    for (int i = 0; i < b->reps; i++) {
        if (call(b, warm ? &b->s->cam : &b->other, warm ? t : one, NULL)) return -1;
        double t0 = clock_now();
        if (call(b, &b->s->cam, t, NULL)) return -1;
        double dt = clock_now() - t0;
        if (best < 0 || dt < best) best = dt;
    }
    return best;
}

/* the 16 tiles of a 4x4 grid rendered in a row (the first one cold), best summed time */
static double time_grid(bench *b)
{
    int W = b->s->width, H = b->s->height;
    double best = -1;
    img_rect one = { 0, 0, 1, 1 };
    for (int i = 0; i < b->reps; i++) {
        if (call(b, &b->other, one, NULL)) return -1;
        double sum = 0;
        for (int k = 0; k < 16; k++) {
            int gx = k % 4, gy = k / 4;
            img_rect t = { gx * W / 4, gy * H / 4, (gx + 1) * W / 4 - gx * W / 4,
                           (gy + 1) * H / 4 - gy * H / 4 };
            double t0 = clock_now();
            if (call(b, &b->s->cam, t, NULL)) return -1;
            sum += clock_now() - t0;
        }
        if (best < 0 || sum < best) best = sum;
    }
    return best;
}

static int bench_scene(const char *label, const scene *s, int reps)
{
    mesh *m;
    mural_error e = { 0 };
    if (load_meshes(s, &m, &e)) { fprintf(stderr, "mural-bench-tiles: %s\n", e.msg); return 1; }
    size_t tris = 0;
    for (int i = 0; i < s->nmeshes; i++) tris += m[i].ntris;
    bench b = { renderer_find("raster"), NULL, s, s->cam, reps };
    b.other.eye.x += 0.01f;
    renderer_input in = { s, m, NULL, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    int status = 1;
    if (b.r->prepare(&in, &b.st, &e)) {
        fprintf(stderr, "mural-bench-tiles: %s\n", e.msg);
        goto out;
    }
    int W = s->width, H = s->height;
    img_rect full = { 0, 0, W, H };
    image fi;
    if (call(&b, &s->cam, full, &fi)) goto out;
    /* quadrants by covered pixels */
    img_rect q[4];
    long cov[4] = { 0, 0, 0, 0 };
    for (int k = 0; k < 4; k++) {
        q[k].x = (k % 2) * (W / 2);
        q[k].y = (k / 2) * (H / 2);
        q[k].w = k % 2 ? W - W / 2 : W / 2;
        q[k].h = k / 2 ? H - H / 2 : H / 2;
        for (int y = q[k].y; y < q[k].y + q[k].h; y++)
            for (int x = q[k].x; x < q[k].x + q[k].w; x++)
                cov[k] += fi.rgba8[4 * ((size_t)y * (size_t)W + (size_t)x) + 3] != 0;
    }
    image_fini(&fi);
    int qe = 0, qf = 0;
    for (int k = 1; k < 4; k++) {
        if (cov[k] < cov[qe]) qe = k;
        if (cov[k] > cov[qf]) qf = k;
    }
    img_rect px = { q[qe].x + q[qe].w / 2, q[qe].y + q[qe].h / 2, 1, 1 };
    struct { const char *what; img_rect t; } row[4] = {
        { "1x1 tile (empty quadrant)", px }, { "empty quadrant", q[qe] },
        { "fullest quadrant", q[qf] }, { "full frame", full } };
    printf("\n%s: %dx%d, %zu triangles; covered pixels: empty quadrant %ld, fullest %ld\n",
           label, W, H, tris, cov[qe], cov[qf]);
    printf("  %-26s %10s %8s %10s %8s\n", "call", "cold ms", "/full", "warm ms", "/full");
    double fc = time_tile(&b, full, 0), fw = time_tile(&b, full, 1);
    if (fc < 0 || fw < 0) goto out;
    for (int i = 0; i < 4; i++) {
        double c = time_tile(&b, row[i].t, 0), w = time_tile(&b, row[i].t, 1);
        if (c < 0 || w < 0) goto out;
        printf("  %-26s %10.3f %8.3f %10.3f %8.3f\n", row[i].what, c * 1e3, c / fc, w * 1e3,
               w / fc);
    }
    double g = time_grid(&b);
    if (g < 0) goto out;
    printf("  %-26s %10.3f %8.3f   (sort-first overhead: 16 tiles in a row / one full frame)\n",
           "4x4 grid, summed", g * 1e3, g / fc);
    status = 0;
out:
    if (b.st) b.r->destroy(b.st);
    load_free_meshes(m, s->nmeshes);
    return status;
}

int main(int argc, char **argv)
{
    int reps = 15, tune = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help")) { usage(stdout); return 0; }
        if (!strcmp(argv[i], "--mallopt")) { tune = 1; continue; }
        if (!strcmp(argv[i], "--reps") && i + 1 < argc && atoi(argv[i + 1]) >= 1 &&
            atoi(argv[i + 1]) <= 1000) {
            reps = atoi(argv[++i]);
            continue;
        }
        usage(stderr);
        return 2;
    }
    if (tune) opt_keep_heap();   /* --mallopt: as mural-node */
    printf("rasterizer per-call cost, calling thread only, best of %d calls, malloc %s\n", reps,
           tune ? "tuned (--mallopt)" : "default");
    scene s;
    mural_error e = { 0 };
    if (scene_parse(corner_scene, sizeof corner_scene - 1, "corner", &s, &e)) {
        fprintf(stderr, "mural-bench-tiles: %s\n", e.msg);
        return 1;
    }
    int status = bench_scene("corner (tests/test_run.c skewed scene)", &s, reps);
    const char *names[2] = { "skewed", "mesh" };
    for (int k = 0; k < 2; k++) {
        scenes_get(names[k], &s);
        char label[64];
        snprintf(label, sizeof label, "built-in '%s'", names[k]);
        status |= bench_scene(label, &s, reps);
    }
    return status;
}
