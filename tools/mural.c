/* mural: the launcher.  `mural render` opens a session on the hosts of a hostfile, spawns a
 * collector and render nodes (mural-node), drives the frame loop as the run's master
 * (render/run/run.h) and writes the frames; `mural hosts` says who is up.  Thin: argument
 * parsing and wiring only.  Exit codes: 0 done, 1 the run failed, 2 usage, 3 no cluster. */
#include <errno.h>
#include <pthread.h>
#include <fcntl.h>
#include <pwd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "core/clock.h"
#include "core/mem.h"
#include "core/prec.h"
#include "net/comm_vm.h"
#include "net/task.h"
#include "tools/lib/frameout.h"
#include "tools/lib/framewriter.h"
#include "tools/lib/imgfile.h"
#include "tools/lib/opts.h"
#include "tools/lib/trace.h"
#include "render/run/run.h"

static void usage(FILE *f)
{
    fprintf(f,
        "usage: mural render SCENE [options]    render frames across the cluster\n"
        "       mural hosts [--hostfile F] [--secret F]   list the hosts and whether they are up\n"
        "       mural halt [--hostfile F] [--secret F]    stop the daemons of the hostfile\n"
        "SCENE is a scene file or a built-in scene (mural-render --list-scenes).\n"
        "render options:\n"
        "  --hostfile FILE         hosts, one 'name[:port] [slots=N]' a line\n"
        "                          (default $MURAL_HOSTS, else RUN/hosts, else ~/.mural/hosts; RUN is\n"
        "                          $MURAL_RUN, $XDG_RUNTIME_DIR/mural or the directory named in\n"
        "                          ~/.mural/rundir, as scripts/local-cluster.sh makes it)\n"
        "  --secret FILE           cluster secret (default RUN/secret, else ~/.mural/secret)\n"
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
        "  --renderer raster|osmesa|volume   (default: volume for volume scenes, else raster)\n"
        "  --nodes N               render nodes (default: the slots of the hosts that are\n"
        "                          up); the collector and any --compositors are tasks on top\n"
        "  --min-nodes N           run only if the hosts that are up offer N slots (default:\n"
        "                          one live host is enough; hosts that are down are named)\n"
        "  --threads N             render threads per node (default 1)\n"
        "  --orbit AXIS:START:END:FRAMES   camera path instead of the scene's (e.g. y:0:360:36)\n"
        "  --frames FIRST:COUNT    render only these frames of the path\n"
        "  --step S, --ert T, --skip on|off, --brick N, --reference, --preint\n"
        "                          volume speed knobs, as in mural-render (a scene file only;\n"
        "                          written after its last volume; 'step auto' is refused in\n"
        "                          sort-last)\n"
        "  --frames-in-flight N    frames in flight (default 2): sort-first; sort-last with\n"
        "                          --compositors: through the tree; else how many frames\n"
        "                          a node may run ahead of the compositing root (at most 3)\n"
        "  --zlib LEVEL            zlib on tile streams and frames, 0-9 (default off); 1-9 also\n"
        "                          compresses the sort-last compositing pieces between nodes\n"
        "  --timeout S             give up after S seconds without progress (default 60)\n"
        "  -o PATTERN              output frames, e.g. 'frames/%%04d.png' (.png or .ppm), written\n"
        "                          by writer threads while the next frames render\n"
        "  --png-level N           zlib level of PNG output, 0-9 (default 1: fast)\n"
        "  --discard               write no frames (instead of -o): to measure the pipeline\n"
        "  --stats FILE            per-frame statistics as JSON lines (doc/tracing.md)\n"
        "  --trace FILE            timeline of every task's stages as Chrome trace-event JSON\n"
        "                          (open in Perfetto or chrome://tracing; doc/tracing.md)\n"
        "  --quiet                 no progress line\n"
        "  --verbose               node tasks say their rank and pid\n"
        "exit status: 0 all frames written, 1 the run failed, 2 bad usage, 3 cannot reach the cluster\n");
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
        fprintf(o->stats, "%.*s, \"write_s\": %.6f, \"written_latency_s\": %.6f}\n", (int)n,
                p->js, p->w1 - p->w0, p->written ? latency + (p->w1 - p->handed) : 0.0);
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
    if (o->progress) {
        double dt = clock_now() - o->t0;
        double fps = dt > 0 ? o->done / dt : 0;
        fprintf(stderr, "\rframe %d/%d  %.1f fps  ETA %.0f s   ", o->done, o->total, fps,
                fps > 0 ? (o->total - o->done) / fps : 0.0);
        if (o->done == o->total) fputc('\n', stderr);
    }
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

static void show_output(int tid, int stream, const char *line, size_t len, void *ud)
{
    (void)ud; (void)stream;
    fprintf(stderr, "[t%d] %.*s\n", tid, (int)len, line);
}

/* The home directory: $HOME, else the password database's. */
static const char *home_dir(void)
{
    const char *h = getenv("HOME");
    if (h && h[0]) return h;
    struct passwd *pw = getpwuid(geteuid());
    return pw && pw->pw_dir ? pw->pw_dir : ".";
}

/* The run directory of scripts/rundir.sh (the same rules): $MURAL_RUN, else
 * $XDG_RUNTIME_DIR/mural, else the directory named in ~/.mural/rundir.  0 if there is one and
 * it is private (a directory of ours, no group or other bits, not a symlink). */
static int run_dir(char *buf, size_t n)
{
    const char *run = getenv("MURAL_RUN"), *xdg = getenv("XDG_RUNTIME_DIR");
    if (run && run[0]) snprintf(buf, n, "%s", run);
    else if (xdg && xdg[0]) snprintf(buf, n, "%s/mural", xdg);
    else {
        char rec[4096];
        snprintf(rec, sizeof rec, "%s/.mural/rundir", home_dir());
        int fd = open(rec, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
        if (fd < 0) return -1;
        ssize_t r = read(fd, buf, n - 1);
        close(fd);
        if (r <= 0) return -1;
        buf[r] = 0;
        buf[strcspn(buf, "\n")] = 0;
    }
    struct stat st;
    if (lstat(buf, &st) != 0) return -1;
    if (!S_ISDIR(st.st_mode) || st.st_uid != geteuid() || (st.st_mode & 077)) {
        fprintf(stderr, "mural: run directory %s is not private to you (ignored)\n", buf);
        return -1;
    }
    return 0;
}

/* $env, else RUN/name (run directory above), else ~/.mural/name; the secret also falls back
 * to ~/.mural/secret when the run directory has none. */
static const char *default_path(const char *env, const char *name, char *buf, size_t n)
{
    const char *v = getenv(env);
    if (v && v[0]) return v;
    char run[900];
    if (run_dir(run, sizeof run) == 0) snprintf(buf, n, "%s/%s", run, name);
    else snprintf(buf, n, "%s/.mural/%s", home_dir(), name);
    if (!strcmp(name, "secret") && access(buf, R_OK) != 0)
        snprintf(buf, n, "%s/.mural/secret", home_dir());
    return buf;
}

/* The summary's load-balance figure.  For an on-demand sort-first balancer on nodes that
 * share cores, the in-run figure (fastest node's CPU over the slowest's) measures the OS
 * scheduler: a node that is not running asks for no work, so it gets little.  The honest
 * figure is then the replay of the same tasks on dedicated nodes (lb_dedicated). */
static void print_balance(vm *ses, const run_params *p, const run_result *res, int nodes)
{
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    int local = 1;
    const vm_host *h;
    int nh = 0, slots = 0;
    vm_config(ses, &h, &nh);
    for (int i = 0; i < nh; i++) {
        slots += h[i].slots;
        if (strncmp(h[i].name, "127.", 4) && strcmp(h[i].name, "localhost")) local = 0;
    }
    long have = local ? cores : slots;
    int shared = have > 0 && nodes > have;
    int on_demand = p->mode == RUN_SORT_FIRST && strcmp(p->balance, "static") != 0;
    if (shared && on_demand)
        fprintf(stderr, "mural: load balance %.3f (lb_dedicated: the same tasks replayed on "
                        "dedicated nodes; %d nodes share %ld %s, so the in-run figure, mean %.3f "
                        "min %.3f, measures the OS scheduler, not the balancer)\n",
                res->lb_dedicated, nodes, have, local ? "cores" : "slots", res->lb_mean, res->lb_min);
    else
        fprintf(stderr, "mural: load balance mean %.3f min %.3f (in-run: fastest node's CPU time "
                        "over the slowest's)\n", res->lb_mean, res->lb_min);
}

/* The options of the commands that only talk to the daemons: --hostfile, --secret.  Opens
 * the session.  Returns 0, or the exit status to end with. */
static int open_cluster(const char *cmd, int argc, char **argv, vm **ses)
{
    char hb[1024], sb[1024];
    const char *hostfile = default_path("MURAL_HOSTS", "hosts", hb, sizeof hb);
    const char *secret = default_path("MURAL_SECRET", "secret", sb, sizeof sb);
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--hostfile") && i + 1 < argc) hostfile = argv[++i];
        else if (!strcmp(argv[i], "--secret") && i + 1 < argc) secret = argv[++i];
        else { fprintf(stderr, "mural %s: unknown option %s (see --help)\n", cmd, argv[i]); return 2; }
    }
    mural_error e = { 0, "" };
    /* one live daemon is enough: hosts lists the others as down, halt stops the live ones */
    if (vm_launch_some(hostfile, secret, 5.0, 1, ses, &e) != 0) {
        fprintf(stderr, "mural: cannot open a session on %s: %s\n", hostfile, e.msg);
        return 3;
    }
    return 0;
}

static int cmd_hosts(int argc, char **argv)
{
    vm *ses;
    int rc = open_cluster("hosts", argc, argv, &ses);
    if (rc) return rc;
    const vm_host *h;
    int n;
    vm_config(ses, &h, &n);
    int slots = 0, up = 0;
    for (int i = 0; i < n; i++) {
        if (h[i].alive) printf("%s:%d slots=%d up\n", h[i].name, h[i].port, h[i].slots);
        else printf("%s:%d slots=%d down (%s)\n", h[i].name, h[i].port, h[i].slots, h[i].why);
        if (h[i].alive) { up++; slots += h[i].slots; }
    }
    printf("%d of %d hosts up, %d slots\n", up, n, slots);
    vm_exit(ses);
    return 0;
}

static int cmd_halt(int argc, char **argv)
{
    vm *ses;
    int rc = open_cluster("halt", argc, argv, &ses);
    if (rc) return rc;
    const vm_host *h;
    int n;
    vm_config(ses, &h, &n);
    int up = 0;
    for (int i = 0; i < n; i++) up += h[i].alive;
    if (vm_halt(ses) != 0) { fprintf(stderr, "mural halt: %s\n", vm_error(ses)); vm_exit(ses); return 1; }
    printf("asked %d daemon%s to stop (%d of %d hosts were up)\n", up, up == 1 ? "" : "s", up, n);
    return 0;
}

/* What `mural render` was asked for. */
typedef struct render_opts {
    run_params  p;
    const char *hostfile, *secret, *scene, *out, *stats, *trace;
    long        nodes;              /* 0: the slots of the hosts that are up */
    long        min_nodes;          /* 0: any one host up is enough */
    int         quiet, verbose, discard, png_level;
    double      t_launch;           /* clock_now() at start, for the start-up time */
    char        hb[1024], sb[1024];
    char        knobs[512];         /* volume knob lines to add to the scene text */
} render_opts;

/* One option with its value; 0, or 1 when the value is bad, 2 when the option is unknown. */
static int render_option(render_opts *o, const char *a, const char *val)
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
        else bad = 1;
    }
    else if (!strcmp(a, "--balance")) snprintf(p->balance, sizeof p->balance, "%s", val);
    else if (!strcmp(a, "--compose")) snprintf(p->compose, sizeof p->compose, "%s", val);
    else if (!strcmp(a, "--renderer")) snprintf(p->renderer, sizeof p->renderer, "%s", val);
    else if (!strcmp(a, "--precision")) bad = (p->precision = prec_parse(val)) < 0;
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
    else if (!strcmp(a, "--step") || !strcmp(a, "--ert") || !strcmp(a, "--skip") ||
             !strcmp(a, "--brick")) {
        size_t n = strlen(o->knobs);
        const char *kv = strncmp(val, "auto:", 5) ? val : val + 5;
        if (strchr(val, '\n') || strlen(val) > 64 ||
            snprintf(o->knobs + n, sizeof o->knobs - n, "%s %s%s\n", a + 2,
                     kv == val ? "" : "auto ", kv) >= (int)(sizeof o->knobs - n))
            bad = 1;
    }
    else if (!strcmp(a, "--frames")) {
        int used = 0;
        if (sscanf(val, "%d:%d%n", &p->first, &p->count, &used) != 2 || val[used] ||
            p->first < 0 || p->count < 1) bad = 1;
    }
    else return 2;
    return bad ? 1 : 0;
}

