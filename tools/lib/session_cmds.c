/* The commands of `mural session` (tools/lib/session_cmds.h, doc/session.md). */
#include "tools/lib/session_int.h"
#include "core/clock.h"
#include "core/fileio.h"
#include "core/mem.h"
#include "core/scene.h"
#include "render/session/lang.h"
#include "render/session/master.h"
#include "tools/lib/framewriter.h"
#include "tools/lib/frameout.h"
#include "tools/lib/opts.h"
#include "tools/lib/renderopts.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>


static int reply(char *r, size_t cap, int ok, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
static int reply(char *r, size_t cap, int ok, const char *fmt, ...)
{
    size_t k = (size_t)snprintf(r, cap, "%s", ok ? "ok " : "error: ");
    if (k >= cap) return 0;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r + k, cap - k, fmt, ap);
    va_end(ap);
    for (char *p = r; *p; p++)                     /* one line, whatever the text holds */
        if (*p == '\n' || *p == '\r') *p = ' ';
    return 0;
}

int msess_create(vm *ses, long nodes, int verbose, msess **out)
{
    msess *s = mem_calloc(1, sizeof *s);
    if (!s) return MURAL_ENOMEM;
    s->ses = ses;
    s->nodes = nodes;
    s->verbose = verbose;
    render_opts_init(&s->o);
    s->o.quiet = 1;
    *out = s;
    return 0;
}

void msess_set_poll(msess *s, int (*poll)(void *ud), void *ud) { s->poll = poll; s->poll_ud = ud; }

void msess_destroy(msess *s)
{
    if (!s) return;
    sess_master_close(s->m);
    vm_exit(s->ses);
    mem_free(s->base);
    image_fini(&s->last);
    for (int i = 0; i < 64; i++) mem_free(s->stats[i]);
    mem_free(s);
}

static long live_slots(msess *s)
{
    const vm_host *h;
    int nh = 0;
    long slots = 0;
    vm_config(s->ses, &h, &nh);
    for (int i = 0; i < nh; i++)
        if (h[i].alive) slots += h[i].slots;
    return slots;
}

static int do_open(msess *s, char *r, size_t cap)
{
    sess_master_close(s->m);
    s->m = NULL;
    long P = s->nodes > 0 ? s->nodes : live_slots(s);
    if (P < 1) P = 1;
    char a0[] = "--session", a1[] = "-v";
    char *argv[] = { a0, s->verbose ? a1 : NULL, NULL };
    mural_error e = { 0, "" };
    if (sess_master_open(s->ses, "mural-node", argv, (int)P, s->o.p.compositors, &s->m, &e))
        return reply(r, cap, 0, "open: %s", e.msg);
    int tid = 0;
    sess_master_slot(s->m, 0, &tid);
    return reply(r, cap, 1, "open %ld nodes%s, collector t%d", P,
                 s->o.p.compositors ? " + compositors" : "", tid);
}

static int do_load(msess *s, int argc, char **argv, char *r, size_t cap)
{
    if (argc != 2) return reply(r, cap, 0, "expected load SCENE-FILE");
    run_source src;
    char *text = NULL;
    mural_error e = { 0, "" };
    if (opt_scene_source(argv[1], &src, &text, &e) != 0) return reply(r, cap, 0, "load: %s", e.msg);
    if (!text) return reply(r, cap, 0, "load: '%s' is a built-in scene; a session needs a scene "
                            "file (its camera and transfer functions are changed as text)", argv[1]);
    scene *sc = mem_alloc(sizeof *sc);
    if (!sc) { mem_free(text); return reply(r, cap, 0, "out of memory"); }
    int rc = scene_parse(text, src.len, src.name, sc, &e);
    if (rc) { mem_free(sc); mem_free(text); return reply(r, cap, 0, "load: %s", e.msg); }
    mem_free(s->base);
    s->base = text;
    s->blen = src.len;
    snprintf(s->scene_name, sizeof s->scene_name, "%s", src.name);
    snprintf(s->scene_dir, sizeof s->scene_dir, "%s", src.dir);
    s->nvol = sc->nvolumes;
    s->nmesh = sc->nmeshes;
    s->scam = sc->cam;
    s->stf_n = sess_scene_tf_points(text, src.len, 0, s->stf, SESS_TF_MAX);
    memset(s->ntf, 0, sizeof s->ntf);
    memset(&s->cam, 0, sizeof s->cam);
    s->img_w = s->img_h = 0;
    reply(r, cap, 1, "load %s: %d meshes, %d volumes, %dx%d", src.name, sc->nmeshes,
          sc->nvolumes, sc->width, sc->height);
    mem_free(sc);
    return 0;
}

