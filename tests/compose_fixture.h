/* Shared by the compositing test drivers (test_compose.c, test_compose_pipe.c): random
 * sub-images with frequent depth ties, and the per-pixel definition of the composite that
 * every strategy is checked against.  Everything is static inline so each driver takes
 * what it uses. */
#ifndef MURAL_TESTS_COMPOSE_FIXTURE_H
#define MURAL_TESTS_COMPOSE_FIXTURE_H

#include "core/image.h"
#include "render/compose/compose.h"

#include <math.h>
#include <string.h>

#define W 37
#define H 29
#define MAXP 8

static unsigned rng = 1;   /* one driver thread generates all inputs */
static inline unsigned next_rand(void)
{
    rng = rng * 1103515245u + 12345u;
    return (rng >> 8) & 0xffffff;
}

/* A sub-image on a random rectangle (sometimes none, sometimes the whole frame), with
 * random pixels of which about a quarter are clear.  Depths take only 6 values so equal
 * depths from different ranks are common and the tie rule is exercised. */
static inline void make_piece(image *im, int op, int r)
{
    memset(im, 0, sizeof *im);
    unsigned k = next_rand() % 10;
    if (k == 0 && r != 0) return;                       /* empty */
    int x0 = (int)(next_rand() % W), y0 = (int)(next_rand() % H);
    int x1 = x0 + 1 + (int)(next_rand() % (W - x0)), y1 = y0 + 1 + (int)(next_rand() % (H - y0));
    if (k == 1) { x0 = y0 = 0; x1 = W; y1 = H; }
    unsigned planes = op == COMP_DEPTH ? IMG_RGBA8 | IMG_DEPTH : IMG_RGBAF;
    assert_int_equal(image_init(im, x1 - x0, y1 - y0, planes), 0);
    im->x = x0;
    im->y = y0;
    size_t n = (size_t)im->width * im->height;
    for (size_t i = 0; i < n; i++) {
        if (next_rand() % 4 == 0) continue;             /* stays clear */
        if (op == COMP_DEPTH) {
            im->depth[i] = (float)(next_rand() % 6) / 6.0f;
            for (int c = 0; c < 4; c++) im->rgba8[4 * i + c] = (uint8_t)next_rand();
        } else {
            float a = (float)(next_rand() % 1000) / 999.0f;
            for (int c = 0; c < 3; c++) im->rgbaf[4 * i + c] = a * (float)(next_rand() % 1000) / 999.0f;
            im->rgbaf[4 * i + 3] = a;
        }
    }
}

/* The per-pixel definition of the result: depth, the fragment with the smallest depth below
 * 1 and, among equal depths, the smallest colour (bytes r, g, b, a in that order); over,
 * front-to-back accumulation. */
static inline void expected(int op, const image *pieces, int P, const int *order, image *out)
{
    unsigned planes = op == COMP_DEPTH ? IMG_RGBA8 | IMG_DEPTH : IMG_RGBAF;
    assert_int_equal(image_init(out, W, H, planes), 0);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            size_t o = (size_t)y * W + x;
            float best = 1.0f, acc[4] = { 0, 0, 0, 0 };
            for (int v = 0; v < P; v++) {
                const image *im = &pieces[order ? order[v] : v];
                if (im->width == 0 || x < im->x || y < im->y || x >= im->x + im->width ||
                    y >= im->y + im->height)
                    continue;
                size_t i = (size_t)(y - im->y) * im->width + (x - im->x);
                if (op == COMP_DEPTH) {
                    /* nearest wins; equal depths: the colour bytes r, g, b, a compared in
                     * that order, smaller wins (so the order of pieces never matters) */
                    const uint8_t *c = im->rgba8 + 4 * i;
                    if (im->depth[i] < best ||
                        (im->depth[i] == best && best < 1.0f &&
                         memcmp(c, out->rgba8 + 4 * o, 4) < 0)) {
                        best = im->depth[i];
                        out->depth[o] = best;
                        memcpy(out->rgba8 + 4 * o, c, 4);
                    }
                } else {
                    float t = 1.0f - acc[3];
                    for (int c = 0; c < 4; c++) acc[c] += t * im->rgbaf[4 * i + c];
                }
            }
            if (op == COMP_OVER) memcpy(out->rgbaf + 4 * o, acc, sizeof acc);
        }
}

/* A compressible sub-image for the zlib tests: a large rectangle (never empty) of 6 x 5
 * pixel blocks that take one of 7 values (value 0 clear), so its RLE stream repeats. */
static inline void make_smooth(image *im, int op, int r)
{
    memset(im, 0, sizeof *im);
    int x0 = r % 5, y0 = r % 3, x1 = W - r % 4;
    unsigned planes = op == COMP_DEPTH ? IMG_RGBA8 | IMG_DEPTH : IMG_RGBAF;
    assert_int_equal(image_init(im, x1 - x0, H - y0, planes), 0);
    im->x = x0;
    im->y = y0;
    for (int y = 0; y < im->height; y++)
        for (int x = 0; x < im->width; x++) {
            size_t i = (size_t)y * im->width + x;
            int v = ((x + x0) / 6 + (y + y0) / 5 + r) % 7;
            if (v == 0) continue;
            if (op == COMP_DEPTH) {
                im->depth[i] = (float)v / 8.0f;
                uint8_t c[4] = { (uint8_t)(40 * v), (uint8_t)(255 - 30 * v), (uint8_t)(17 * r), 255 };
                memcpy(im->rgba8 + 4 * i, c, 4);
            } else {
                float a = (float)v / 8.0f;
                float c[4] = { a * 0.1f * (float)v, a * 0.5f, a * (0.9f - 0.1f * (float)v), a };
                memcpy(im->rgbaf + 4 * i, c, sizeof c);
            }
        }
}

static inline double max_diff(const image *a, const image *b, int op)
{
    size_t n = (size_t)W * H;
    if (op == COMP_DEPTH)
        return memcmp(a->rgba8, b->rgba8, 4 * n) || memcmp(a->depth, b->depth, 4 * n) ? 1.0 : 0.0;
    double m = 0;
    for (size_t i = 0; i < 4 * n; i++) {
        double d = fabs((double)a->rgbaf[i] - b->rgbaf[i]);
        if (!(d <= m)) m = d;
    }
    return m;
}

#endif
