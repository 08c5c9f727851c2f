/* The options and the master's side of a render run (tools/lib/renderopts.h), moved here from
 * tools/mural.c so that mural and mural-mpi share them. */
#include "tools/lib/renderopts.h"
#include "core/scene.h"
#include "core/aa.h"
#include "core/clock.h"
#include "core/mem.h"
#include "core/prec.h"
#include "core/version.h"
#include "tools/lib/frameout.h"
#include "tools/lib/framewriter.h"
#include "tools/lib/opts.h"
#include "tools/lib/trace.h"

#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

void render_options_help(FILE *f)
{
    fprintf(f,
        "  --mode sort-first|sort-last   (default sort-first)\n"
        "  --balance static|dynamic|adaptive|reactive   sort-first load balancing (default dynamic)\n"
        "  --tiles WxH             sort-first tile size (default from --granularity)\n"
        "  --granularity R         tiles per node (default: the balancer's)\n"
        "  --compose direct|bswap|tree   sort-last compositing (default bswap)\n"
        "  --compositors C         sort-last --compose tree only: C extra tasks that only\n"
        "                          composite (PVR's pipelined tree; K = ceil((P-1)/C)\n"
        "                          operations each, 1 <= C <= P-1 and every task given\n"
        "                          some, e.g. not P=5 C=3; default 0: the render nodes\n"
        "                          composite themselves)\n"
        "  --precision float|half|u8     sort-last wire precision of volume pixels\n"
        "  --renderer raster|osmesa|volume|mixed   (default: volume for volume scenes, mixed\n"
        "                          for meshes and a volume, else raster)\n"
        "  --threads N             render threads per node (default 1)\n"
        "  --orbit AXIS:START:END:FRAMES   camera path instead of the scene's (e.g. y:0:360:36)\n"
        "  --aa N                  anti-aliasing: N x N samples per pixel, box filtered (1..16,\n"
        "                          default 1 = off; doc/antialiasing.md)\n"
        "  --frames FIRST:COUNT    render only these frames of the path\n"
        SCENEOPT_HELP
        "  --step S, --ert T, --skip on|off, --brick N, --reference, --preint\n"
        "                          volume speed knobs, as in mural-render (scene lines too:\n"
        "                          they apply to the scene's last volume; 'step auto' is\n"
        "                          refused in sort-last)\n"
        "  --frames-in-flight N    frames in flight (default 2): sort-first; sort-last with\n"
        "                          --compositors: through the tree; else how many frames\n"
        "                          a node may run ahead of the compositing root (at most 3)\n"
        "  --zlib LEVEL            zlib on tile streams and frames, 0-9 (default off); 1-9 also\n"
        "                          compresses the sort-last compositing pieces between nodes\n"
        "  --timeout S             give up after S seconds without progress (default 60)\n"
        "  -o PATTERN              output frames, e.g. 'frames/%%04d.png' (.png or .ppm), written\n"
        "                          by writer threads while the next frames render; the name\n"
        "                          is checked before the run, missing folders are made\n"
        "  --png-level N           zlib level of PNG output, 0-9 (default 1: fast)\n"
        "  --discard               write no frames (instead of -o): to measure the pipeline\n"
        "  --stats FILE            per-frame statistics as JSON lines (doc/stats.md)\n"
        "  --trace FILE            timeline of every task's stages as Chrome trace-event JSON\n"
        "                          (open in Perfetto or chrome://tracing; doc/tracing.md)\n"
        "  --quiet                 no progress line (shown only when stderr is a terminal)\n"
        "  --verbose               node tasks say their rank and pid\n"
        "  --version               print the version\n");
}

void render_progress(int done, int total, double t0)
{
    double dt = clock_now() - t0;
    double fps = dt > 0 ? done / dt : 0;
    fprintf(stderr, "\rframe %d/%d  %.1f fps  ETA %.0f s   ", done, total, fps,
            fps > 0 ? (total - done) / fps : 0.0);
    if (done == total) fputc('\n', stderr);
}

/* A frame between the run handing it over and its file written: its stats line waits for
 * the write so the line can say what writing took. */
typedef struct pend {
    int          frame, written;
    double       handed, w0, w1;
    char        *js;
    struct pend *next;
} pend;

