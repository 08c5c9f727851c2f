/* mural-render: one node, no network.  Renders a frame of a scene (a built-in scene name or a
 * scene file) with one renderer and writes it as an image: the reference every parallel
 * result is compared with.  Argument parsing and wiring only; the work is in render/. */
#include "render/renderer.h"
#include "render/scenes.h"
#include "render/load.h"
#include "render/imgfile.h"
#include "render/osmesa.h"
#include "core/clock.h"
#include "core/mem.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *f)
{
    fprintf(f,
            "usage: mural-render SCENE -o OUT.png [options]\n"
            "       mural-render --list-scenes\n"
            "SCENE is a scene file or the name of a built-in scene.\n"
            "  -o FILE              output image (.png or .ppm)\n"
            "  --renderer NAME      raster (default for meshes), osmesa, volume\n"
            "  --frame N            frame of the scene's camera path (default 0)\n"
            "  --tile X,Y,W,H       render only this rectangle of the frame\n"
            "  --size WxH           override the scene's image size\n"
            "  --threads N          threads (default: all CPUs)\n"
            "  --raw                write straight RGBA, do not flatten over the background\n"
            "  --stats FILE.json    write timings and counts\n"
            "  --list-scenes        print the built-in scene names, one a line\n"
            "  --help               this text\n"
            "Exit status: 0 done, 1 rendering or I/O failed, 2 bad usage.\n");
}

static int die(int code, const char *fmt, const char *a, const char *b)
{
    fprintf(stderr, "mural-render: ");
    fprintf(stderr, fmt, a, b);
    fputc('\n', stderr);
    return code;
}

static int parse_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || end == s || *end || v < lo || v > hi) return -1;
    *out = v;
    return 0;
}