/* Parses `mural render`'s arguments into *o and checks them.  -1: go on; else the exit
 * status to end with (0 after --help). */
static int render_args(int argc, char **argv, render_opts *o)
{
    memset(o, 0, sizeof *o);
    o->t_launch = clock_now();
    o->png_level = 1;
    run_params_default(&o->p);
    o->hostfile = default_path("MURAL_HOSTS", "hosts", o->hb, sizeof o->hb);
    o->secret = default_path("MURAL_SECRET", "secret", o->sb, sizeof o->sb);
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        int bad = 0;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { usage(stdout); return 0; }
        else if (!strcmp(a, "--quiet")) o->quiet = 1;
        else if (!strcmp(a, "--verbose")) o->verbose = 1;
        else if (!strcmp(a, "--discard")) o->discard = 1;
        else if (!strcmp(a, "--reference") || !strcmp(a, "--preint")) {
            size_t n = strlen(o->knobs);
            snprintf(o->knobs + n, sizeof o->knobs - n, "%s on\n", a + 2);
        }
        else if (a[0] != '-') { bad = o->scene != NULL; o->scene = a; }
        else if (i + 1 >= argc) bad = 1;
        else if ((bad = render_option(o, a, argv[++i])) == 2) {
            fprintf(stderr, "mural render: unknown option %s (see --help)\n", a);
            return 2;
        }
        if (bad) { fprintf(stderr, "mural render: bad value for %s (see --help)\n", a); return 2; }
    }
    if (!o->scene || !o->out == !o->discard) {
        fprintf(stderr, "mural render: need a SCENE and either -o PATTERN or --discard (see --help)\n");
        return 2;
    }
    mural_error e = { 0, "" };
    if (run_check_params(&o->p, &e) || (o->out && frameout_check(o->out, 0, &e))) {
        fprintf(stderr, "mural render: %s\n", e.msg);
        return 2;
    }
    return -1;
}

