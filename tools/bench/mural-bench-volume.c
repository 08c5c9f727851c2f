/* mural-bench-volume: speed against accuracy of the volume ray caster.
 *
 *   mural-bench-volume                 quick run (make bench): builtin:blobs at 128x128,
 *                                      times of the speed settings as ratios against the
 *                                      plain caster (no skipping, no termination) measured
 *                                      in the same run, and their PSNR against the reference
 *   mural-bench-volume --sweep [--data blobs,liver] [--liver PATH] [--size N] [--reps N]
 *                      [--steps 2,1,0.5,0.25] [--erts 1,0.98,0.9] [--ref-step 0.125]
 *                      [--brick N] [--no-shade] [--ref-check STEP]
 *                      [--csv FILE] [--ppm-dir DIR]
 *                                      the sweep behind doc/volume-sweep.csv: every step
 *                                      (in voxels, i.e. times the smallest spacing) x
 *                                      termination threshold (1 = off) x skipping off,
 *                                      on, on with the pre-integrated table (preint);
 *                                      --brick sets the skipping grid's brick side (0 =
 *                                      the caster's default), --ref-check also renders a
 *                                      reference at STEP voxels and prints its PSNR
 *                                      against the one used
 *
 *   mural-bench-volume --export NAME OUT.nhdr
 *                                      writes builtin:NAME (blobs8, phantom: uint8) as a
 *                                      detached raw NRRD with no space origin (the first
 *                                      sample at the world origin, what the peer scripts
 *                                      of scripts/bench-volume-peer.sh assume)
 *
 * Time is process CPU time of one single-threaded render, best of --reps.  PSNR is
 * 10 log10(1 / MSE) over the premultiplied R, G, B, A of every pixel of the frame against
 * the reference mode (double precision, step --ref-step voxels, no termination, no
 * skipping, rendered with 2 threads and not timed). */
#include "render/scene/genvol.h"
#include "render/scene/loadvol.h"
#include "render/volume/volume.h"
#include "core/clock.h"
#include "core/err.h"
#include "core/mem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAXLIST 16

typedef struct dataset {
    const char *name;
    volume      v;
    tf1d        tf;
    vr_view     view;
    int         shade;
    vr_bricks  *bricks;     /* built once, like the renderer's prepare() does */
} dataset;

static void die(const char *what, int rc, const mural_error *e)
{
    fprintf(stderr, "mural-bench-volume: %s: %s\n", what, err_text(e, rc));
    exit(1);
}

static int parse_list(const char *s, double *out)
{
    int n = 0;
    char *end;
    while (*s && n < MAXLIST) {
        out[n++] = strtod(s, &end);
        if (end == s) break;
        s = *end == ',' ? end + 1 : end;
    }
    return n;
}

static void lights(vr_view *v)
{
    v->ambient = 0.3f;
    v->nlights = 1;
    v->light[0].dir = v3_norm(v3_sub(v->cam.eye, v->cam.center));
    v->light[0].dir = v3_norm(v3_add(v->light[0].dir, v3(0.3f, 0.4f, 0.2f)));
    v->light[0].color = v3(0.75f, 0.75f, 0.75f);
}

static void setup_blobs(dataset *d, int size)
{
    mural_error e = { 0 };
    int rc = genvol_build("blobs", NULL, NULL, &d->v, &e);
    if (!rc) rc = genvol_default_tf("blobs", &d->tf, &e);
    if (rc) die("builtin:blobs", rc, &e);
    d->name = "blobs";
    memset(&d->view, 0, sizeof d->view);
    camera_default(&d->view.cam);
    d->view.cam.eye = v3(1.6f, 1.1f, 2.6f);
    d->view.width = d->view.height = size;
    lights(&d->view);
    d->shade = 1;
    d->bricks = NULL;
}

/* Labels of the CGAL liver: 0 background, 85 (small, ~18k voxels), 127 (~314k), 255 the
 * liver (~3.2M).  Narrow peaks keep the interpolated 0..255 boundary from painting the
 * liver's surface with the colours of the labels in between. */
