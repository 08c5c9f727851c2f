/* Shared by the sort-last run drivers (tests/test_run_sl.c, test_run_sl_pipe.c): the test
 * scenes, a sink that captures frames and stats, the single-node reference frames and the
 * per-channel difference.  Static helpers: each driver is one file. */
#ifndef MURAL_TESTS_SL_HARNESS_H
#define MURAL_TESTS_SL_HARNESS_H

#include "core/clock.h"
#include "net/comm_local.h"
#include "render/scene/job.h"
#include "render/scene/load.h"
#include "render/scene/loadvol.h"
#include "render/partition/partition.h"
#include "render/run/run.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tests/run_harness.h"

#define MAXF 4
#define MAXN 16

static const char mesh_scene[] =
    "image 80 60\n"
    "background 0.1 0.2 0.3\n"
    "eye 0 0.3 3.2\nfov 40\nnear 0.5\nfar 10\n"
    "orbit y 0 60 3\n"
    "mesh builtin:sphere\n  scale 0.5\n  translate -0.6 0 0\n  color 0.9 0.3 0.2\n"
    "mesh builtin:torus\n  scale 0.45\n  translate 0.6 0.1 0\n  shading flat\n"
    "mesh builtin:cube\n  scale 0.3\n  translate 0 -0.7 0.2\n  cull back\n";

/* The built-in volume scene's volume and transfer function at a small size; the eye, the
 * path and the centre are filled in per case. */
static const char vol_fmt[] =
    "image 40 32\n"
    "background 0.05 0.05 0.1\n"
    "eye %s\ncenter %s\nfov 50\nnear 0.05\nfar 10\n"
    "orbit y %s\n"
    "volume builtin:blobs\n"
    "  tf 0 0 0 0 0\n  tf 0.2 0.9 0.4 0.1 0\n  tf 0.4 1 0.5 0.1 0.05\n"
    "  tf 0.7 1 0.8 0.5 0.3\n  tf 1 1 1 1 0.8\n"
    "  tf_unit 0.02\n  shade on\n";

typedef struct capture {
    image     frames[MAXF];
    int       got[MAXF];
    int       nstats, ncompositors;  /* stats lines; compositor entries in them */
    long long data_bytes[MAXN];   /* per node rank, from the stats lines */
    char      last_event[512];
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

static inline void cap_stats(void *ud, const char *js)
{
    capture *c = ud;
    c->nstats++;
    for (const char *p = strstr(js, "\"role\": \"compositor\""); p;
         p = strstr(p + 1, "\"role\": \"compositor\""))
        c->ncompositors++;
    for (const char *p = strstr(js, "\"rank\": "); p; p = strstr(p + 1, "\"rank\": ")) {
        int r = atoi(p + 8);
        const char *d = strstr(p, "\"data_bytes\": ");
        if (r >= 0 && r < MAXN && d) c->data_bytes[r] = atoll(d + 14);
    }
}

static inline void cap_event(void *ud, const char *text)
{
    capture *c = ud;
    snprintf(c->last_event, sizeof c->last_event, "%s", text);
}

static inline void cap_free(capture *c)
{
    for (int i = 0; i < MAXF; i++) image_fini(&c->frames[i]);
}

/* A cluster of `nodes` render nodes whose results land in *cap (tests/run_harness.h). */
static inline int run_cluster(int nodes, const run_params *p, const run_source *src, capture *cap,
                       run_result *res, char *err, size_t errlen, int *rcs_out)
{
    run_sink sink = { cap, cap_frame, cap_stats, cap_event };
    return harness_run(nodes, p, src, &sink, res, err, errlen, rcs_out);
}

static inline void sl_params(run_params *p, const char *compose)
{
    run_params_default(p);
    p->mode = RUN_SORT_LAST;
    snprintf(p->compose, sizeof p->compose, "%s", compose);
}

/* The reference frames: one node, full frame, the same finish as the collector's. */
static inline int reference(const char *text, image *ref)
{
    scene s;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(text, strlen(text), "ref", &s, &e), 0);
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
    size_t n = (size_t)a->width * a->height * 4;
    for (size_t i = 0; i < n; i++) {
        int d = abs((int)a->rgba8[i] - (int)b->rgba8[i]);
        if (d > m) m = d;
    }
    return m;
}



/* Volume cases: an orbit from outside; the eye inside the volume; the eye exactly on the
 * boundary face of the cuts at sample 64 of x and y (face(64) = -1 + 63.5 * 2/127 = 0); the
 * eye on the sample plane of those cuts (half a voxel inside the high boxes). */
static const struct vcase { const char *name, *eye, *center, *orbit; } vcases[] = {
    { "outside", "0.8 0.9 3.6", "0 0 0", "0 90 2" },
    { "inside", "0.15 -0.1 0.3", "0.9 0.4 -0.6", "0 0 1" },
    { "on the cut face", "0 0 2.6", "0 0 0", "0 0 1" },
    { "on the cut sample plane", "0.0078740157 0.0078740157 0.9", "0.5 -0.3 -1", "0 0 1" },
};

static inline void vol_text(const struct vcase *v, char *buf, size_t cap)
{
    snprintf(buf, cap, vol_fmt, v->eye, v->center, v->orbit);
}

#endif