/* set -NAME VALUE ...: the run options render_option knows, checked together. */
static int do_set(msess *s, int argc, char **argv, char *r, size_t cap)
{
    static const char *const names[] = { "mode", "balance", "compose", "renderer", "precision",
        "tiles", "granularity", "compositors", "threads", "frames-in-flight", "zlib", "timeout" };
    if (argc < 3 || (argc - 1) % 2) return reply(r, cap, 0, "expected set -NAME VALUE ...");
    render_opts o = s->o;
    long nodes = s->nodes;
    int w = s->img_w, h = s->img_h;
    mural_error e = { 0, "" };
    for (int i = 1; i < argc; i += 2) {
        const char *n = argv[i][0] == '-' ? argv[i] + (argv[i][1] == '-' ? 2 : 1) : argv[i];
        if (!strcmp(n, "nodes")) {
            if (opt_int(argv[i + 1], 1, 4096, &nodes)) return reply(r, cap, 0, "set: expected -nodes 1..4096, got '%s'", argv[i + 1]);
            continue;
        }
        if (!strcmp(n, "image")) {
            if (sess_size(argv[i + 1], &w, &h, &e)) return reply(r, cap, 0, "set -image: %s", e.msg);
            continue;
        }
        size_t k = 0;
        while (k < sizeof names / sizeof names[0] && strcmp(n, names[k])) k++;
        if (k == sizeof names / sizeof names[0])
            return reply(r, cap, 0, "set: unknown parameter '%s' (nodes, image, mode, balance, compose, "
                         "renderer, precision, tiles, granularity, compositors, threads, "
                         "frames-in-flight, zlib, timeout)", argv[i]);
        char opt[40];
        snprintf(opt, sizeof opt, "--%s", n);
        if (render_option(&o, opt, argv[i + 1]) != 0)
            return reply(r, cap, 0, "set: bad value '%s' for -%s", argv[i + 1], n);
    }
    if (run_check_params(&o.p, &e)) return reply(r, cap, 0, "set: %s", e.msg);
    int respawn = s->m && (nodes != s->nodes || o.p.compositors != s->o.p.compositors);
    s->o = o;
    s->nodes = nodes;
    s->img_w = w;
    s->img_h = h;
    if (respawn) {                     /* another layout: new tasks, data loaded anew */
        char sub[200];
        do_open(s, sub, sizeof sub);
        if (strncmp(sub, "ok ", 3)) return reply(r, cap, 0, "set: re-opening: %s", sub);
        return reply(r, cap, 1, "set (re-opened: %s)", sub + 3);
    }
    return reply(r, cap, 1, "set %s", s->o.p.mode == RUN_SORT_LAST ? "sort-last" : "sort-first");
}

static int do_output(msess *s, int argc, char **argv, char *r, size_t cap)
{
    mural_error e = { 0, "" };
    if (argc == 2 && !strcmp(argv[1], "none")) { s->out[0] = 0; return reply(r, cap, 1, "output none"); }
    if (argc != 3 || strcmp(argv[1], "-o")) return reply(r, cap, 0, "expected output -o PATTERN | output none");
    if (frameout_check(argv[2], 0, &e)) return reply(r, cap, 0, "output: %s", e.msg);
    snprintf(s->out, sizeof s->out, "%s", argv[2]);
    return reply(r, cap, 1, "output %s", s->out);
}

static int take_frame(void *ud, int frame, image *im, mural_error *e)
{
    msess *s = ud;
    if (s->t_first == 0) s->t_first = clock_now();
    if (im->rgba8 && (s->last.width != im->width || s->last.height != im->height ||
                      !s->last.rgba8)) {
        image_fini(&s->last);
        if (image_init(&s->last, im->width, im->height, IMG_RGBA8) != 0) memset(&s->last, 0, sizeof s->last);
    }
    if (im->rgba8 && s->last.rgba8)
        memcpy(s->last.rgba8, im->rgba8, (size_t)im->width * (size_t)im->height * 4);
    s->seq++;
    if (s->poll && s->poll(s->poll_ud)) return err_set(e, MURAL_ECLOSED, "the session was closed");
    if (!s->fw) return 0;
    return fw_put(s->fw, frame, im, e);
}

static void stats_line(void *ud, const char *json)
{
    msess *s = ud;
    int i = s->nstats % 64;
    mem_free(s->stats[i]);
    size_t n = strlen(json);
    s->stats[i] = mem_alloc(n + 1);
    if (s->stats[i]) memcpy(s->stats[i], json, n + 1);
    s->nstats++;
}

static int frame_sink(void *ud, int frame, const image *im, mural_error *e)
{
    (void)ud; (void)frame; (void)im; (void)e;
    return 0;
}

