/* The supersampling box filter (core/aa.h). */
#include "core/aa.h"
#include "core/err.h"

#include <string.h>

static void down_rgba8(const image *in, int n, image *out)
{
    const uint32_t nn = (uint32_t)(n * n);
    for (int y = 0; y < out->height; y++)
        for (int x = 0; x < out->width; x++) {
            uint32_t sa = 0, sc[3] = { 0, 0, 0 };
            for (int j = 0; j < n; j++) {
                const uint8_t *p = in->rgba8 + 4 * ((size_t)(y * n + j) * (size_t)in->width + (size_t)x * (size_t)n);
                for (int i = 0; i < n; i++, p += 4) {
                    sa += p[3];
                    for (int c = 0; c < 3; c++) sc[c] += (uint32_t)p[c] * p[3];
                }
            }
            uint8_t *o = out->rgba8 + 4 * ((size_t)y * (size_t)out->width + (size_t)x);
            o[3] = (uint8_t)((sa + nn / 2) / nn);
            for (int c = 0; c < 3; c++) o[c] = sa ? (uint8_t)((sc[c] + sa / 2) / sa) : 0;
        }
}

static void down_rgbaf(const image *in, int n, image *out)
{
    const float nn = (float)(n * n);
    for (int y = 0; y < out->height; y++)
        for (int x = 0; x < out->width; x++) {
            float s[4] = { 0, 0, 0, 0 };
            for (int j = 0; j < n; j++) {
                const float *p = in->rgbaf + 4 * ((size_t)(y * n + j) * (size_t)in->width + (size_t)x * (size_t)n);
                for (int i = 0; i < n; i++, p += 4)
                    for (int c = 0; c < 4; c++) s[c] += p[c];
            }
            float *o = out->rgbaf + 4 * ((size_t)y * (size_t)out->width + (size_t)x);
            for (int c = 0; c < 4; c++) o[c] = s[c] / nn;
        }
}

static void down_depth(const image *in, int n, image *out)
{
    for (int y = 0; y < out->height; y++)
        for (int x = 0; x < out->width; x++) {
            float z = 1.0f;
            for (int j = 0; j < n; j++) {
                const float *p = in->depth + (size_t)(y * n + j) * (size_t)in->width + (size_t)x * (size_t)n;
                for (int i = 0; i < n; i++)
                    if (p[i] < z) z = p[i];
            }
            out->depth[(size_t)y * (size_t)out->width + (size_t)x] = z;
        }
}

int aa_downsample(const image *in, int n, image *out)
{
    memset(out, 0, sizeof *out);
    if (n < 1 || n > AA_MAX || in->width < n || in->height < n || in->width % n ||
        in->height % n || in->x % n || in->y % n || in->x < 0 || in->y < 0)
        return MURAL_EINVAL;
    int rc = image_init(out, in->width / n, in->height / n, in->planes);
    if (rc) return rc;
    out->x = in->x / n;
    out->y = in->y / n;
    if (in->planes & IMG_RGBA8) down_rgba8(in, n, out);
    if (in->planes & IMG_RGBAF) down_rgbaf(in, n, out);
    if (in->planes & IMG_DEPTH) down_depth(in, n, out);
    return 0;
}
