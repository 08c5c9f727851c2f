/* Transfer-function table building and lookup. */
#include "core/tf.h"
#include "core/err.h"

#include <math.h>
#include <string.h>

int tf_from_points(tf1d *t, const tf_point *p, int np, int n, float ref_step)
{
    if (np < 2 || n < 2 || n > TF_MAX || !(ref_step > 0) || !isfinite(ref_step))
        return MURAL_EINVAL;
    for (int i = 0; i < np; i++) {
        const float *c = &p[i].r;
        if (!isfinite(p[i].value)) return MURAL_EINVAL;
        for (int k = 0; k < 4; k++)
            if (!(c[k] >= 0.0f && c[k] <= 1.0f)) return MURAL_EINVAL;
        if (i > 0 && !(p[i].value >= p[i - 1].value)) return MURAL_EINVAL;
    }
    if (!(p[np - 1].value > p[0].value)) return MURAL_EINVAL;
    memset(t, 0, sizeof *t);
    t->n = n;
    t->lo = p[0].value;
    t->hi = p[np - 1].value;
    t->ref_step = ref_step;
    int seg = 0;
    for (int i = 0; i < n; i++) {
        float v = t->lo + (t->hi - t->lo) * (float)i / (float)(n - 1);
        while (seg < np - 2 && v > p[seg + 1].value) seg++;
        float d = p[seg + 1].value - p[seg].value;
        float f = d > 0 ? (v - p[seg].value) / d : 1.0f;
        if (f < 0) f = 0;
        if (f > 1) f = 1;
        const float *a = &p[seg].r, *b = &p[seg + 1].r;
        for (int k = 0; k < 4; k++) t->rgba[i][k] = a[k] + (b[k] - a[k]) * f;
    }
    return 0;
}

int tf_from_labels(tf1d *t, const tf_point *p, int n, float ref_step)
{
    if (n < 1 || !(ref_step > 0) || !isfinite(ref_step)) return MURAL_EINVAL;
    float lmin = 0, lmax = 0;
    int seen = 0;
    for (int i = 0; i < n; i++) {
        const float *c = &p[i].r;
        if (!isfinite(p[i].value) || p[i].value != floorf(p[i].value) ||
            fabsf(p[i].value) > 16777216.0f)
            return MURAL_EINVAL;
        for (int k = 0; k < 4; k++)
            if (!(c[k] >= 0.0f && c[k] <= 1.0f)) return MURAL_EINVAL;
        for (int q = 0; q < i; q++)
            if (p[q].value == p[i].value) return MURAL_EINVAL;
        if (!(p[i].a > 0)) continue;   /* a transparent label is the same as none */
        if (!seen || p[i].value < lmin) lmin = p[i].value;
        if (!seen || p[i].value > lmax) lmax = p[i].value;
        seen = 1;
    }
    if ((double)lmax - (double)lmin > (double)(TF_MAX - 3)) return MURAL_ERANGE;
    memset(t, 0, sizeof *t);
    t->label = 1;
    t->n = (int)(lmax - lmin) + 3;
    t->lo = lmin - 1.0f;
    t->hi = t->lo + (float)(t->n - 1);
    t->ref_step = ref_step;
    for (int i = 0; i < n; i++) {
        if (!(p[i].a > 0)) continue;
        int k = (int)(p[i].value - t->lo);
        t->rgba[k][0] = p[i].r;
        t->rgba[k][1] = p[i].g;
        t->rgba[k][2] = p[i].b;
        t->rgba[k][3] = p[i].a;
    }
    return 0;
}

void tf_lookup(const tf1d *t, float value, float out[4])
{
    /* a label table's entries are one value apart: exact at integers */
    float x = t->label ? value - t->lo : (value - t->lo) / (t->hi - t->lo) * (float)(t->n - 1);
    if (!(x > 0.0f)) x = 0.0f;                 /* also NaN */
    if (x > (float)(t->n - 1)) x = (float)(t->n - 1);
    int i = (int)x;
    if (i >= t->n - 1) i = t->n - 2;
    float f = x - (float)i;
    for (int k = 0; k < 4; k++) out[k] = t->rgba[i][k] + (t->rgba[i + 1][k] - t->rgba[i][k]) * f;
}

float tf_max_opacity(const tf1d *t, float vmin, float vmax)
{
    float s = t->label ? 1.0f : (float)(t->n - 1) / (t->hi - t->lo);
    float x0 = (vmin - t->lo) * s, x1 = (vmax - t->lo) * s;
    float top = (float)(t->n - 1);
    /* values outside [lo, hi] look up the end entries, so clamp both ends of the range */
    if (!(x0 > 0.0f)) x0 = 0.0f;
    if (x0 > top) x0 = top;
    if (!(x1 > 0.0f)) x1 = 0.0f;
    if (x1 > top) x1 = top;
    if (x1 < x0) x1 = x0;
    /* the interpolated curve's maximum over [x0,x1] is at an endpoint or a table entry */
    int i0 = (int)floorf(x0), i1 = (int)ceilf(x1);
    if (i1 > t->n - 1) i1 = t->n - 1;
    float m = 0.0f;
    for (int i = i0; i <= i1; i++)
        if (t->rgba[i][3] > m) m = t->rgba[i][3];
    return m;
}
