/* Procedural volumes.  Values are computed in double from the sample's world position, so a
 * sub-box is exactly the corresponding part of the whole grid whatever the box. */
#include "render/scene/genvol.h"

#include <math.h>
#include <string.h>

typedef enum field { FIELD_BLOBS, FIELD_ONE, FIELD_PHANTOM } field;

typedef struct genvol_def {
    const char *name;
    int         dim[3];
    vol_type    type;
    double      spacing[3];
    field       f;
} genvol_def;

static const genvol_def defs[] = {
    { "blobs",   { 128, 128, 128 }, VOL_F32, { 2.0 / 127, 2.0 / 127, 2.0 / 127 }, FIELD_BLOBS },
    { "blobs8",  { 128, 128, 128 }, VOL_U8,  { 2.0 / 127, 2.0 / 127, 2.0 / 127 }, FIELD_BLOBS },
    { "blobs16", { 128, 128, 128 }, VOL_U16, { 2.0 / 127, 2.0 / 127, 2.0 / 127 }, FIELD_BLOBS },
    { "slab",    { 16, 16, 9 },     VOL_F32, { 0.25, 0.25, 0.125 },               FIELD_ONE },
    { "phantom", { 256, 256, 256 }, VOL_U8,  { 2.0 / 255, 2.0 / 255, 2.0 / 255 }, FIELD_PHANTOM },
};
#define NDEFS ((int)(sizeof defs / sizeof defs[0]))

/* Blob centres, widths (sigma) and weights, in world units inside [-1,1]^3. */
static const double blob[][5] = {
    { -0.35, -0.30, -0.20, 0.22, 0.90 },
    {  0.40, -0.25,  0.10, 0.18, 0.80 },
    {  0.05,  0.35,  0.30, 0.25, 0.70 },
    { -0.30,  0.30, -0.45, 0.12, 1.00 },
    {  0.30,  0.40, -0.40, 0.15, 0.60 },
    {  0.00, -0.05,  0.00, 0.35, 0.35 },
    { -0.50,  0.00,  0.45, 0.10, 0.95 },
    {  0.45, -0.45, -0.50, 0.09, 1.00 },
};
#define NBLOBS ((int)(sizeof blob / sizeof blob[0]))

/* The 3D Shepp-Logan head phantom (modified intensities): per ellipsoid the added
 * intensity, semi-axes a, b, c, centre, and a rotation about z in degrees.  Edges are
 * smoothed over about two voxels and a faint low-frequency texture is added inside the
 * skull, so the values are smooth like a CT or MRI scan rather than labels. */
static const double ell[][8] = {
    {  1.0, 0.6900, 0.920, 0.810,  0.00,  0.0000,  0.00,   0 },
    { -0.8, 0.6624, 0.874, 0.780,  0.00, -0.0184,  0.00,   0 },
    { -0.2, 0.1100, 0.310, 0.220,  0.22,  0.0000,  0.00,  -8 },
    { -0.2, 0.1600, 0.410, 0.280, -0.22,  0.0000,  0.00,  28 },
    {  0.1, 0.2100, 0.250, 0.410,  0.00,  0.3500, -0.15,   0 },
    {  0.1, 0.0460, 0.046, 0.050,  0.00,  0.1000,  0.25,   0 },
    {  0.1, 0.0460, 0.046, 0.050,  0.00, -0.1000,  0.25,   0 },
    {  0.1, 0.0460, 0.023, 0.050, -0.08, -0.6050,  0.00,   0 },
    {  0.1, 0.0230, 0.023, 0.020,  0.00, -0.6060,  0.00,   0 },
    {  0.1, 0.0230, 0.046, 0.020,  0.06, -0.6050,  0.00,   0 },
};
#define NELL ((int)(sizeof ell / sizeof ell[0]))

static double phantom_at(double x, double y, double z)
{
    double s = 0.0;
    for (int i = 0; i < NELL; i++) {
        const double *e = ell[i];
        double px = x - e[4], py = y - e[5], pz = z - e[6];
        double m = e[1] > e[2] ? e[1] : e[2];
        m = (m > e[3] ? m : e[3]) * 1.05;
        if (fabs(px) > m || fabs(py) > m || fabs(pz) > m) continue;
        if (e[7] != 0) {
            double r = e[7] * 3.14159265358979323846 / 180.0, c = cos(r), sn = sin(r);
            double qx = c * px + sn * py, qy = -sn * px + c * py;
            px = qx;
            py = qy;
        }
        double q = sqrt(px * px / (e[1] * e[1]) + py * py / (e[2] * e[2]) + pz * pz / (e[3] * e[3]));
        /* 1 inside, 0 outside, a smoothstep across |q - 1| < w (w about two voxels) */
        double w = 0.016 / m, t = (q - (1.0 - w)) / (2.0 * w);
        double in = t <= 0 ? 1.0 : t >= 1 ? 0.0 : 1.0 - t * t * (3.0 - 2.0 * t);
        if (i == 1) {
            /* texture of the brain: a few percent, low frequency */
            double tex = 0.03 * sin(7.0 * x + 1.3) * sin(5.0 * y + 0.4) * sin(6.0 * z + 2.1);
            s += (e[0] + tex) * in;
        } else {
            s += e[0] * in;
        }
    }
    return s < 0 ? 0 : s > 1 ? 1 : s;
}

