/* Filling one set-up triangle inside one rectangle.
 *
 * Coverage: the three edge functions are evaluated exactly in 64-bit integers at each pixel
 * centre (fixed point, so the result does not depend on where the walk starts: a tile, a bin
 * or the whole frame all see the same numbers).  The top-left rule decides pixels exactly on
 * an edge: with the edge functions positive inside and y pointing down, an edge owns its
 * pixels when it goes up (dy < 0) or is horizontal going right (dy == 0, dx > 0); an edge
 * shared by two triangles runs in opposite directions in them, so exactly one owns it.
 * Attributes: barycentrics are the edge values over the area; depth is interpolated linearly
 * (window z is affine in screen space), colour perspective-correctly through 1/w. */
#include "render/raster/internal.h"
#include "render/raster/raster.h"

#include <string.h>

#define FIX  (1 << RASTER_SUBPIXEL_BITS)
#define HALF (FIX / 2)

static uint8_t to_u8(float v)
{
    if (!(v > 0.0f)) return 0;
    if (v >= 1.0f) return 255;
    return (uint8_t)(v * 255.0f + 0.5f);
}

long raster_fill(const rtri *t, img_rect r, image *im, int count_hits,
                 int (*keep)(const void *ctx, int px, int py, float z), const void *keep_ctx)
{
    int x0 = t->bx0 > r.x ? t->bx0 : r.x, x1 = t->bx1 < r.x + r.w - 1 ? t->bx1 : r.x + r.w - 1;
    int y0 = t->by0 > r.y ? t->by0 : r.y, y1 = t->by1 < r.y + r.h - 1 ? t->by1 : r.y + r.h - 1;
    if (x0 > x1 || y0 > y1) return 0;
    int64_t dx[3], dy[3], ax[3], ay[3], bias[3];
    for (int k = 0; k < 3; k++) {
        int a = (k + 1) % 3, b = (k + 2) % 3;
        dx[k] = (int64_t)t->x[b] - t->x[a];
        dy[k] = (int64_t)t->y[b] - t->y[a];
        ax[k] = t->x[a];
        ay[k] = t->y[a];
        bias[k] = (dy[k] < 0 || (dy[k] == 0 && dx[k] > 0)) ? 0 : -1;
    }
    float inva = 1.0f / (float)t->area;
    uint8_t flat[4] = { to_u8(t->c[0][0]), to_u8(t->c[0][1]), to_u8(t->c[0][2]), 255 };
    long frags = 0;
    int64_t X0 = (int64_t)x0 * FIX + HALF;
    for (int py = y0; py <= y1; py++) {
        int64_t Y = (int64_t)py * FIX + HALF;
        int64_t e[3], step[3];
        for (int k = 0; k < 3; k++) {
            e[k] = dx[k] * (Y - ay[k]) - dy[k] * (X0 - ax[k]);
            step[k] = -dy[k] * FIX;
        }
        size_t row = (size_t)(py - im->y) * (size_t)im->width;
        for (int px = x0; px <= x1; px++) {
            if (((e[0] + bias[0]) | (e[1] + bias[1]) | (e[2] + bias[2])) >= 0) {
                size_t i = row + (size_t)(px - im->x);
                uint8_t *p = im->rgba8 + 4 * i;
                frags++;
                if (count_hits) {
                    if (p[0] < 255) p[0]++;
                    p[1] = p[2] = 0;
                    p[3] = 255;
                } else {
                    float l0 = (float)e[0] * inva, l1 = (float)e[1] * inva,
                          l2 = (float)e[2] * inva;
                    float z = l0 * t->z[0] + l1 * t->z[1] + l2 * t->z[2];
                    if (z > 1.0f) z = 1.0f;
                    if (z < 0.0f) z = 0.0f;
                    if (z <= im->depth[i] && (!keep || keep(keep_ctx, px, py, z))) {   /* ties: img_depth_wins compares colours */
                        uint8_t c8[4];
                        if (t->flat) {
                            memcpy(c8, flat, 4);
                        } else {
                            float q0 = l0 * t->iw[0], q1 = l1 * t->iw[1], q2 = l2 * t->iw[2];
                            float s = 1.0f / (q0 + q1 + q2);
                            for (int c = 0; c < 3; c++)
                                c8[c] = to_u8((q0 * t->c[0][c] + q1 * t->c[1][c] +
                                               q2 * t->c[2][c]) * s);
                            c8[3] = 255;
                        }
                        if (img_depth_wins(z, c8, im->depth[i], p)) {
                            im->depth[i] = z;
                            memcpy(p, c8, 4);
                        }
                    }
                }
            }
            e[0] += step[0];
            e[1] += step[1];
            e[2] += step[2];
        }
    }
    return frags;
}