static int setup_liver(dataset *d, const char *path, int size)
{
    static scene s;
    memset(&s, 0, sizeof s);
    s.nvolumes = 1;
    snprintf(s.vol[0].path, sizeof s.vol[0].path, "%s", path);
    mural_error e = { 0 };
    int rc = load_volume(&s, 0, NULL, NULL, &d->v, &e);
    if (rc) {
        fprintf(stderr, "mural-bench-volume: %s: %s (skipping the liver)\n", path, err_text(&e, rc));
        return rc;
    }
    tf_point p[] = {
        { 0, 0, 0, 0, 0 },          { 78, 0, 0, 0, 0 },
        { 82, 1.0f, 0.9f, 0.2f, 0.9f }, { 88, 1.0f, 0.9f, 0.2f, 0.9f }, { 92, 0, 0, 0, 0 },
        { 117, 0, 0, 0, 0 },        { 122, 0.2f, 0.5f, 1.0f, 0.5f },
        { 132, 0.2f, 0.5f, 1.0f, 0.5f }, { 137, 0, 0, 0, 0 },
        { 200, 0, 0, 0, 0 },        { 255, 0.8f, 0.3f, 0.25f, 0.06f },
    };
    rc = tf_from_points(&d->tf, p, (int)(sizeof p / sizeof p[0]), 256, 1.0f);
    if (rc) die("liver transfer function", rc, NULL);
    d->name = "liver";
    double c[3], r2 = 0;
    for (int a = 0; a < 3; a++) {
        double ext = (d->v.dim[a] - 1) * d->v.spacing[a];
        c[a] = d->v.origin[a] + 0.5 * ext;
        r2 += 0.25 * ext * ext;
    }
    memset(&d->view, 0, sizeof d->view);
    camera_default(&d->view.cam);
    d->view.cam.center = v3((float)c[0], (float)c[1], (float)c[2]);
    vec3 dir = v3_norm(v3(0.35f, -0.85f, -0.45f));
    float dist = (float)(sqrt(r2) / sin(20.0 * 3.14159265358979 / 180.0)) * 0.62f;
    d->view.cam.eye = v3_add(d->view.cam.center, v3_scale(dir, dist));
    d->view.cam.up = v3(0, 0, -1);
    d->view.cam.znear = 1.0f;
    d->view.cam.zfar = 4000.0f;
    d->view.width = d->view.height = size;
    lights(&d->view);
    d->shade = 1;
    d->bricks = NULL;
    return 0;
}

static double minspacing(const volume *v)
{
    double m = v->spacing[0];
    for (int a = 1; a < 3; a++) m = v->spacing[a] < m ? v->spacing[a] : m;
    return m;
}

static void render(const dataset *d, const vr_options *o, image *out)
{
    mural_error e = { 0 };
    int rc = vr_render(&d->v, NULL, NULL, &d->tf, &d->view, o, d->bricks, out, &e);
    if (rc) die(d->name, rc, &e);
}

/* Pixel of a sub-image placed in the frame, clear outside. */
static const float *px(const image *im, int x, int y)
{
    static const float zero[4] = { 0, 0, 0, 0 };
    int ix = x - im->x, iy = y - im->y;
    if (im->width <= 0 || ix < 0 || iy < 0 || ix >= im->width || iy >= im->height) return zero;
    return im->rgbaf + 4 * ((size_t)iy * im->width + ix);
}

static double psnr(const image *a, const image *b, int w, int h)
{
    double se = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            const float *p = px(a, x, y), *q = px(b, x, y);
            for (int k = 0; k < 4; k++) se += (double)(p[k] - q[k]) * (p[k] - q[k]);
        }
    double mse = se / (4.0 * w * h);
    return mse > 0 ? 10.0 * log10(1.0 / mse) : 999.0;
}

static void write_ppm(const char *path, const image *im, int w, int h)
{
    FILE *f = fopen(path, "wb");
    if (!f) return;
    fprintf(f, "P6\n%d %d\n255\n", w, h);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            const float *p = px(im, x, y);
            for (int k = 0; k < 3; k++) {
                double v = p[k] + (1.0 - p[3]) * 0.08;   /* over a dark grey */
                int b = (int)(v * 255.0 + 0.5);
                fputc(b < 0 ? 0 : b > 255 ? 255 : b, f);
            }
        }
    fclose(f);
}

/* Best-of-reps CPU seconds of one single-threaded render; *out keeps the last image. */
static double timed(const dataset *d, const vr_options *o, int reps, image *out, vr_stats *st)
{
    double best = INFINITY;
    vr_options oo = *o;
    oo.threads = 1;
    oo.pool = NULL;
    oo.stats = st;
    for (int r = 0; r < reps; r++) {
        image_fini(out);
        double t0 = clock_process_cpu();
        render(d, &oo, out);
        double t = clock_process_cpu() - t0;
        if (t < best) best = t;
    }
    return best;
}

