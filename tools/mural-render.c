/* mural-render: one node, no network.  Renders a frame of a scene (a built-in scene name or a
 * scene file) with one renderer and writes it as an image: the reference every parallel
 * result is compared with.  Argument parsing and wiring only; the work is in render/ (the
 * same render/scene/job.c path the cluster nodes use, so the bytes match theirs). */
#include "render/renderer.h"
#include "render/scene/scenes.h"
#include "render/scene/fit.h"
#include "render/scene/job.h"
#include "core/aa.h"
#include "tools/lib/opts.h"
#include "tools/lib/imgfile.h"
#include "tools/lib/frameout.h"
#include "render/osmesa/osmesa.h"
#include "core/ppm.h"
#include "core/clock.h"
#include "core/mem.h"
#include "core/version.h"
#include "tools/lib/exitcodes.h"
#include "tools/lib/renderopts.h"
#include "tools/lib/sceneopts.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void usage(FILE *f)
{
    fprintf(f,
            "usage: mural-render SCENE -o OUT.png [options]\n"
            "       mural-render --list-scenes\n"
            "SCENE is a scene file or the name of a built-in scene; a scene file with no eye\n"
            "line gets a camera fitted to its data (`mural info SCENE` shows it and the data).\n"
            "An empty frame (every pixel the background) is warned about at the end.\n"
            "  -o FILE              output image (.png or .ppm); missing folders are made\n"
            "  --renderer NAME      raster (default for meshes), osmesa, volume (default for\n"
            "                       volumes), mixed (default for meshes and a volume), tet\n"
            "                       (default for a tetmesh; doc/irregular.md)\n"
            "  --frame N            frame of the scene's camera path (default 0)\n"
            "  --frames FIRST:COUNT render these frames in one process (-o then needs a frame\n"
            "                       number such as out/%%04d.png, or is --discard); --stats\n"
            "                       gives the steady-state time per frame (the baseline of\n"
            "                       scripts/bench-parallel.sh)\n"
            "  --discard            with --frames: write no files\n"
            "  --png-level N        zlib level of PNG output, 0-9 (default: zlib's)\n"
            "  --tile X,Y,W,H       render only this rectangle of the frame\n"
            "  --threads N          threads (default: all CPUs)\n"
            "  --aa N               anti-aliasing: N x N samples per pixel, box filtered\n"
            "                       (1..16, default 1 = off; doc/antialiasing.md)\n"
            "  --raw                write straight RGBA, do not flatten over the background\n"
            "  --depth FILE.pgm     also write the depth plane (0 = near, 255 = far)\n"
            "  --stats FILE.json    write timings and counts (doc/stats.md)\n"
            "  --quiet              no progress line (it is shown only when stderr is a terminal)\n"
            "Scene lines (after the scene's last line, in the order given):\n"
            SCENEOPT_HELP
            "Volume speed knobs (override the scene's, every volume; doc/volume.md; step,\n"
            "ert, reference and preint also for tetrahedral meshes, doc/irregular.md):\n"
            "  --step S|auto:DB     sample distance in world units (0 = half the smallest\n"
            "                       spacing), or the largest step estimated to keep DB dB PSNR\n"
            "  --ert T              stop a ray at alpha T, 0 < T <= 1 (1 = off; default 1-1/1024)\n"
            "  --skip on|off        empty-space skipping (default on)\n"
            "  --brick N            brick side of the skipping grid: 4, 8, 16 (default), 32\n"
            "  --reference          the double-precision reference mode (slow, exact)\n"
            "  --preint             pre-integrated transfer function (2D table per step)\n"
            "  --list-scenes        print the built-in scene names, one a line\n"
            "  --version            print the version\n"
            "  --help               this text\n"
            EXIT_CODES_HELP);
}

static int die(int code, const char *fmt, const char *a, const char *b)
{
    fprintf(stderr, "mural-render: ");
    fprintf(stderr, fmt, a, b);
    fputc('\n', stderr);
    return code;
}

/* The options that take a value (the scene options too: tools/lib/sceneopts.h): only to say
 * "needs a value" rather than "unknown option" for one given last. */
static int takes_value(const char *a)
{
    static const char *const names[] = { "-o", "--renderer", "--stats", "--depth", "--step",
        "--ert", "--skip", "--brick", "--frame", "--frames", "--png-level", "--threads",
        "--tile", "--aa" };
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (!strcmp(a, names[i])) return 1;
    return sceneopt_is(a);
}

