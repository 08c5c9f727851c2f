/* Tetrahedral scenes through whole runs in one process (tests/run_harness.h): sort-first with
 * every balancer gives mural-render's frame bit for bit (nodes hold the whole mesh and
 * render tiles with the "tet" renderer); sort-last with the master's partition and every
 * compositor is within 1/255 of it, eye outside and inside the mesh. */
#include "core/err.h"
#include "core/mem.h"
#include "core/scene.h"
#include "render/scene/job.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/run_harness.h"

static const char *TEXT = "image 64 48\neye 0.3 0.2 2\nfov 35\norbit y 0 40 2\n"
                          "tetmesh bunny.vtk\n  tf 0 1 1 1 0.05\n  tf 0.2 1 0 0 0.9\n"
                          "  tf_unit 0.05\n  preint on\n";

typedef struct cap { image frames[2]; int n; } cap;

static int cap_frame(void *ud, int frame, const image *im, mural_error *e)
{
    (void)e;
    cap *c = ud;
    if (frame < 0 || frame > 1) return MURAL_EINVAL;
    image_fini(&c->frames[frame]);
    if (image_init(&c->frames[frame], im->width, im->height, IMG_RGBA8)) return MURAL_ENOMEM;
    memcpy(c->frames[frame].rgba8, im->rgba8, 4 * (size_t)im->width * (size_t)im->height);
    c->n++;
    return 0;
}

static void source(run_source *src)
{
    text_source(src, TEXT);
    snprintf(src->dir, sizeof src->dir, "tests/data/tet");
}

/* The frame one job renders whole, finished as the collector finishes frames. */
static void reference_of(const char *text, int frame, image *out)
{
    scene s;
    mural_error e = { 0 };
    assert_int_equal(scene_parse(text, strlen(text), "t.scene", &s, &e), 0);
    strcpy(s.dir, "tests/data/tet");
    job *j;
    job_opts o;
    memset(&o, 0, sizeof o);
    o.threads = 1;
    assert_int_equal(job_open(&s, &o, &j, &e), 0);
    image f;
    assert_int_equal(job_render(j, frame, (img_rect){ 0, 0, 64, 48 }, &f, &e), 0);
    assert_int_equal(job_finish(&s, &f, 0, out, &e), 0);
    image_fini(&f);
    job_close(j);
}

static void reference(int frame, image *out) { reference_of(TEXT, frame, out); }

static void test_sort_first(void **state)
{
    (void)state;
    run_source src;
    source(&src);
    image ref[2];
    reference(0, &ref[0]);
    reference(1, &ref[1]);
    const char *bal[2] = { "static", "dynamic" };
    for (int b = 0; b < 2; b++) {
        run_params p;
        run_params_default(&p);
        p.mode = RUN_SORT_FIRST;
        snprintf(p.balance, sizeof p.balance, "%s", bal[b]);
        p.threads = 1;
        cap c;
        memset(&c, 0, sizeof c);
        run_sink sink = { &c, cap_frame, NULL, NULL };
        run_result res;
        char err[400];
        int rc = harness_run(2, &p, &src, &sink, &res, err, sizeof err, NULL);
        if (rc) fail_msg("%s: %s", bal[b], err);
        assert_int_equal(c.n, 2);
        for (int f = 0; f < 2; f++)
            assert_memory_equal(c.frames[f].rgba8, ref[f].rgba8, 4 * 64 * 48);
        image_fini(&c.frames[0]);
        image_fini(&c.frames[1]);
    }
    image_fini(&ref[0]);
    image_fini(&ref[1]);
}

static int maxdiff8(const image *a, const image *b)
{
    int d = 0;
    for (size_t i = 0; i < 4 * (size_t)a->width * (size_t)a->height; i++) {
        int x = abs((int)a->rgba8[i] - (int)b->rgba8[i]);
        if (x > d) d = x;
    }
    return d;
}

/* Sort-last: the master's partition, each node its share with ghosts and rays clipped to its
 * region, every compositor: within 1/255 of the one-node frames; the first scene
 * pre-integrated with the eye outside, the second sampled with frame 0's eye inside the
 * bunny (in cell terms: checked when the test was written) and frame 1's outside. */
static void test_sort_last(void **state)
{
    (void)state;
    static const char *inside = "image 64 48\neye 0 -0.05 0\ncenter 0.3 0 1\nfov 90\nnear 0.01\n"
                                "orbit y 0 30 2\ntetmesh bunny.node\n  tf 0 1 1 1 0.05\n"
                                "  tf 0.2 1 0 0 0.9\n  tf_unit 0.05\n";
    const char *texts[2] = { TEXT, inside };
    for (int sc = 0; sc < 2; sc++) {
        const char *t = texts[sc];
        run_source src;
        text_source(&src, t);
        snprintf(src.dir, sizeof src.dir, "tests/data/tet");
        image ref[2];
        reference_of(t, 0, &ref[0]);
        reference_of(t, 1, &ref[1]);
        static const struct { int P; const char *comp; int C; } cases[] = {
            { 2, "direct", 0 }, { 3, "bswap", 0 }, { 4, "tree", 0 }, { 8, "bswap", 0 }, { 4, "tree", 2 },
        };
        for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
            run_params p;
            run_params_default(&p);
            p.mode = RUN_SORT_LAST;
            p.threads = 1;
            snprintf(p.compose, sizeof p.compose, "%s", cases[k].comp);
            p.compositors = cases[k].C;
            cap c;
            memset(&c, 0, sizeof c);
            run_sink sink = { &c, cap_frame, NULL, NULL };
            run_result res;
            char err[400];
            int rc = harness_run(cases[k].P + cases[k].C, &p, &src, &sink, &res, err, sizeof err, NULL);
            if (rc) fail_msg("scene %d P %d %s C %d: %s", sc, cases[k].P, cases[k].comp, cases[k].C, err);
            assert_int_equal(c.n, 2);
            for (int f = 0; f < 2; f++) {
                int d = maxdiff8(&c.frames[f], &ref[f]);
                print_message("scene %d P %d %s C %d frame %d: max difference %d/255\n", sc,
                              cases[k].P, cases[k].comp, cases[k].C, f, d);
                if (d > 1) fail_msg("sort-last differs by %d/255", d);
            }
            image_fini(&c.frames[0]);
            image_fini(&c.frames[1]);
        }
        image_fini(&ref[0]);
        image_fini(&ref[1]);
    }
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sort_first),
        cmocka_unit_test(test_sort_last),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("tet_run", tests, NULL, NULL);
}