typedef struct out_ctx {
    frame_writer   *fw;               /* NULL with --discard */
    FILE           *stats;
    int             total, done, progress;
    double          t0, t_launch, t_first_written;
    pthread_mutex_t mu;               /* the writer threads report here too */
    pend           *pending;
    mural_trace    *trace;
    char            run_json[2600];   /* the stats lines' "run" object (doc/stats.md) */
    const run_result *res;            /* its start-up times, set before the first frame */
} out_ctx;

static pend *find_pend(out_ctx *o, int frame)
{
    for (pend *p = o->pending; p; p = p->next)
        if (p->frame == frame) return p;
    pend *p = mem_calloc(1, sizeof *p);
    if (!p) return NULL;
    p->frame = frame;
    p->next = o->pending;
    o->pending = p;
    return p;
}

/* The line of p with the launcher's own fields, once both are there.  Under o->mu. */
static void flush_pend(out_ctx *o, pend *p, int force)
{
    if (!force && (!p->js || !p->written)) return;
    if (o->stats && p->js) {
        size_t n = strlen(p->js);
        const char *lat = strstr(p->js, "\"latency_s\": ");
        double latency = lat ? strtod(lat + 13, NULL) : 0;
        if (n > 0 && p->js[n - 1] == '}') n--;
        char now[40];
        opt_utc_now(now, sizeof now);
        fprintf(o->stats, "%.*s, \"write_s\": %.6f, \"written_latency_s\": %.6f, "
                          "\"stats_format\": %d, \"version\": \"%s\", \"time\": \"%s\", "
                          "\"run\": {%s, \"partition_s\": %.6f, \"load_s\": %.6f}}\n", (int)n,
                p->js, p->w1 - p->w0, p->written ? latency + (p->w1 - p->handed) : 0.0,
                MURAL_STATS_FORMAT, MURAL_VERSION, now, o->run_json,
                o->res ? o->res->partition_s : 0.0, o->res ? o->res->load_s : 0.0);
    }
    for (pend **q = &o->pending; *q; q = &(*q)->next)
        if (*q == p) { *q = p->next; break; }
    mem_free(p->js);
    mem_free(p);
}

static void frame_written(void *ud, int frame, double t0, double t1, int thread)
{
    out_ctx *o = ud;
    pthread_mutex_lock(&o->mu);
    if (o->t_first_written == 0) o->t_first_written = t1;
    mural_trace_add(o->trace, 1000 + thread, frame, "write", t0, t1);
    o->done++;
    if (o->progress) render_progress(o->done, o->total, o->t0);
    pend *p = o->stats ? find_pend(o, frame) : NULL;
    if (p) {
        p->written = 1;
        p->w0 = t0;
        p->w1 = t1;
        flush_pend(o, p, 0);
    }
    pthread_mutex_unlock(&o->mu);
}

static int take_frame(void *ud, int frame, image *im, mural_error *e)
{
    out_ctx *o = ud;
    double now = clock_now();
    pthread_mutex_lock(&o->mu);
    pend *p = o->stats ? find_pend(o, frame) : NULL;
    if (p) p->handed = now;
    pthread_mutex_unlock(&o->mu);
    if (!o->fw) {                                  /* --discard */
        image_fini(im);
        frame_written(o, frame, now, now, 0);
        return 0;
    }
    return fw_put(o->fw, frame, im, e);
}

static void write_stats(void *ud, const char *js)
{
    out_ctx *o = ud;
    if (!o->stats) return;
    int frame = -1;
    if (sscanf(js, "{\"frame\": %d", &frame) != 1) frame = -1;
    pthread_mutex_lock(&o->mu);
    pend *p = frame >= 0 ? find_pend(o, frame) : NULL;
    char *copy = p ? mem_alloc(strlen(js) + 1) : NULL;
    if (copy) {
        memcpy(copy, js, strlen(js) + 1);
        mem_free(p->js);
        p->js = copy;
        flush_pend(o, p, 0);
    } else {
        fputs(js, o->stats);
        fputc('\n', o->stats);
    }
    pthread_mutex_unlock(&o->mu);
}

static void trace_event(void *ud, const run_trace_event *ev)
{
    out_ctx *o = ud;
    mural_trace_add(o->trace, ev->rank, ev->frame, ev->stage, ev->t0, ev->t1);
}

static void show_event(void *ud, const char *text)
{
    out_ctx *o = ud;
    fprintf(stderr, "%smural: %s\n", o->progress ? "\n" : "", text);
}