static double field_at(field f, double x, double y, double z)
{
    if (f == FIELD_ONE) return 1.0;
    if (f == FIELD_PHANTOM) return phantom_at(x, y, z);
    double s = 0.0;
    for (int b = 0; b < NBLOBS; b++) {
        double dx = x - blob[b][0], dy = y - blob[b][1], dz = z - blob[b][2];
        double r2 = dx * dx + dy * dy + dz * dz, sg = blob[b][3];
        s += blob[b][4] * exp(-r2 / (2.0 * sg * sg));
    }
    return s > 1.0 ? 1.0 : s;
}

static const genvol_def *find(const char *name, mural_error *e)
{
    for (int i = 0; name && i < NDEFS; i++)
        if (strcmp(defs[i].name, name) == 0) return &defs[i];
    err_set(e, MURAL_ENOENT, "builtin:%s: no such built-in volume (blobs, blobs8, blobs16, slab, phantom)",
            name ? name : "(null)");
    return NULL;
}

const char *genvol_name(int i) { return i >= 0 && i < NDEFS ? defs[i].name : NULL; }

int genvol_query(const char *name, genvol_info *out, mural_error *e)
{
    const genvol_def *d = find(name, e);
    if (!d) return MURAL_ENOENT;
    memset(out, 0, sizeof *out);
    for (int a = 0; a < 3; a++) {
        out->dim[a] = d->dim[a];
        out->spacing[a] = d->spacing[a];
        out->origin[a] = -0.5 * d->spacing[a] * (d->dim[a] - 1);
    }
    out->type = d->type;
    return 0;
}

int genvol_build(const char *name, const int lo[3], const int hi[3], volume *out,
                 mural_error *e)
{
    memset(out, 0, sizeof *out);
    genvol_info in;
    int rc = genvol_query(name, &in, e);
    if (rc) return rc;
    const genvol_def *d = find(name, NULL);
    int l[3] = { 0, 0, 0 }, h[3];
    memcpy(h, in.dim, sizeof h);
    if ((lo == NULL) != (hi == NULL))
        return err_set(e, MURAL_EINVAL, "builtin:%s: give both box corners or neither", name);
    if (lo) {
        memcpy(l, lo, sizeof l);
        memcpy(h, hi, sizeof h);
    }
    for (int a = 0; a < 3; a++)
        if (l[a] < 0 || h[a] > in.dim[a] || l[a] >= h[a])
            return err_set(e, MURAL_EINVAL, "builtin:%s: box [%d,%d) on axis %d not inside 0..%d",
                           name, l[a], h[a], a, in.dim[a]);
    rc = volume_init(out, in.dim, l, h, in.type);
    if (rc) return err_set(e, rc, "builtin:%s: cannot allocate the box", name);
    for (int a = 0; a < 3; a++) {
        out->spacing[a] = in.spacing[a];
        out->origin[a] = in.origin[a];
    }
    double scale = in.type == VOL_U8 ? 255.0 : in.type == VOL_U16 ? 65535.0 : 1.0;
    for (int k = l[2]; k < h[2]; k++)
        for (int j = l[1]; j < h[1]; j++)
            for (int i = l[0]; i < h[0]; i++) {
                double v = field_at(d->f, in.origin[0] + i * in.spacing[0],
                                    in.origin[1] + j * in.spacing[1],
                                    in.origin[2] + k * in.spacing[2]) * scale;
                if (in.type != VOL_F32) v = floor(v + 0.5);
                volume_set(out, i, j, k, (float)v);
            }
    return 0;
}

int genvol_default_tf(const char *name, tf1d *out, mural_error *e)
{
    const genvol_def *d = find(name, e);
    if (!d) return MURAL_ENOENT;
    if (d->f == FIELD_PHANTOM) {
        /* skin and skull faint white, brain tissue translucent grey-pink, the denser
         * spots warm, fluid (ventricles) clear */
        tf_point p[] = {
            { 0, 0, 0, 0, 0 },               { 30, 0, 0, 0, 0 },
            { 45, 0.9f, 0.6f, 0.5f, 0.003f }, { 58, 0.9f, 0.7f, 0.6f, 0.006f },
            { 66, 0, 0, 0, 0 },              { 70, 1.0f, 0.5f, 0.2f, 0.3f },
            { 84, 1.0f, 0.8f, 0.3f, 0.4f },  { 95, 0, 0, 0, 0 },
            { 110, 0, 0, 0, 0 },             { 255, 1.0f, 1.0f, 0.95f, 0.05f },
        };
        return tf_from_points(out, p, (int)(sizeof p / sizeof p[0]), 256, 0.02f);
    }
    if (d->f == FIELD_ONE) {
        tf_point p[] = { { 0, 0.8f, 0.4f, 0.2f, 0.05f }, { 2, 0.8f, 0.4f, 0.2f, 0.05f } };
        return tf_from_points(out, p, 2, 16, 0.1f);
    }
    tf_point p[] = {
        { 0.00f, 0.0f, 0.0f, 0.0f, 0.0f },
        { 0.20f, 0.1f, 0.2f, 0.9f, 0.0f },
        { 0.35f, 0.2f, 0.5f, 1.0f, 0.05f },
        { 0.60f, 1.0f, 0.6f, 0.1f, 0.15f },
        { 1.00f, 1.0f, 1.0f, 1.0f, 0.6f },
    };
    float scale = d->type == VOL_U8 ? 255.0f : d->type == VOL_U16 ? 65535.0f : 1.0f;
    for (int i = 0; i < 5; i++) p[i].value *= scale;
    return tf_from_points(out, p, 5, 256, 0.02f);
}