/* Spawns the run's n - 1 tasks (collector, nodes, compositors) and makes the communicator;
 * tids[0] is this launcher.  0, or 1 with the reason printed. */
static int start_tasks(vm *ses, const render_opts *o, int n, int *tids, comm **c)
{
    tids[0] = vm_mytid(ses);
    char vflag[] = "-v";
    char *nargv[] = { o->verbose ? vflag : NULL, NULL };
    int started = vm_spawn(ses, "mural-node", nargv, -1, n - 1, tids + 1);
    if (started != n - 1) {
        fprintf(stderr, "mural: started %d of %d node tasks: %s\n", started < 0 ? 0 : started, n - 1,
                vm_error(ses));
        return 1;
    }
    int rc = comm_vm_share(ses, tids, n, MURAL_RANKS_TAG);
    if (!rc) rc = comm_vm_create(ses, tids, n, 0, 1.0, c);
    if (rc) {
        fprintf(stderr, "mural: cannot set up the run: %s\n", err_str(rc));
        return 1;
    }
    return 0;
}

/* Drives the run as its master (frames to the writer threads, stats lines once their frame
 * is written, the trace at the end) and prints the summary.  0 all frames written, else 1. */
static int drive(vm *ses, const render_opts *o, comm *c, const run_source *src)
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
    fprintf(stderr, "mural: %d frames in %.2f s (%.1f fps) on %ld nodes%s; first frame %s %.2f s "
                    "after start%s\n", res.frames, res.seconds, res.seconds > 0 ? res.frames / res.seconds : 0,
            o->nodes, ctext, o->discard ? "done" : "written",
            oc.t_first_written > 0 ? oc.t_first_written - o->t_launch : t_end - o->t_launch,
            res.nodes_lost ? ", nodes lost" : "");
    print_balance(ses, p, &res, (int)o->nodes);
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

