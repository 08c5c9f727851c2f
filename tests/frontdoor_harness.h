/* Shared by tests/test_fit.c and tests/test_aa.c (issue 15 items 2 and 15): parsing a test
 * scene, counting covered pixels, the mural-render reference frames (parse, fit the camera
 * when there is no eye, supersample, render, finish) and a parallel run checked against
 * them.  Static helpers: each driver is one file. */
#ifndef MURAL_TESTS_FRONTDOOR_HARNESS_H
#define MURAL_TESTS_FRONTDOOR_HARNESS_H

#include "core/aa.h"
#include "core/mem.h"
#include "core/ply.h"
#include "render/scene/fit.h"
#include "render/scene/info.h"
#include "render/scene/job.h"
#include "render/scene/load.h"
#include "render/scene/scenes.h"
#include "render/renderer.h"

#include <math.h>
#include <sys/stat.h>

#include "tests/run_harness.h"

#define FIX "tests/data/fixtures/nrrd/"
#define MAXF 4

static inline void parse(const char *text, scene *s)
{
    mural_error e = { 0, "" };
    if (scene_parse(text, strlen(text), "t.scene", s, &e) != 0) fail_msg("parse: %s", e.msg);
}

static inline long count_covered(const image *im)
{
    long n = 0;
    for (long i = 0; i < (long)im->width * im->height; i++)
        n += im->rgbaf ? im->rgbaf[4 * i + 3] > 0 : im->rgba8[4 * i + 3] > 0;
    return n;
}

/* ---- the parallel modes ---- */

typedef struct capture {
    image frames[MAXF];
    int   got[MAXF];
} capture;

static inline int cap_frame(void *ud, int frame, const image *im, mural_error *e)
{
    capture *c = ud;
    (void)e;
    if (frame < 0 || frame >= MAXF || c->got[frame]) return MURAL_EINVAL;
    if (image_init(&c->frames[frame], im->width, im->height, IMG_RGBA8)) return MURAL_ENOMEM;
    memcpy(c->frames[frame].rgba8, im->rgba8, (size_t)im->width * im->height * 4);
    c->got[frame] = 1;
    return 0;
}

/* The frames as mural-render makes them: parse, fit (no eye), supersample, render, finish. */
static inline int reference(const char *text, int aa, image *ref)
{
    scene s;
    parse(text, &s);
    mural_error e = { 0, "" };
    assert_int_equal(fit_scene_camera(&s, &e), 0);
    s.aa = aa;
    job_opts o;
    memset(&o, 0, sizeof o);
    o.threads = 1;
    job *j;
    assert_int_equal(job_open(&s, &o, &j, &e), 0);
    img_rect all = { 0, 0, s.width, s.height };
    assert_true(s.path.frames <= MAXF);
    for (int f = 0; f < s.path.frames; f++) {
        image im;
        assert_int_equal(job_render(j, f, all, &im, &e), 0);
        assert_int_equal(job_finish(&s, &im, 0, &ref[f], &e), 0);
        image_fini(&im);
    }
    job_close(j);
    return s.path.frames;
}

static inline int max_diff(const image *a, const image *b)
{
    int m = 0;
    for (size_t i = 0; i < (size_t)a->width * a->height * 4; i++) {
        int d = abs((int)a->rgba8[i] - (int)b->rgba8[i]);
        if (d > m) m = d;
    }
    return m;
}

/* Runs text in `mode` (compose for sort-last) on P nodes with aa; every frame within tol
 * of the reference.  Returns the run's empty-frame count. */
static inline int run_case(const char *text, int mode, const char *compose, int P, int aa, int tol)
{
    image ref[MAXF];
    int nf = reference(text, aa, ref);
    run_source src;
    text_source(&src, text);
    run_params p;
    run_params_default(&p);
    p.mode = mode;
    if (compose) snprintf(p.compose, sizeof p.compose, "%s", compose);
    p.aa = aa;
    capture cap;
    memset(&cap, 0, sizeof cap);
    run_sink sink = { &cap, cap_frame, NULL, NULL };
    run_result res;
    char err[400];
    if (harness_run(P, &p, &src, &sink, &res, err, sizeof err, NULL) != 0)
        fail_msg("%s P=%d aa %d: run failed: %s", compose ? compose : "sort-first", P, aa, err);
    assert_int_equal(res.frames, nf);
    for (int f = 0; f < nf; f++) {
        assert_true(cap.got[f]);
        assert_int_equal(cap.frames[f].width, ref[f].width);
        int d = max_diff(&cap.frames[f], &ref[f]);
        if (d > tol)
            fail_msg("%s P=%d aa %d frame %d: differs from mural-render's by %d (allowed %d)",
                     compose ? compose : "sort-first", P, aa, f, d, tol);
        image_fini(&cap.frames[f]);
        image_fini(&ref[f]);
    }
    return res.empty_frames;
}

#endif