static void reference(const dataset *d, double ref_step, image *out)
{
    vr_options o;
    vr_options_default(&o);
    o.reference = 1;
    o.shade = d->shade;
    o.step = ref_step * minspacing(&d->v);
    o.threads = 2;
    render(d, &o, out);
}

static int quick(void)
{
    dataset d;
    setup_blobs(&d, 128);
    mural_error e = { 0 };
    int rc = vr_bricks_create(&d.v, 0, &d.bricks, &e);
    if (rc) die("bricks", rc, &e);
    image ref = { 0 };
    reference(&d, 0.125, &ref);
    vr_options base;
    vr_options_default(&base);
    base.shade = d.shade;
    base.skip = 0;
    base.ert = 1.0f;
    image im = { 0 };
    vr_stats st;
    double t0 = timed(&d, &base, 3, &im, &st);
    printf("volume caster, builtin:blobs 128x128, step 0.5 voxel, shaded, 1 thread\n");
    printf("  plain (no skipping, no termination): %.1f ms CPU, PSNR %.1f dB (baseline)\n",
           t0 * 1e3, psnr(&im, &ref, 128, 128));
    struct { const char *what; int skip; float ert; } cfg[] = {
        { "skipping", 1, 1.0f }, { "termination 0.99", 0, 0.99f }, { "both", 1, 0.99f },
    };
    for (int i = 0; i < 3; i++) {
        vr_options o = base;
        o.skip = cfg[i].skip;
        o.ert = cfg[i].ert;
        double t = timed(&d, &o, 3, &im, &st);
        printf("  %-18s time ratio %.3f, PSNR %.1f dB\n", cfg[i].what, t / t0,
               psnr(&im, &ref, 128, 128));
    }
    image_fini(&im);
    image_fini(&ref);
    vr_bricks_destroy(d.bricks);
    volume_fini(&d.v);
    return 0;
}