/* The slots of the hosts that are up; names each host that is down (unless quiet). */
static long live_slots(vm *ses, int quiet)
{
    const vm_host *h;
    int nh = 0;
    long slots = 0;
    vm_config(ses, &h, &nh);
    for (int i = 0; i < nh; i++) {
        if (h[i].alive) slots += h[i].slots;
        else if (!quiet) fprintf(stderr, "mural: %s:%d is down (%s); running without it\n",
                                 h[i].name, h[i].port, h[i].why);
    }
    return slots;
}

/* mural render: arguments, the scene, the session, the tasks, the run. */
static int cmd_render(int argc, char **argv)
{
    render_opts o;
    int status = render_args(argc, argv, &o);
    if (status >= 0) return status;
    run_source src;
    char *text;
    mural_error e = { 0, "" };
    if (opt_scene_source(o.scene, &src, &text, &e) != 0) {
        fprintf(stderr, "mural render: %s\n", e.msg);
        return 2;
    }
    if (o.knobs[0]) {
        /* the knob lines go after the scene's last line: they apply to its last volume */
        if (src.builtin[0]) {
            fprintf(stderr, "mural render: the volume options need a scene file, not the "
                    "built-in '%s'\n", src.builtin);
            return 2;
        }
        size_t kl = strlen(o.knobs);
        char *t = mem_alloc(src.len + kl + 2);
        if (!t) { fprintf(stderr, "mural: out of memory\n"); mem_free(text); return 1; }
        memcpy(t, src.text, src.len);
        t[src.len] = '\n';
        memcpy(t + src.len + 1, o.knobs, kl + 1);
        mem_free(text);
        text = t;
        src.text = t;
        src.len = src.len + 1 + kl;
        static scene check;
        if (scene_parse(src.text, src.len, src.name, &check, &e) != 0) {
            fprintf(stderr, "mural render: %s\n", e.msg);
            mem_free(text);
            return 2;
        }
    }
    vm *ses;
    if (vm_launch_some(o.hostfile, o.secret, 10.0, 1, &ses, &e) != 0) {
        fprintf(stderr, "mural: cannot open a session on the hosts of %s: %s\n", o.hostfile, e.msg);
        mem_free(text);
        return 3;
    }
    vm_set_output(ses, show_output, NULL);
    long up_slots = live_slots(ses, o.quiet);
    if (o.min_nodes > up_slots) {
        fprintf(stderr, "mural: the hosts that are up offer %ld slots, --min-nodes asks for %ld\n",
                up_slots, o.min_nodes);
        vm_exit(ses);
        mem_free(text);
        return 3;
    }
    if (o.nodes == 0) o.nodes = up_slots > 0 ? up_slots : 1;
    int n = (int)o.nodes + o.p.compositors + 2;    /* master, collector, nodes, compositors */
    int *tids = NULL;
    comm *c = NULL;
    status = 1;
    if (run_check_layout(&o.p, (int)o.nodes, &e) != 0) {
        fprintf(stderr, "mural render: %s\n", e.msg);
        status = 2;
    } else if (!(tids = mem_calloc((size_t)n, sizeof *tids))) {
        fprintf(stderr, "mural: out of memory\n");
    } else if (start_tasks(ses, &o, n, tids, &c) == 0) {
        status = drive(ses, &o, c, &src);
    }
    comm_destroy(c);
    mem_free(tids);
    vm_exit(ses);
    mem_free(text);
    return status;
}

int main(int argc, char **argv)
{
#ifdef __GLIBC__
    /* as in mural-node: keep freed frame buffers in the heap, so each frame the master
     * decodes does not pay fresh page faults (expensive on VMs) */
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { usage(stdout); return 0; }
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (!strcmp(argv[1], "render")) return cmd_render(argc, argv);
    if (!strcmp(argv[1], "hosts")) return cmd_hosts(argc, argv);
    if (!strcmp(argv[1], "halt")) return cmd_halt(argc, argv);
    fprintf(stderr, "mural: unknown command '%s' (render, hosts, halt; see --help)\n", argv[1]);
    return 2;
}
