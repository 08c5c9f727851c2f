/* mural info SCENE|FILE: what a scene (or one mesh or volume file) holds and where it sits in
 * world space, and the camera a render would use.  The facts come from render/scene/info.h;
 * this file only formats them. */
#include <stdio.h>
#include <string.h>

#include "core/scene.h"
#include "render/scene/genmesh.h"
#include "render/scene/genvol.h"
#include "render/scene/info.h"
#include "render/scene/scenes.h"
#include "tools/lib/cmds.h"
#include "tools/lib/exitcodes.h"

static void size_text(char *buf, size_t n, double bytes)
{
    if (bytes >= 1024.0 * 1024 * 1024) snprintf(buf, n, "%.2f GiB", bytes / (1024.0 * 1024 * 1024));
    else if (bytes >= 1024.0 * 1024) snprintf(buf, n, "%.2f MiB", bytes / (1024.0 * 1024));
    else if (bytes >= 1024.0) snprintf(buf, n, "%.1f KiB", bytes / 1024.0);
    else snprintf(buf, n, "%.0f bytes", bytes);
}

static void box_line(const char *what, box3 b)
{
    if (box3_is_empty(b)) { printf("  %-11s empty\n", what); return; }
    printf("  %-11s (%g, %g, %g) .. (%g, %g, %g), size %g x %g x %g\n", what, (double)b.lo.x,
           (double)b.lo.y, (double)b.lo.z, (double)b.hi.x, (double)b.hi.y, (double)b.hi.z,
           (double)(b.hi.x - b.lo.x), (double)(b.hi.y - b.lo.y), (double)(b.hi.z - b.lo.z));
}

static void bytes_line(size_t mem, long long disk)
{
    char m[32], d[32];
    size_text(m, sizeof m, (double)mem);
    size_text(d, sizeof d, (double)disk);
    printf("  %-11s %zu bytes (%s) in memory; %lld bytes (%s) on disk\n", "bytes", mem, m,
           disk, disk ? d : "built-in");
}

static int show_volume(const scene *s, int i, int with_tf)
{
    info_volume v;
    mural_error e = { 0, "" };
    int rc = info_volume_get(s, i, &v, &e);
    if (rc) { fprintf(stderr, "mural info: %s\n", err_text(&e, rc)); return EXIT_FAILED; }
    printf("volume %d: %s\n", i, s->vol[i].path);
    printf("  %-11s %d x %d x %d samples of %s (%llu)\n", "grid", v.grid.dim[0], v.grid.dim[1],
           v.grid.dim[2], info_type_name(v.grid.type), v.nsamples);
    printf("  %-11s %g %g %g world units between samples\n", "spacing", v.grid.spacing[0],
           v.grid.spacing[1], v.grid.spacing[2]);
    printf("  %-11s %g %g %g (world position of sample 0,0,0)\n", "origin", v.grid.origin[0],
           v.grid.origin[1], v.grid.origin[2]);
    box_line("world box", v.world);
    printf("  %-11s min %g, max %g, mean %g (raw sample values)\n", "values", v.vmin, v.vmax, v.mean);
    printf("  %-11s %d bins of %g over [%g, %g%c\n", "histogram", INFO_BINS,
           (v.hist_hi - v.hist_lo) / INFO_BINS, v.hist_lo, v.hist_hi,
           v.grid.type == VOL_U8 ? ')' : ']');
    unsigned long long most = 1;
    for (int b = 0; b < INFO_BINS; b++) if (v.hist[b] > most) most = v.hist[b];
    for (int b = 0; b < INFO_BINS; b++) {
        double w = (v.hist_hi - v.hist_lo) / INFO_BINS;
        char bar[41];
        int len = (int)(40.0 * (double)v.hist[b] / (double)most + 0.5);
        if (v.hist[b] && !len) len = 1;
        memset(bar, '#', (size_t)len);
        bar[len] = '\0';
        printf("    [%10.4g, %10.4g%c %12llu %6.2f%% %s\n", v.hist_lo + b * w, v.hist_lo + (b + 1) * w,
               b == INFO_BINS - 1 && v.grid.type != VOL_U8 ? ']' : ')', v.hist[b],
               v.nsamples ? 100.0 * (double)v.hist[b] / (double)v.nsamples : 0.0, bar);
    }
    if (v.ndistinct > 0 && v.ndistinct <= INFO_BINS) {
        printf("  %-11s %d:", "distinct", v.ndistinct);
        for (int k = 0; k < v.ndistinct; k++)
            printf(" %d (%.2f%%)", v.distinct[k], 100.0 * (double)v.distinct_count[k] / (double)v.nsamples);
        printf("\n");
    } else if (v.ndistinct > 0) {
        printf("  %-11s %d values\n", "distinct", v.ndistinct);
    }
    if (with_tf) {
        printf("  %-11s values %g .. %g (raw sample values); opacity > 0 on %.2f%% of the samples\n",
               "tf", v.tf_lo, v.tf_hi, 100.0 * v.visible);
        if (v.visible == 0)
            printf("  warning: the transfer function gives no sample any opacity: frames will "
                   "be empty (tf values are raw sample values, here %g .. %g)\n", v.vmin, v.vmax);
    }
    bytes_line(v.mem_bytes, v.disk_bytes);
    return 0;
}

static int show_mesh(const scene *s, int i)
{
    info_mesh m;
    mural_error e = { 0, "" };
    int rc = info_mesh_get(s, i, &m, &e);
    if (rc) { fprintf(stderr, "mural info: %s\n", err_text(&e, rc)); return EXIT_FAILED; }
    printf("mesh %d: %s\n", i, s->mesh[i].path);
    printf("  %-11s %zu vertices, %zu triangles; normals %s, vertex colours %s\n", "counts",
           m.nverts, m.ntris, m.has_nrm ? "yes" : "no (computed)", m.has_col ? "yes" : "no");
    box_line("model box", m.model);
    box_line("world box", m.world);
    bytes_line(m.mem_bytes, m.disk_bytes);
    return 0;
}