int render_option(render_opts *o, const char *a, const char *val)
{
    run_params *p = &o->p;
    long v;
    int bad = 0;
    if (!strcmp(a, "--hostfile")) o->hostfile = val;
    else if (!strcmp(a, "--secret")) o->secret = val;
    else if (!strcmp(a, "-o")) o->out = val;
    else if (!strcmp(a, "--stats")) o->stats = val;
    else if (!strcmp(a, "--trace")) o->trace = val;
    else if (!strcmp(a, "--png-level")) { bad = opt_int(val, 0, 9, &v); o->png_level = (int)v; }
    else if (!strcmp(a, "--mode")) {
        if (!strcmp(val, "sort-first")) p->mode = RUN_SORT_FIRST;
        else if (!strcmp(val, "sort-last")) p->mode = RUN_SORT_LAST;
        else { bad = 1; snprintf(o->why, sizeof o->why, "expected sort-first or sort-last"); }
    }
    else if (sceneopt_is(a)) bad = sceneopt_add(&o->so, a, val, o->why, sizeof o->why) != 0;
    else if (!strcmp(a, "--balance")) snprintf(p->balance, sizeof p->balance, "%s", val);
    else if (!strcmp(a, "--compose")) snprintf(p->compose, sizeof p->compose, "%s", val);
    else if (!strcmp(a, "--renderer")) snprintf(p->renderer, sizeof p->renderer, "%s", val);
    else if (!strcmp(a, "--precision")) {
        if ((bad = (p->precision = prec_parse(val)) < 0))
            snprintf(o->why, sizeof o->why, "expected float, half or u8");
    }
    else if (!strcmp(a, "--tiles")) {
        int used = 0;
        if (sscanf(val, "%dx%d%n", &p->tile_w, &p->tile_h, &used) != 2 || val[used] ||
            p->tile_w < 1 || p->tile_h < 1) bad = 1;
    }
    else if (!strcmp(a, "--granularity")) {
        char *end;
        p->granularity = strtod(val, &end);
        if (*end || !(p->granularity > 0)) bad = 1;
    }
    else if (!strcmp(a, "--nodes")) bad = opt_int(val, 1, 4096, &o->nodes);
    else if (!strcmp(a, "--min-nodes")) bad = opt_int(val, 1, 4096, &o->min_nodes);
    else if (!strcmp(a, "--compositors")) { bad = opt_int(val, 1, 4096, &v); p->compositors = (int)v; }
    else if (!strcmp(a, "--threads")) { bad = opt_int(val, 0, 256, &v); p->threads = (int)v; }
    else if (!strcmp(a, "--frames-in-flight")) { bad = opt_int(val, 1, 64, &v); p->in_flight = (int)v; }
    else if (!strcmp(a, "--zlib")) { bad = opt_int(val, 0, 9, &v); p->zlib = (int)v; }
    else if (!strcmp(a, "--timeout")) { bad = opt_int(val, 1, 86400, &v); p->timeout = (double)v; }
    else if (!strcmp(a, "--orbit")) { bad = opt_orbit(val, &p->orbit); p->orbit_set = 1; }
    else if (!strcmp(a, "--aa")) { bad = opt_int(val, 1, AA_MAX, &v); p->aa = (int)v; }
    else if (!strcmp(a, "--step") || !strcmp(a, "--ert") || !strcmp(a, "--skip") ||
             !strcmp(a, "--brick")) {
        char line[96], from[96];
        const char *kv = strncmp(val, "auto:", 5) ? val : val + 5;
        snprintf(line, sizeof line, "%s %s%s", a + 2, kv == val ? "" : "auto ", kv);
        snprintf(from, sizeof from, "%s %s", a, val);
        bad = strlen(val) > 64 || sceneopt_line(&o->so, line, from) != 0;
    }
    else if (!strcmp(a, "--frames")) {
        int used = 0;
        if (sscanf(val, "%d:%d%n", &p->first, &p->count, &used) != 2 || val[used] ||
            p->first < 0 || p->count < 1) bad = 1;
    }
    else return 2;
    if (bad && !o->why[0]) {
        static const char *const expected[][2] = {
            { "--png-level", "expected 0..9" }, { "--tiles", "expected WxH, both >= 1" },
            { "--granularity", "expected a number > 0" }, { "--nodes", "expected 1..4096" },
            { "--min-nodes", "expected 1..4096" }, { "--compositors", "expected 1..4096" },
            { "--threads", "expected 0..256" }, { "--frames-in-flight", "expected 1..64" },
            { "--zlib", "expected 0..9" }, { "--timeout", "expected whole seconds 1..86400" },
            { "--orbit", "expected AXIS:START:END:FRAMES, AXIS x, y or z, FRAMES 1..100000" },
            { "--frames", "expected FIRST:COUNT, FIRST >= 0, COUNT >= 1" },
            { "--step", "expected a value under 64 characters" },
            { "--aa", "expected 1..16 samples per pixel side" } };
        for (size_t i = 0; i < sizeof expected / sizeof expected[0]; i++)
            if (!strcmp(a, expected[i][0])) snprintf(o->why, sizeof o->why, "%s", expected[i][1]);
    }
    return bad ? 1 : 0;
}