static int export_builtin(const char *name, const char *out)
{
    volume v;
    mural_error e = { 0 };
    int rc = genvol_build(name, NULL, NULL, &v, &e);
    if (rc) die(name, rc, &e);
    if (v.type != VOL_U8) {
        fprintf(stderr, "mural-bench-volume: builtin:%s is not uint8\n", name);
        return 1;
    }
    char raw[1024];
    snprintf(raw, sizeof raw, "%s.raw", out);
    const char *base = strrchr(raw, '/');
    base = base ? base + 1 : raw;
    FILE *f = fopen(out, "w"), *g = fopen(raw, "wb");
    if (!f || !g) { perror(out); return 1; }
    fprintf(f, "NRRD0004\n# builtin:%s written by mural-bench-volume --export\ntype: uint8\n"
            "dimension: 3\nsizes: %d %d %d\nspacings: %.17g %.17g %.17g\n"
            "kinds: domain domain domain\nendian: little\nencoding: raw\ndata file: %s\n",
            name, v.dim[0], v.dim[1], v.dim[2], v.spacing[0], v.spacing[1], v.spacing[2], base);
    size_t n = (size_t)v.dim[0] * v.dim[1] * v.dim[2];
    int bad = fwrite(v.data, 1, n, g) != n;
    bad |= fclose(f) != 0;
    bad |= fclose(g) != 0;
    volume_fini(&v);
    if (bad) { fprintf(stderr, "mural-bench-volume: cannot write %s\n", out); return 1; }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc >= 4 && !strcmp(argv[1], "--export"))
        return export_builtin(argv[2], argv[3]);
    int sweep = 0, size = 256, reps = 3;
    const char *data = "blobs,liver", *liver = "tests/data/liver.nhdr", *csv = NULL, *ppm = NULL;
    double steps[MAXLIST] = { 2, 1, 0.5, 0.25 }, erts[MAXLIST] = { 1, 0.98, 0.9 };
    int nsteps = 4, nerts = 3;
    double ref_step = 0.125, ref_check = 0;
    int brick = 0, noshade = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--sweep")) { sweep = 1; continue; }
        if (!strcmp(a, "--no-shade")) { noshade = 1; continue; }
        if (!val) { fprintf(stderr, "mural-bench-volume: %s needs a value (see the source header)\n", a); return 2; }
        i++;
        if (!strcmp(a, "--data")) data = val;
        else if (!strcmp(a, "--liver")) liver = val;
        else if (!strcmp(a, "--size")) size = atoi(val);
        else if (!strcmp(a, "--reps")) reps = atoi(val);
        else if (!strcmp(a, "--steps")) nsteps = parse_list(val, steps);
        else if (!strcmp(a, "--erts")) nerts = parse_list(val, erts);
        else if (!strcmp(a, "--ref-step")) ref_step = atof(val);
        else if (!strcmp(a, "--ref-check")) ref_check = atof(val);
        else if (!strcmp(a, "--brick")) brick = atoi(val);
        else if (!strcmp(a, "--csv")) csv = val;
        else if (!strcmp(a, "--ppm-dir")) ppm = val;
        else { fprintf(stderr, "mural-bench-volume: unknown option %s\n", a); return 2; }
    }
    if (!sweep) return quick();
    if (size < 8 || size > 4096 || reps < 1 || reps > 50 || nsteps < 1 || nerts < 1 ||
        !(ref_step > 0)) {
        fprintf(stderr, "mural-bench-volume: bad --size, --reps, --steps, --erts or --ref-step\n");
        return 2;
    }
    FILE *out = csv ? fopen(csv, "w") : stdout;
    if (!out) { perror(csv); return 1; }
    fprintf(out, "dataset,skip,ert,step_vox,step,time_ms,psnr_db,samples,skipped,terminated,preint\n");
    int nd = 0;
    for (const char *p = data; *p;) {
        size_t n = strcspn(p, ",");
        char name[32];
        snprintf(name, sizeof name, "%.*s", (int)n, p);
        p += n + (p[n] == ',');
        dataset d;
        if (!strcmp(name, "blobs")) setup_blobs(&d, size);
        else if (!strcmp(name, "liver")) { if (setup_liver(&d, liver, size)) continue; }
        else { fprintf(stderr, "mural-bench-volume: unknown data set %s\n", name); return 2; }
        nd++;
        if (noshade) d.shade = 0;
        mural_error e = { 0 };
        int rc = vr_bricks_create(&d.v, brick, &d.bricks, &e);
        if (rc) die("bricks", rc, &e);
        image ref = { 0 };
        double t0 = clock_now();
        reference(&d, ref_step, &ref);
        fprintf(stderr, "%s: reference (step %g voxel) in %.1f s wall\n", d.name, ref_step,
                clock_now() - t0);
        if (ref_check > 0) {
            image r2 = { 0 };
            reference(&d, ref_check, &r2);
            fprintf(stderr, "%s: reference at step %g voxel vs %g voxel: PSNR %.1f dB\n", d.name,
                    ref_step, ref_check, psnr(&ref, &r2, size, size));
            image_fini(&r2);
        }
        if (ppm) {
            char path[512];
            snprintf(path, sizeof path, "%s/%s-reference.ppm", ppm, d.name);
            write_ppm(path, &ref, size, size);
        }
        for (int mode = 0; mode < 3; mode++)
            for (int ie = 0; ie < nerts; ie++)
                for (int is = 0; is < nsteps; is++) {
                    int skip = mode > 0, pi = mode == 2;
                    vr_options o;
                    vr_options_default(&o);
                    o.shade = d.shade;
                    o.skip = skip;
                    o.preint = pi;
                    o.ert = (float)erts[ie];
                    o.step = steps[is] * minspacing(&d.v);
                    image im = { 0 };
                    vr_stats st;
                    double t = timed(&d, &o, reps, &im, &st);
                    double q = psnr(&im, &ref, size, size);
                    fprintf(out, "%s,%d,%g,%g,%g,%.2f,%.2f,%lld,%lld,%lld,%d\n", d.name, skip,
                            erts[ie], steps[is], o.step, t * 1e3, q, st.samples, st.skipped,
                            st.terminated, pi);
                    fflush(out);
                    if (ppm && mode == 1 && ie == 0 && is == 0) {
                        char path[512];
                        snprintf(path, sizeof path, "%s/%s-step%g.ppm", ppm, d.name, steps[is]);
                        write_ppm(path, &im, size, size);
                    }
                    image_fini(&im);
                }
        image_fini(&ref);
        vr_bricks_destroy(d.bricks);
        volume_fini(&d.v);
    }
    if (csv) fclose(out);
    return nd > 0 ? 0 : 1;
}