static int show_camera(const scene *s, int data)
{
    camera c;
    int fitted;
    box3 all;
    mural_error e = { 0, "" };
    int rc = info_camera(s, &c, &fitted, &all, &e);
    if (rc) { fprintf(stderr, "mural info: %s\n", err_text(&e, rc)); return EXIT_FAILED; }
    printf("camera (frame 0 of %d, %dx%d pixels, %s):\n", s->path.frames, s->width, s->height,
           data ? "what a scene naming this file with no eye line gets"
                : fitted ? "fitted to the data: the scene has no eye line" : "as the scene gives it");
    printf("  eye %g %g %g, center %g %g %g, up %g %g %g\n", (double)c.eye.x, (double)c.eye.y,
           (double)c.eye.z, (double)c.center.x, (double)c.center.y, (double)c.center.z,
           (double)c.up.x, (double)c.up.y, (double)c.up.z);
    if (c.ortho) printf("  ortho %g", (double)c.ortho_height);
    else printf("  fov %g", (double)c.fovy_deg);
    printf(", near %g, far %g\n", (double)c.znear, (double)c.zfar);
    if (box3_is_empty(all)) return 0;
    vec3 sc = box3_center(all);
    double on = info_box_on_screen(&c, s->width, s->height, all);
    printf("  bounding sphere centre %g %g %g, radius %g; %.0f of 8 corners of the world box "
           "in view\n", (double)sc.x, (double)sc.y, (double)sc.z,
           0.5 * (double)v3_len(v3_sub(all.hi, all.lo)), on * 8);
    if (on == 0)
        printf("  warning: no corner of the data's box is in view: drop the eye line to fit the "
               "camera, or move it (doc/scene-format.md)\n");
    return 0;
}

static int ends_with(const char *s, const char *tail)
{
    size_t n = strlen(s), t = strlen(tail);
    return n >= t && !strcmp(s + n - t, tail);
}

static int is_builtin_mesh(const char *name)
{
    for (const char *const *n = genmesh_names(); *n; n++)
        if (!strcmp(*n, name)) return 1;
    return 0;
}

static int is_builtin_volume(const char *name)
{
    for (int i = 0; genvol_name(i); i++)
        if (!strcmp(genvol_name(i), name)) return 1;
    return 0;
}

static void info_usage(FILE *f)
{
    fprintf(f, "usage: mural info SCENE|FILE\n"
               "  SCENE: a scene file or a built-in scene; FILE: one .nrrd/.nhdr/.vtk/.vti\n"
               "  volume or .ply/.obj/.stl mesh, or builtin:NAME.  Prints grids, world boxes, value ranges\n"
               "  and histograms, triangle counts, bytes, and the camera a render would use.\n"
               "  Volumes and meshes are loaded whole to count them.\n");
}

int cmd_info(int argc, char **argv)
{
    if (argc != 3) { info_usage(stderr); return EXIT_USAGE; }
    const char *t = argv[2];
    static scene s;
    scene_default(&s);
    const char *kind = "scene";
    int data = 0;
    if (strlen(t) >= SCENE_PATH_MAX) { fprintf(stderr, "mural info: path too long\n"); return EXIT_USAGE; }
    if (ends_with(t, ".nrrd") || ends_with(t, ".nhdr") || ends_with(t, ".vtk") || ends_with(t, ".vti") ||
        (!strncmp(t, "builtin:", 8) && is_builtin_volume(t + 8))) {
        s.nvolumes = 1;
        snprintf(s.vol[0].path, sizeof s.vol[0].path, "%s", t);
        kind = "volume file";
        data = 1;
    } else if (ends_with(t, ".ply") || ends_with(t, ".obj") || ends_with(t, ".stl") ||
               (!strncmp(t, "builtin:", 8) && is_builtin_mesh(t + 8))) {
        s.nmeshes = 1;
        snprintf(s.mesh[0].path, sizeof s.mesh[0].path, "%s", t);
        s.mesh[0].xform = mat4_identity();
        kind = "mesh file";
        data = 1;
    } else if (scenes_get(t, &s) == 0) {
        kind = "built-in scene";
    } else {
        mural_error e = { 0, "" };
        int rc = scene_load(t, &s, &e);
        if (rc) {
            fprintf(stderr, "mural info: %s\n", err_text(&e, rc));
            return EXIT_USAGE;          /* a scene missing or malformed (doc/exit-codes.md) */
        }
    }
    /* a data file alone is shown with the camera a scene naming it without an eye gets */
    if (data) s.fit = SCENE_FIT_EYE | SCENE_FIT_CENTER | SCENE_FIT_NEAR | SCENE_FIT_FAR;
    if (data)
        printf("%s %s\n", kind, t);
    else
        printf("%s %s: %dx%d pixels, %d frame%s, %d mesh%s, %d volume%s\n", kind, t, s.width,
               s.height, s.path.frames, s.path.frames == 1 ? "" : "s", s.nmeshes,
               s.nmeshes == 1 ? "" : "es", s.nvolumes, s.nvolumes == 1 ? "" : "s");
    int status = 0;
    for (int i = 0; i < s.nmeshes && !status; i++) status = show_mesh(&s, i);
    for (int i = 0; i < s.nvolumes && !status; i++) status = show_volume(&s, i, !data);
    if (!status) status = show_camera(&s, data);
    return status;
}