void render_opts_init(render_opts *o)
{
    memset(o, 0, sizeof *o);
    o->t_launch = clock_now();
    opt_utc_now(o->started, sizeof o->started);
    o->png_level = 1;
    run_params_default(&o->p);
}

int render_parse(render_opts *o, int argc, char **argv, int first, const char *prog,
                 void (*usage)(FILE *))
{
    for (int i = first; i < argc; i++) {
        const char *a = argv[i];
        int bad = 0;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { usage(stdout); return 0; }
        else if (!strcmp(a, "--quiet")) o->quiet = 1;
        else if (!strcmp(a, "--verbose")) o->verbose = 1;
        else if (!strcmp(a, "--discard")) o->discard = 1;
        else if (!strcmp(a, "--reference") || !strcmp(a, "--preint")) {
            char line[32];
            snprintf(line, sizeof line, "%s on", a + 2);
            bad = sceneopt_line(&o->so, line, a) != 0;
        }
        else if (!strcmp(a, "--version")) { opt_version(prog); return 0; }
        else if (a[0] != '-' || !a[1]) {
            if (o->scene) {
                fprintf(stderr, "%s: more than one scene given ('%s', '%s')\n", prog, o->scene, a);
                return 2;
            }
            o->scene = a;
        }
        else if (i + 1 >= argc) {
            static render_opts scratch;           /* is it an option, given no value? */
            render_opts_init(&scratch);
            if (render_option(&scratch, a, "") == 2)
                fprintf(stderr, "%s: unknown option %s (see --help)\n", prog, a);
            else
                fprintf(stderr, "%s: %s needs a value (see --help)\n", prog, a);
            return 2;
        }
        else if ((bad = render_option(o, a, argv[++i])) == 2) {
            fprintf(stderr, "%s: unknown option %s (see --help)\n", prog, a);
            return 2;
        }
        if (bad) {
            fprintf(stderr, "%s: bad value for %s '%s' (%s)\n", prog, a, i < argc ? argv[i] : "",
                    o->why[0] ? o->why : "see --help");
            return 2;
        }
    }
    if (!o->scene || !o->out == !o->discard) {
        fprintf(stderr, "%s: need a SCENE and either -o PATTERN or --discard (see --help)\n", prog);
        return 2;
    }
    mural_error e = { 0, "" };
    if (run_check_params(&o->p, &e) || (o->out && frameout_check_output(o->out, 0, &e))) {
        fprintf(stderr, "%s: %s\n", prog, e.msg);
        return 2;
    }
    return -1;
}