static void fig_text(msess *s, const sess_figures *f, char *b, size_t cap)
{
    size_t k = 0;
    b[0] = 0;
    for (int i = 0; i < sess_master_slots(s->m) && k + 80 < cap; i++) {
        int tid = 0;
        int alive = sess_master_slot(s->m, i, &tid);
        if (f[i].code == -1) {
            k += (size_t)snprintf(b + k, cap - k, "; t%d %s", tid, alive ? "no answer" : "lost");
            continue;
        }
        k += (size_t)snprintf(b + k, cap - k, "; t%d %s read %llu B holds %llu B loads %d reuses %d "
                              "reprepares %d pid %d", tid, i == 0 ? "collector" : "node",
                              (unsigned long long)f[i].bytes_read,
                              (unsigned long long)f[i].data_bytes, f[i].loads, f[i].reuses,
                              f[i].reprepares, f[i].pid);
    }
}

static int do_render(msess *s, int argc, char **argv, char *r, size_t cap)
{
    char extra[1024];
    size_t k = 0;
    mural_error e = { 0, "" };
    if (argc == 2 && !strcmp(argv[1], "frame")) {
        k += (size_t)snprintf(extra, sizeof extra, "orbit y 0 0 1\n");
    } else if (argc == 4 && !strcmp(argv[1], "rotation")) {
        char ax;
        double a0, a1;
        int n;
        if (sess_rotation(argv[2], argv[3], &ax, &a0, &a1, &n, &e)) return reply(r, cap, 0, "%s", e.msg);
        k += (size_t)snprintf(extra, sizeof extra, "orbit %c %.9g %.9g %d\n", ax, a0, a1, n);
    } else {
        return reply(r, cap, 0, "expected render frame | render rotation AXIS START,END:N");
    }
    if (!s->base) return reply(r, cap, 0, "render: no scene (load SCENE first)");
    if (!s->m) return reply(r, cap, 0, "render: the session is not open (open first)");
    const sess_camera *c = &s->cam;
    if (c->have_eye) k += (size_t)snprintf(extra + k, sizeof extra - k, "eye %.9g %.9g %.9g\n", c->eye[0], c->eye[1], c->eye[2]);
    if (c->have_center) k += (size_t)snprintf(extra + k, sizeof extra - k, "center %.9g %.9g %.9g\n", c->center[0], c->center[1], c->center[2]);
    if (c->have_up) k += (size_t)snprintf(extra + k, sizeof extra - k, "up %.9g %.9g %.9g\n", c->up[0], c->up[1], c->up[2]);
    if (c->have_fov) k += (size_t)snprintf(extra + k, sizeof extra - k, "fov %.9g\n", c->fov);
    if (s->img_w) snprintf(extra + k, sizeof extra - k, "image %d %d\n", s->img_w, s->img_h);
    const double *tfp[SCENE_MAX_VOLUMES];
    for (int v = 0; v < SCENE_MAX_VOLUMES; v++) tfp[v] = s->tf[v];
    char *text;
    size_t tlen;
    if (sess_scene_text(s->base, s->blen, SCENE_MAX_VOLUMES, s->ntf, tfp, extra, &text, &tlen, &e))
        return reply(r, cap, 0, "render: %s", e.msg);
    run_source src;
    memset(&src, 0, sizeof src);
    src.text = text;
    src.len = tlen;
    snprintf(src.name, sizeof src.name, "%s", s->scene_name);
    snprintf(src.dir, sizeof src.dir, "%s", s->scene_dir);
    run_params p = s->o.p;
    p.first = 0;
    p.count = 0;
    p.orbit_set = 0;
    s->fw = NULL;
    if (s->out[0] && fw_open(s->out, s->o.png_level, 2, 4, NULL, NULL, &s->fw, &e) != 0) {
        mem_free(text);
        return reply(r, cap, 0, "render: %s", e.msg);
    }
    run_sink sink = { s, frame_sink, stats_line, NULL };
    run_hooks hooks = { s, NULL, take_frame };
    run_result res;
    memset(&res, 0, sizeof res);
    sess_figures *figs = mem_calloc((size_t)sess_master_slots(s->m), sizeof *figs);
    s->t_first = 0;
    double t0 = clock_now();
    s->busy = 1;
    int rc = figs ? sess_master_render(s->m, &p, &src, &sink, &hooks, &res, figs, &e)
                  : err_set(&e, MURAL_ENOMEM, "out of memory");
    s->busy = 0;
    mural_error we = { 0, "" };
    int wrc = s->fw ? fw_close(s->fw, &we) : 0;
    s->fw = NULL;
    double t1 = clock_now();
    mem_free(text);
    if (!rc && wrc) { rc = wrc; e = we; }
    if (rc) {
        mem_free(figs);
        return reply(r, cap, 0, "render: %s", err_text(&e, rc));
    }
    s->rendered++;
    s->last_frames = res.frames;
    s->last_s = t1 - t0;
    s->last_first_s = s->t_first > 0 ? s->t_first - t0 : s->last_s;
    unsigned long long rd = 0;
    int loads = 0, reuses = 0;
    for (int i = 0; i < sess_master_slots(s->m); i++)
        if (figs[i].code != -1) { rd += figs[i].bytes_read; loads += figs[i].loads; reuses += figs[i].reuses; }
    mem_free(figs);
    return reply(r, cap, 1, "render %d frames in %.3f s (%.1f fps), first frame after %.3f s, "
                 "%d nodes%s, nodes' loads %d reuses %d, bytes read by nodes so far %llu",
                 res.frames, s->last_s, s->last_s > 0 ? res.frames / s->last_s : 0,
                 s->last_first_s, sess_master_living_nodes(s->m),
                 res.nodes_lost ? " (nodes lost during the render)" : "", loads, reuses, rd);
}