int main(int argc, char **argv)
{
    const char *scene_arg = NULL, *out_path = NULL, *rname = NULL, *stats_path = NULL;
    long frame = 0, threads = 0, sw = 0, sh = 0;
    int have_tile = 0, raw = 0;
    img_rect tile = { 0, 0, 0, 0 };
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int more = i + 1 < argc;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { usage(stdout); return 0; }
        if (!strcmp(a, "--list-scenes")) {
            for (const char *const *n = scenes_list(); *n; n++) printf("%s\n", *n);
            return 0;
        }
        if (!strcmp(a, "--raw")) { raw = 1; continue; }
        if (a[0] == '-' && a[1] && !more) return die(2, "%s needs a value (see --help)", a, "");
        if (!strcmp(a, "-o")) out_path = argv[++i];
        else if (!strcmp(a, "--renderer")) rname = argv[++i];
        else if (!strcmp(a, "--stats")) stats_path = argv[++i];
        else if (!strcmp(a, "--frame")) {
            if (parse_int(argv[++i], 0, 1000000, &frame)) return die(2, "bad --frame '%s'", argv[i], "");
        } else if (!strcmp(a, "--threads")) {
            if (parse_int(argv[++i], 0, 1024, &threads)) return die(2, "bad --threads '%s'", argv[i], "");
        } else if (!strcmp(a, "--tile")) {
            char extra;
            if (sscanf(argv[++i], "%d,%d,%d,%d%c", &tile.x, &tile.y, &tile.w, &tile.h, &extra) != 4)
                return die(2, "bad --tile '%s' (expected X,Y,W,H)", argv[i], "");
            have_tile = 1;
        } else if (!strcmp(a, "--size")) {
            char extra;
            int w, h;
            if (sscanf(argv[++i], "%dx%d%c", &w, &h, &extra) != 2 || image_check_size(w, h))
                return die(2, "bad --size '%s' (expected WxH)", argv[i], "");
            sw = w; sh = h;
        } else if (a[0] == '-' && a[1]) {
            return die(2, "unknown option %s (see --help)", a, "");
        } else if (!scene_arg) {
            scene_arg = a;
        } else {
            return die(2, "more than one scene given ('%s', '%s')", scene_arg, a);
        }
    }
    if (!scene_arg) { usage(stderr); return 2; }
    if (!out_path) return die(2, "no output given (-o OUT.png)%s%s", "", "");

    static scene s;
    if (scenes_get(scene_arg, &s) != 0)
        return die(2, "no built-in scene '%s', and scene files are not supported yet%s", scene_arg, "");
    if (sw) { s.width = (int)sw; s.height = (int)sh; }
    if (frame >= s.path.frames) {
        char buf[32];
        snprintf(buf, sizeof buf, "%d", s.path.frames);
        return die(2, "--frame out of range: the scene has %s frame(s)%s", buf, "");
    }
    if (!have_tile) { tile.x = 0; tile.y = 0; tile.w = s.width; tile.h = s.height; }
    if (!rname) rname = scenes_is_volume(&s) ? "volume" : "raster";
    const renderer *r = renderer_find(rname);
    if (!r) return die(2, "unknown or unavailable renderer '%s'%s", rname, "");
    if (!r->available) return die(1, "renderer '%s' was not built%s", rname, "");

    mural_error e = { 0 };
    int rc = 0, status = 1;
    mesh *meshes = NULL;
    volume *vols = NULL;
    pool *p = NULL;
    void *st = NULL;
    image im = { 0 }, out8 = { 0 };
    double t0 = clock_now(), t_load = 0, t_prep = 0, t_render = 0;
    if (r->planes & IMG_RGBA8) {
        rc = load_meshes(&s, &meshes, &e);
    } else if (s.nvolumes > 0) {
        vols = mem_calloc((size_t)s.nvolumes, sizeof *vols);
        if (!vols) rc = err_set(&e, MURAL_ENOMEM, "out of memory");
        for (int i = 0; !rc && i < s.nvolumes; i++) rc = load_volume(&s, i, NULL, NULL, &vols[i], &e);
    }
    if (rc) goto done;
    t_load = clock_now() - t0;
    if ((rc = pool_create((int)threads, &p)) != 0) { err_set(&e, rc, "cannot start threads"); goto done; }
    renderer_input in = { &s, meshes, vols, p, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    t0 = clock_now();
    if ((rc = r->prepare(&in, &st, &e)) != 0) goto done;
    t_prep = clock_now() - t0;
    camera cam = camera_at(&s.cam, &s.path, (int)frame);
    t0 = clock_now();
    if ((rc = r->render(st, &cam, s.width, s.height, tile, &im, &e)) != 0) goto done;
    t_render = clock_now() - t0;
    image *w = &im;
    if (!(im.planes & IMG_RGBA8)) {
        if ((rc = image_init(&out8, im.width, im.height, IMG_RGBA8)) != 0) goto done;
        float clear[4] = { 0, 0, 0, 0 };
        image_rgbaf_to_rgba8(&im, raw ? clear : s.background, &out8);
        w = &out8;
    } else if (!raw) {
        image_flatten(&im, s.background);
    }
    if ((rc = imgfile_write(out_path, w, &e)) != 0) goto done;
    if (stats_path) {
        FILE *f = fopen(stats_path, "w");
        if (!f) { rc = err_set(&e, MURAL_EIO, "%s: %s", stats_path, strerror(errno)); goto done; }
        double tris = 0;
        for (int i = 0; meshes && i < s.nmeshes; i++) tris += (double)meshes[i].ntris;
        char drv[256] = "";
        if (!strcmp(r->name, "osmesa")) osmesa_driver(st, drv, sizeof drv);
        fprintf(f, "{\"scene\": \"%s\", \"renderer\": \"%s\", \"width\": %d, \"height\": %d, "
                   "\"tile\": [%d, %d, %d, %d], \"frame\": %ld, \"threads\": %d, "
                   "\"triangles\": %.0f, \"load_s\": %.6f, \"prepare_s\": %.6f, "
                   "\"render_s\": %.6f, \"driver\": \"%s\"}\n",
                scene_arg, r->name, s.width, s.height, tile.x, tile.y, tile.w, tile.h, frame,
                pool_size(p), tris, t_load, t_prep, t_render, drv);
        if (fclose(f) != 0) { rc = err_set(&e, MURAL_EIO, "%s: write failed", stats_path); goto done; }
    }
    status = 0;
done:
    if (rc) fprintf(stderr, "mural-render: %s\n", err_text(&e, rc));
    image_fini(&im);
    image_fini(&out8);
    if (st) r->destroy(st);
    pool_destroy(p);
    load_free_meshes(meshes, s.nmeshes);
    for (int i = 0; vols && i < s.nvolumes; i++) volume_fini(&vols[i]);
    mem_free(vols);
    return status;
}