int render_drive(const render_opts *o, comm *c, const run_source *src, render_balance_fn balance,
                 void *balance_ud)
{
    out_ctx oc;
    memset(&oc, 0, sizeof oc);
    pthread_mutex_init(&oc.mu, NULL);
    oc.progress = !o->quiet && isatty(2);
    oc.t0 = clock_now();
    oc.t_launch = o->t_launch;
    const run_params *p = &o->p;
    mural_error e = { 0, "" };
    int status = 1;
    if (o->stats && !(oc.stats = fopen(o->stats, "w"))) {
        fprintf(stderr, "mural: cannot write %s: %s\n", o->stats, strerror(errno));
        goto out;
    }
    if (o->trace && !(oc.trace = mural_trace_open(o->trace, o->t_launch, &e))) {
        fprintf(stderr, "mural: %s\n", e.msg);
        goto out;
    }
    if (o->out && fw_open(o->out, o->png_level, 2, 4, frame_written, &oc, &oc.fw, &e) != 0) {
        fprintf(stderr, "mural: %s\n", e.msg);
        goto out;
    }
    oc.total = p->count > 0 ? p->count : (p->orbit_set ? p->orbit.frames : 0);
    run_sink sink = { &oc, NULL, write_stats, show_event };
    run_hooks hooks = { &oc, o->trace ? trace_event : NULL, take_frame };
    run_result res;
    memset(&res, 0, sizeof res);
    oc.res = &res;
    {
        char host[256] = "";
        gethostname(host, sizeof host - 1);
        for (char *h = host; *h; h++)
            if (*h == '"' || *h == '\\' || (unsigned char)*h < 0x20) *h = '_';
        snprintf(oc.run_json, sizeof oc.run_json, "\"program\": \"%s\", \"launcher_host\": \"%s\", "
                 "\"hosts\": %s, \"started\": \"%s\", \"setup_s\": %.6f",
                 o->program ? o->program : "mural", host, o->hosts_json[0] ? o->hosts_json : "[]",
                 o->started, clock_now() - o->t_launch);
    }
    int rc = run_master_ex(c, p, src, &sink, &hooks, &res, &e);
    mural_error we = { 0, "" };
    int wrc = fw_close(oc.fw, &we);           /* the frames still queued are written first */
    oc.fw = NULL;
    if (!rc && wrc) { rc = wrc; e = we; }
    double t_end = clock_now();
    if (rc) {
        fprintf(stderr, "%smural: run failed: %s\n", oc.progress ? "\n" : "", err_text(&e, rc));
        goto out;
    }
    char ctext[48] = "";
    if (p->compositors) snprintf(ctext, sizeof ctext, " + %d compositors", p->compositors);
    fprintf(stderr, "mural: %d frame%s in %.2f s (%.1f fps) on %ld node%s%s; first frame %s %.2f s "
                    "after start%s\n", res.frames, res.frames == 1 ? "" : "s", res.seconds,
            res.seconds > 0 ? res.frames / res.seconds : 0,
            o->nodes, o->nodes == 1 ? "" : "s", ctext, o->discard ? "done" : "written",
            oc.t_first_written > 0 ? oc.t_first_written - o->t_launch : t_end - o->t_launch,
            res.nodes_lost ? ", nodes lost" : "");
    if (balance) balance(balance_ud, p, &res, (int)o->nodes);
    if (res.empty_frames) {
        char list[200];
        render_empty_list(res.empty_first, res.empty_frames, list, sizeof list);
        fprintf(stderr, "mural: warning: %d of %d frames came out empty (every pixel the "
                        "background): %s; `mural info %s` shows where the data sits, its value "
                        "range and the camera\n", res.empty_frames, res.frames, list, o->scene);
    }
    status = 0;
out:
    if (oc.fw) fw_close(oc.fw, NULL);
    pthread_mutex_lock(&oc.mu);
    while (oc.pending) flush_pend(&oc, oc.pending, 1);
    pthread_mutex_unlock(&oc.mu);
    if (oc.stats) fclose(oc.stats);
    if (oc.trace && mural_trace_close(oc.trace, &e) != 0 && status == 0) {
        fprintf(stderr, "mural: %s\n", e.msg);
        status = 1;
    }
    pthread_mutex_destroy(&oc.mu);
    return status;
}

void render_empty_list(const int *frames, int n, char *buf, size_t cap)
{
    size_t k = (size_t)snprintf(buf, cap, "frame%s", n == 1 ? "" : "s");
    int shown = n < RUN_EMPTY_LIST ? n : RUN_EMPTY_LIST;
    for (int i = 0; i < shown && k < cap; i++)
        k += (size_t)snprintf(buf + k, cap - k, "%s %d", i ? "," : "", frames[i]);
    if (n > shown && k < cap) snprintf(buf + k, cap - k, ", ...");
}

int render_scene_knobs(const render_opts *o, run_source *src, char **text, const char *prog)
{
    mural_error e = { 0, "" };
    int rc = sceneopt_source(&o->so, src, text, &e);
    if (rc) {
        fprintf(stderr, "%s: %s\n", prog, err_text(&e, rc));
        return 2;
    }
    return 0;
}