static int do_stats(msess *s, char *r, size_t cap)
{
    if (!s->m) return reply(r, cap, 0, "stats: the session is not open");
    int n = sess_master_slots(s->m);
    sess_figures *f = mem_calloc((size_t)n, sizeof *f);
    if (!f) return reply(r, cap, 0, "out of memory");
    sess_master_figures(s->m, 0, f);
    char text[3000];
    fig_text(s, f, text, sizeof text);
    mem_free(f);
    return reply(r, cap, 1, "stats nodes %d of %d live, %d renders, last %d frames in %.3f s "
                 "(first after %.3f s)%s", sess_master_living_nodes(s->m),
                 sess_master_nodes(s->m), s->rendered, s->last_frames, s->last_s,
                 s->last_first_s, text);
}

static int do_hosts(msess *s, char *r, size_t cap)
{
    const vm_host *h;
    int nh = 0;
    vm_config(s->ses, &h, &nh);
    char text[2000];
    size_t k = 0;
    text[0] = 0;
    for (int i = 0; i < nh && k + 100 < sizeof text; i++)
        k += (size_t)snprintf(text + k, sizeof text - k, "%s%s:%d %s slots=%d", i ? ", " : "",
                              h[i].name, h[i].port, h[i].alive ? "up" : "down", h[i].slots);
    return reply(r, cap, 1, "hosts %d: %s", nh, text);
}

int msess_exec(msess *s, const char *line, char *r, size_t cap)
{
    char buf[SESS_LINE_MAX];
    char *argv[SESS_MAX_ARGS];
    mural_error e = { 0, "" };
    if (strlen(line) >= sizeof buf) { reply(r, cap, 0, "line longer than %d bytes", SESS_LINE_MAX - 1); return 0; }
    snprintf(buf, sizeof buf, "%s", line);
    int argc = sess_split(buf, argv, SESS_MAX_ARGS, &e);
    if (argc < 0) { reply(r, cap, 0, "%s", e.msg); return 0; }
    if (argc == 0) { r[0] = 0; return 0; }
    const char *c = argv[0];
    if (!strcmp(c, "open")) {
        if (argc != 1) reply(r, cap, 0, "expected open (no arguments; set -nodes N first)");
        else do_open(s, r, cap);
    } else if (!strcmp(c, "load")) do_load(s, argc, argv, r, cap);
    else if (!strcmp(c, "set")) do_set(s, argc, argv, r, cap);
    else if (!strcmp(c, "camera")) {
        if (sess_camera_parse(argc, argv, &s->cam, &e)) reply(r, cap, 0, "camera: %s", e.msg);
        else reply(r, cap, 1, "camera");
    } else if (!strcmp(c, "tf")) {
        int v, n;
        double pts[5 * SESS_TF_MAX];
        if (sess_tf_parse(argc, argv, &v, pts, &n, &e)) reply(r, cap, 0, "tf: %s", e.msg);
        else if (!s->base || v >= s->nvol) reply(r, cap, 0, "tf: the scene has %d volumes", s->base ? s->nvol : 0);
        else {
            memcpy(s->tf[v], pts, sizeof(double) * 5 * (size_t)n);
            s->ntf[v] = n;
            reply(r, cap, 1, "tf volume %d: %d points", v, n);
        }
    } else if (!strcmp(c, "render")) do_render(s, argc, argv, r, cap);
    else if (!strcmp(c, "output")) do_output(s, argc, argv, r, cap);
    else if (!strcmp(c, "stats")) do_stats(s, r, cap);
    else if (!strcmp(c, "hosts")) do_hosts(s, r, cap);
    else if (!strcmp(c, "close")) {
        int was = s->m != NULL;
        sess_master_close(s->m);
        s->m = NULL;
        reply(r, cap, 1, "close%s", was ? "" : " (was not open)");
    } else if (!strcmp(c, "quit")) {
        reply(r, cap, 1, "quit");
        return 1;
    } else {
        reply(r, cap, 0, "unknown command '%s' (open, load, set, camera, tf, render, output, "
              "stats, hosts, close, quit)", c);
    }
    return 0;
}

