/* 1D transfer functions: data value -> straight colour and opacity.
 *
 * The table has n entries evenly spaced over [lo, hi]; values outside clamp to the end
 * entries, values between entries interpolate linearly.  Opacity rgba[i][3] is the opacity
 * of a slab `ref_step` world units thick; a ray caster stepping dt corrects it to
 * 1 - (1 - a)^(dt / ref_step).  Fixed-size, no allocation. */
#ifndef MURAL_CORE_TF_H
#define MURAL_CORE_TF_H

#define TF_MAX 256

typedef struct tf1d {
    int   n;               /* entries in use, 2..TF_MAX */
    float lo, hi;          /* value range, lo < hi */
    float ref_step;        /* world distance the opacities refer to, > 0 */
    int   label;           /* 1: a label table (tf_from_labels): entry i is the colour of
                              the integer value lo + i, hi - lo == n - 1 */
    float rgba[TF_MAX][4]; /* straight r,g,b in [0,1], opacity in [0,1] */
} tf1d;

/* A control point of a piecewise-linear transfer function. */
typedef struct tf_point { float value, r, g, b, a; } tf_point;

/* Builds t from npoints control points sorted by value (at least 2), sampled into n
 * entries over [points[0].value, points[npoints-1].value].  Errors: MURAL_EINVAL (unsorted,
 * out of [0,1], n out of range). */
int  tf_from_points(tf1d *t, const tf_point *points, int npoints, int n, float ref_step);
/* Builds a categorical (label) table from n label colours (points[i].value an integer, each
 * value once, any order): entry 0 is transparent and stands for every value below the
 * smallest label, then one entry per integer from the smallest to the largest label (values
 * between labels transparent), then a transparent entry for every value above.  Lookups at
 * integer values are exact (no blending of neighbouring labels); non-integer values (from
 * trilinear sampling) blend the two integers around them.  Errors: MURAL_EINVAL (n < 1, a
 * colour out of [0,1], a non-integer or repeated value), MURAL_ERANGE (the visible labels,
 * opacity > 0, spanning over TF_MAX - 2 consecutive integers; transparent labels are the
 * same as none and do not count). */
int  tf_from_labels(tf1d *t, const tf_point *labels, int n, float ref_step);
/* Looks up value: out[0..3] = r, g, b, opacity (per ref_step). */
void tf_lookup(const tf1d *t, float value, float out[4]);
/* Largest opacity of t over the value range [vmin, vmax]: zero means a brick whose samples
 * all lie in that range is empty (for empty-space skipping). */
float tf_max_opacity(const tf1d *t, float vmin, float vmax);

#endif