int main(int argc, char **argv)
{
    opt_keep_heap();   /* freed frame and message buffers stay in the heap */
    double t_start = clock_now();
    char started[40];
    opt_utc_now(started, sizeof started);
    const char *scene_arg = NULL, *out_path = NULL, *rname = NULL, *stats_path = NULL;
    const char *depth_path = NULL;
    long frame = 0, threads = 0, count = 0, png_level = -1, aa = 1;
    int have_tile = 0, raw = 0, discard = 0, nknob = 0, quiet = 0;
    img_rect tile = { 0, 0, 0, 0 };
    const char *knob[8];
    static char knobbuf[8][96];
    static scene_opts so;
    char why[160];
    for (int i = 1; i < argc; i++) {
        if (nknob >= 8) return die(2, "too many volume options%s%s", "", "");
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { usage(stdout); return 0; }
        if (!strcmp(a, "--version")) { opt_version("mural-render"); return 0; }
        if (!strcmp(a, "--list-scenes")) {
            for (const char *const *n = scenes_list(); *n; n++) printf("%s\n", *n);
            return 0;
        }
        if (!strcmp(a, "--raw")) { raw = 1; continue; }
        if (!strcmp(a, "--discard")) { discard = 1; continue; }
        if (!strcmp(a, "--quiet")) { quiet = 1; continue; }
        if (!strcmp(a, "--reference")) { knob[nknob++] = "reference on"; continue; }
        if (!strcmp(a, "--preint")) { knob[nknob++] = "preint on"; continue; }
        if (a[0] == '-' && a[1] && i + 1 >= argc)
            return die(2, takes_value(a) ? "%s needs a value (see --help)" : "unknown option %s (see --help)",
                       a, "");
        if (!strcmp(a, "-o")) out_path = argv[++i];
        else if (!strcmp(a, "--renderer")) rname = argv[++i];
        else if (!strcmp(a, "--stats")) stats_path = argv[++i];
        else if (!strcmp(a, "--depth")) depth_path = argv[++i];
        else if (sceneopt_is(a)) {
            if (sceneopt_add(&so, a, argv[++i], why, sizeof why)) {
                fprintf(stderr, "mural-render: bad value for %s '%s' (%s)\n", a, argv[i], why);
                return 2;
            }
        } else if (!strcmp(a, "--step") || !strcmp(a, "--ert") || !strcmp(a, "--skip") ||
                   !strcmp(a, "--brick")) {
            const char *v = argv[++i];
            if (!strncmp(v, "auto:", 5)) snprintf(knobbuf[nknob], sizeof knobbuf[0], "%s auto %.64s", a + 2, v + 5);
            else snprintf(knobbuf[nknob], sizeof knobbuf[0], "%s %.64s", a + 2, v);
            knob[nknob] = knobbuf[nknob];
            nknob++;
        } else if (!strcmp(a, "--frame")) {
            if (opt_int(argv[++i], 0, 1000000, &frame))
                return die(2, "bad value for --frame '%s' (expected a frame number 0..1000000)", argv[i], "");
        } else if (!strcmp(a, "--frames")) {
            int f0, n0, used = 0;
            if (sscanf(argv[++i], "%d:%d%n", &f0, &n0, &used) != 2 || argv[i][used] || f0 < 0 || n0 < 1)
                return die(2, "bad value for --frames '%s' (expected FIRST:COUNT, COUNT >= 1)", argv[i], "");
            frame = f0;
            count = n0;
        } else if (!strcmp(a, "--png-level")) {
            if (opt_int(argv[++i], 0, 9, &png_level))
                return die(2, "bad value for --png-level '%s' (expected 0..9)", argv[i], "");
        } else if (!strcmp(a, "--threads")) {
            if (opt_int(argv[++i], 0, 1024, &threads))
                return die(2, "bad value for --threads '%s' (expected 0..1024, 0 = all CPUs)", argv[i], "");
        } else if (!strcmp(a, "--aa")) {
            if (opt_int(argv[++i], 1, AA_MAX, &aa))
                return die(2, "bad value for --aa '%s' (expected 1..16 samples per pixel side)", argv[i], "");
        } else if (!strcmp(a, "--tile")) {
            char extra;
            if (sscanf(argv[++i], "%d,%d,%d,%d%c", &tile.x, &tile.y, &tile.w, &tile.h, &extra) != 4)
                return die(2, "bad value for --tile '%s' (expected X,Y,W,H)", argv[i], "");
            have_tile = 1;
        } else if (a[0] == '-' && a[1]) {
            return die(2, "unknown option %s (see --help)", a, "");
        } else if (!scene_arg) {
            scene_arg = a;
        } else {
            return die(2, "more than one scene given ('%s', '%s')", scene_arg, a);
        }
    }
    if (!scene_arg) { usage(stderr); return 2; }
    if (!out_path && !(discard && count)) return die(2, "no output given (-o OUT.png)%s%s", "", "");
    mural_error e0 = { 0 };
    int seq = count > 0;                     /* --frames: -o is a pattern */
    /* the output name, type and folder before any work (doc/exit-codes.md) */
    if (out_path && !discard && frameout_check_output(out_path, !seq, &e0))
        return die(2, "%s%s", e0.msg, "");
    if (!count) count = 1;
    else if (depth_path) return die(2, "--depth takes one frame, not --frames%s%s", "", "");

    static scene s;
    mural_error e = { 0 };
    int lrc = sceneopt_load(&so, scene_arg, &s, &e);
    if (lrc && scenes_get(scene_arg, &s) != 0 && access(scene_arg, F_OK) != 0)
        return die(2, "no built-in scene or scene file '%s' (try --list-scenes)%s", scene_arg, "");
    if (lrc) return die(2, "%s%s", err_text(&e, lrc), "");
    for (int k = 0; k < nknob; k++) {
        int src = scene_volume_set(&s, knob[k], "option", &e);
        if (src) return die(2, "%s%s", err_text(&e, src), "");
    }
    if (frame + count > s.path.frames) {
        char buf[64];
        snprintf(buf, sizeof buf, "%d frame%s, 0..%d", s.path.frames, s.path.frames == 1 ? "" : "s",
                 s.path.frames - 1);
        return die(2, "--frame out of range: the scene has %s%s", buf, "");
    }
    if ((lrc = fit_scene_camera(&s, &e)) != 0) return die(1, "%s%s", err_text(&e, lrc), "");
    s.aa = (int)aa;
    if (!have_tile) { tile.x = 0; tile.y = 0; tile.w = s.width; tile.h = s.height; }
    if (!rname) rname = job_default_renderer(&s);
    const renderer *r = renderer_find(rname);
    if (!r) return die(2, "bad value for --renderer '%s' (expected raster, osmesa, volume or mixed)%s", rname, "");
    if (!r->available) return die(2, "renderer '%s' was not built (make OSMESA=1; doc/renderers.md)%s", rname, "");

    int rc = 0, status = 1;
    job *jb = NULL;
    image im = { 0 }, out8 = { 0 };
    job_opts jo;
    memset(&jo, 0, sizeof jo);
    jo.renderer = rname;
    jo.threads = (int)threads;
    double t0 = clock_now(), t_open = 0, t_render = 0, t_setup = t0 - t_start;
    double *walls = mem_calloc((size_t)count, sizeof *walls);
    int progress = !quiet && isatty(2);
    if (!walls) { rc = err_set(&e, MURAL_ENOMEM, "out of memory"); goto done; }
    if ((rc = job_open(&s, &jo, &jb, &e)) != 0) goto done;
    t_open = clock_now() - t0;
    double t_frames = clock_now();
    /* --frames: every frame rendered, finished and written in turn; the steady state is the
     * time of frames 2.. over their count (the first pays for caches and buffers) */
    double t_loop = 0, t_first = 0, cpu_first = 0, cpu_loop = 0;
    int empty[RUN_EMPTY_LIST], nempty = 0;
    for (long k = 0; k < count; k++) {
        if (k) { image_fini(&im); image_fini(&out8); }
        double c0 = clock_process_cpu();
        t0 = clock_now();
        if ((rc = job_render(jb, (int)(frame + k), tile, &im, &e)) != 0) goto done;
        if (k == 0) t_render = clock_now() - t0;
        if ((rc = job_finish(&s, &im, raw, &out8, &e)) != 0) goto done;
        if (job_frame_empty(&s, raw, &out8)) {
            if (nempty < RUN_EMPTY_LIST) empty[nempty] = (int)(frame + k);
            nempty++;
        }
        if (!discard) {
            char path[4096];
            if (seq) {
                if ((rc = frameout_path(out_path, (int)(frame + k), path, sizeof path, &e)) != 0) goto done;
            } else {
                snprintf(path, sizeof path, "%s", out_path);
            }
            if ((rc = frameout_mkdirs(path, &e)) != 0 ||
                (rc = imgfile_write_level(path, &out8, (int)png_level, &e)) != 0) goto done;
        }
        double dt = clock_now() - t0, dc = clock_process_cpu() - c0;
        walls[k] = dt;
        if (progress) render_progress((int)k + 1, (int)count, t_frames);
        if (k == 0) { t_first = dt; cpu_first = dc; }
        else { t_loop += dt; cpu_loop += dc; }
    }
    if (depth_path) {
        if (!im.depth) { rc = err_set(&e, MURAL_EUNSUP, "renderer '%s' gives no depth", r->name); goto done; }
        if ((rc = pgm_write_depth(depth_path, &im, &e)) != 0) goto done;
    }
    if (stats_path) {
        FILE *f = fopen(stats_path, "w");
        if (!f) { rc = err_set(&e, MURAL_EIO, "%s: %s", stats_path, strerror(errno)); goto done; }
        char drv[256] = "";
        if (!strcmp(r->name, "osmesa")) osmesa_driver(NULL, drv, sizeof drv);
        long nthr = threads ? threads : sysconf(_SC_NPROCESSORS_ONLN);
        char host[256] = "", ended[40];
        gethostname(host, sizeof host - 1);
        opt_utc_now(ended, sizeof ended);
        fprintf(f, "{\"stats_format\": %d, \"version\": \"%s\", \"program\": \"mural-render\", "
                   "\"host\": \"", MURAL_STATS_FORMAT, MURAL_VERSION);
        opt_json_str(f, host);
        fprintf(f, "\", \"started\": \"%s\", \"ended\": \"%s\", \"setup_s\": %.6f, "
                   "\"load_s\": %.6f, \"frame_wall_s\": [", started, ended, t_setup, t_open);
        for (long k = 0; k < count; k++) fprintf(f, "%s%.6f", k ? ", " : "", walls[k]);
        fputs("], \"scene\": \"", f);
        opt_json_str(f, scene_arg);
        fprintf(f, "\", \"renderer\": \"%s\", \"width\": %d, \"height\": %d, "
                   "\"tile\": [%d, %d, %d, %d], \"frame\": %ld, \"threads\": %ld, "
                   "\"triangles\": %zu, \"data_bytes\": %zu, \"open_s\": %.6f, "
                   "\"render_s\": %.6f, \"frames\": %ld, \"first_frame_s\": %.6f, "
                   "\"first_frame_cpu_s\": %.6f, \"steady_frame_s\": %.6f, "
                   "\"steady_frame_cpu_s\": %.6f, \"driver\": \"",
                r->name, s.width, s.height, tile.x, tile.y, tile.w, tile.h, frame, nthr,
                job_triangles(jb), job_data_bytes(jb), t_open, t_render, count, t_first,
                cpu_first, count > 1 ? t_loop / (double)(count - 1) : t_first,
                count > 1 ? cpu_loop / (double)(count - 1) : cpu_first);
        opt_json_str(f, drv);
        fputs("\"}\n", f);
        if (fclose(f) != 0) { rc = err_set(&e, MURAL_EIO, "%s: write failed", stats_path); goto done; }
    }
    if (nempty) {
        char list[200];
        render_empty_list(empty, nempty, list, sizeof list);
        fprintf(stderr, "mural-render: warning: %d of %ld frame%s came out empty (every pixel "
                        "the background): %s; `mural info %s` shows where the data sits, its "
                        "value range and the camera\n", nempty, count,
                count == 1 ? "" : "s", list, scene_arg);
    }
    status = 0;
done:
    if (rc) fprintf(stderr, "mural-render: %s\n", err_text(&e, rc));
    image_fini(&im);
    image_fini(&out8);
    job_close(jb);
    mem_free(walls);
    return status;
}
