/* Fixtures shared by the volume ray caster's test drivers (tests/test_volume.c,
 * tests/test_volume_accuracy.c): the blobs volume built once, transfer functions, views,
 * options, a checked render and pixel access into placed sub-images. */
#ifndef MURAL_TESTS_VOLUME_FIXTURES_H
#define MURAL_TESTS_VOLUME_FIXTURES_H

#include "render/scene/genvol.h"
#include "render/volume/volume.h"
#include "core/mem.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tests/test_main.h"

/* ---- fixtures ---------------------------------------------------------------------------- */

static volume blobs;          /* whole builtin:blobs, built once */

static inline const volume *get_blobs(void)
{
    if (!blobs.data) assert_int_equal(genvol_build("blobs", NULL, NULL, &blobs, NULL), 0);
    return &blobs;
}

/* A transfer function for the blobs: transparent below 0.2 (so bricks are empty there),
 * then rising opacity with changing colour. */
static inline void blobs_tf(tf1d *tf, float scale, float opacity)
{
    tf_point p[] = {
        { 0.00f, 0, 0, 0, 0 },
        { 0.20f, 0.1f, 0.2f, 0.9f, 0 },
        { 0.35f, 0.2f, 0.5f, 1.0f, 0.05f * opacity },
        { 0.60f, 1.0f, 0.6f, 0.1f, 0.15f * opacity },
        { 1.00f, 1.0f, 1.0f, 1.0f, 0.6f * opacity },
    };
    for (int i = 0; i < 5; i++) {
        p[i].value *= scale;
        if (p[i].a > 1) p[i].a = 1;
    }
    assert_int_equal(tf_from_points(tf, p, 5, 256, 0.02f), 0);
}

static inline void view_init(vr_view *v, int w, int h, vec3 eye, vec3 center, int ortho)
{
    memset(v, 0, sizeof *v);
    camera_default(&v->cam);
    v->cam.eye = eye;
    v->cam.center = center;
    v->cam.ortho = ortho;
    v->cam.ortho_height = 2.4f;
    v->cam.znear = 0.05f;
    v->width = w;
    v->height = h;
    v->ambient = 0.25f;
    v->nlights = 2;
    v->light[0].dir = v3_norm(v3(-0.5f, 0.7f, 0.5f));
    v->light[0].color = v3(0.7f, 0.7f, 0.7f);
    v->light[1].dir = v3_norm(v3(0.6f, -0.2f, 0.3f));
    v->light[1].color = v3(0.2f, 0.3f, 0.2f);
}

static inline void opts(vr_options *o, int shade, float ert)
{
    vr_options_default(o);
    o->shade = shade;
    o->ert = ert;
}

static inline void render_ok(const volume *v, const int *lo, const int *hi, const tf1d *tf,
                      const vr_view *view, const vr_options *o, image *out)
{
    mural_error e = { 0 };
    int rc = vr_render(v, lo, hi, tf, view, o, NULL, out, &e);
    if (rc) fprintf(stderr, "vr_render: %d %s\n", rc, e.msg);
    assert_int_equal(rc, 0);
}

/* Pixel (x, y) of the frame from a sub-image (clear outside it). */
static inline void pixel(const image *im, int x, int y, float out[4])
{
    int ix = x - im->x, iy = y - im->y;
    if (im->width <= 0 || ix < 0 || iy < 0 || ix >= im->width || iy >= im->height) {
        out[0] = out[1] = out[2] = out[3] = 0;
        return;
    }
    memcpy(out, im->rgbaf + 4 * ((size_t)iy * im->width + ix), 4 * sizeof(float));
}

/* The slab's samples are 1.0 over z in [-0.5, 0.5]; the transfer function is constant, so a
 * ray crossing a thickness L ends with alpha 1 - (1 - a)^(L / ref_step). */
static inline void slab_tf(tf1d *tf, float a)
{
    tf_point p[] = { { 0, 0.8f, 0.4f, 0.2f, a }, { 2, 0.8f, 0.4f, 0.2f, a } };
    assert_int_equal(tf_from_points(tf, p, 2, 16, 0.1f), 0);
}

static inline int vol_teardown(void **state)
{
    (void)state;
    volume_fini(&blobs);
    return 0;
}


#endif
