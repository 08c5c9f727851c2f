/* mural: the launcher.  `mural render` opens a session on the hosts of a hostfile, spawns a
 * collector and render nodes (mural-node), drives the frame loop as the run's master
 * (render/run/run.h) and writes the frames; `mural hosts` says who is up.  Thin: argument
 * parsing and wiring only.  Exit codes: 0 done, 1 the run failed, 2 usage, 3 no cluster. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/fileio.h"
#include "core/mem.h"
#include "net/comm_vm.h"
#include "net/task.h"
#include "tools/lib/frameout.h"
#include "tools/lib/imgfile.h"
#include "render/run/run.h"
#include "render/scene/scenes.h"

#define RANKS_TAG 100

static void usage(FILE *f)
{
    fprintf(f,
        "usage: mural render SCENE [options]    render frames across the cluster\n"
        "       mural hosts [--hostfile F] [--secret F]   list the hosts and whether they are up\n"
        "       mural halt [--hostfile F] [--secret F]    stop the daemons of the hostfile\n"
        "SCENE is a scene file or a built-in scene (mural-render --list-scenes).\n"
        "render options:\n"
        "  --hostfile FILE         hosts, one 'name[:port] [slots=N]' a line\n"
        "                          (default $MURAL_HOSTS or $MURAL_RUN/hosts, MURAL_RUN=/tmp/mural-$USER)\n"
        "  --secret FILE           cluster secret (default $MURAL_RUN/secret, else ~/.mural/secret)\n"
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
        "  --nodes N               render nodes (default: the hostfile's slots); the\n"
        "                          collector and any --compositors are tasks on top\n"
        "  --threads N             render threads per node (default 1)\n"
        "  --orbit AXIS:START:END:FRAMES   camera path instead of the scene's (e.g. y:0:360:36)\n"
        "  --frames FIRST:COUNT    render only these frames of the path\n"
        "  --frames-in-flight N    frames in flight (default 2): sort-first; sort-last with\n"
        "                          --compositors: through the tree; else how many frames\n"
        "                          a node may run ahead of the compositing root (at most 3)\n"
        "  --zlib LEVEL            zlib on tile streams and frames, 0-9 (default off); 1-9 also\n"
        "                          compresses the sort-last compositing pieces between nodes\n"
        "  --timeout S             give up after S seconds without progress (default 60)\n"
        "  -o PATTERN              output frames, e.g. 'frames/%%04d.png' (.png or .ppm)\n"
        "  --stats FILE            per-frame statistics as JSON lines\n"
        "  --quiet                 no progress line\n"
        "  --verbose               node tasks say their rank and pid\n"
        "exit status: 0 all frames written, 1 the run failed, 2 bad usage, 3 cannot reach the cluster\n");
}

typedef struct out_ctx {
    const char *pattern;
    FILE       *stats;
    int         total, done, progress;
    double      t0;
} out_ctx;

static int write_frame(void *ud, int frame, const image *im, mural_error *e)
{
    out_ctx *o = ud;
    char path[4096];
    int rc = frameout_path(o->pattern, frame, path, sizeof path, e);
    if (!rc) rc = frameout_mkdirs(path, e);
    if (!rc) rc = imgfile_write(path, im, e);
    if (rc) return rc;
    o->done++;
    if (o->progress) {
        double dt = clock_now() - o->t0;
        double fps = dt > 0 ? o->done / dt : 0;
        fprintf(stderr, "\rframe %d/%d  %.1f fps  ETA %.0f s   ", o->done, o->total, fps,
                fps > 0 ? (o->total - o->done) / fps : 0.0);
        if (o->done == o->total) fputc('\n', stderr);
    }
    return 0;
}

static void write_stats(void *ud, const char *js)
{
    out_ctx *o = ud;
    if (o->stats) { fputs(js, o->stats); fputc('\n', o->stats); }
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

static const char *default_path(const char *env, const char *name, char *buf, size_t n)
{
    const char *v = getenv(env);
    if (v && v[0]) return v;
    const char *run = getenv("MURAL_RUN");
    const char *user = getenv("USER");
    if (run && run[0]) snprintf(buf, n, "%s/%s", run, name);
    else snprintf(buf, n, "/tmp/mural-%s/%s", user && user[0] ? user : "user", name);
    if (!strcmp(name, "secret") && access(buf, R_OK) != 0 && getenv("HOME"))
        snprintf(buf, n, "%s/.mural/secret", getenv("HOME"));
    return buf;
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

static int parse_orbit(const char *s, camera_path *p)
{
    char axis;
    float a, b;
    int n, used = 0;
    if (sscanf(s, "%c:%f:%f:%d%n", &axis, &a, &b, &n, &used) != 4 || s[used]) return -1;
    if (axis < 'x' || axis > 'z' || n < 1 || n > 100000) return -1;
    p->axis = axis - 'x';
    p->start_deg = a;
    p->end_deg = b;
    p->frames = n;
    return 0;
}

/* The options of the commands that only talk to the daemons: --hostfile, --secret.  Opens
 * the session.  Returns 0, or the exit status to end with. */
static int open_cluster(const char *cmd, int argc, char **argv)
{
    char hb[1024], sb[1024];
    const char *hostfile = default_path("MURAL_HOSTS", "hosts", hb, sizeof hb);
    const char *secret = default_path("MURAL_SECRET", "secret", sb, sizeof sb);
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--hostfile") && i + 1 < argc) hostfile = argv[++i];
        else if (!strcmp(argv[i], "--secret") && i + 1 < argc) secret = argv[++i];
        else { fprintf(stderr, "mural %s: unknown option %s (see --help)\n", cmd, argv[i]); return 2; }
    }
    if (vm_launch(hostfile, secret, 5.0) != 0) {
        fprintf(stderr, "mural: cannot open a session on %s: %s\n", hostfile, vm_last_error());
        return 3;
    }
    return 0;
}

static int cmd_hosts(int argc, char **argv)
{
    int rc = open_cluster("hosts", argc, argv);
    if (rc) return rc;
    const vm_host *h;
    int n;
    vm_config(&h, &n);
    int slots = 0;
    for (int i = 0; i < n; i++) {
        printf("%s:%d slots=%d %s\n", h[i].name, h[i].port, h[i].slots, h[i].alive ? "up" : "down");
        slots += h[i].slots;
    }
    printf("%d hosts, %d slots\n", n, slots);
    vm_exit();
    return 0;
}

static int cmd_halt(int argc, char **argv)
{
    int rc = open_cluster("halt", argc, argv);
    if (rc) return rc;
    const vm_host *h;
    int n;
    vm_config(&h, &n);
    if (vm_halt() != 0) { fprintf(stderr, "mural halt: %s\n", vm_last_error()); return 1; }
    printf("asked %d daemons to stop\n", n);
    return 0;
}

static int cmd_render(int argc, char **argv)
{
    run_params p;
    run_params_default(&p);
    char hb[1024], sb[1024];
    const char *hostfile = default_path("MURAL_HOSTS", "hosts", hb, sizeof hb);
    const char *secret = default_path("MURAL_SECRET", "secret", sb, sizeof sb);
    const char *scene_arg = NULL, *out = NULL, *stats = NULL;
    long nodes = 0, v;
    int quiet = 0, verbose = 0;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
        int bad = 0;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { usage(stdout); return 0; }
        else if (!strcmp(a, "--quiet")) quiet = 1;
        else if (!strcmp(a, "--verbose")) verbose = 1;
        else if (a[0] != '-') { if (scene_arg) bad = 1; scene_arg = a; }
        else if (!val) bad = 1;
        else {
            i++;
            if (!strcmp(a, "--hostfile")) hostfile = val;
            else if (!strcmp(a, "--secret")) secret = val;
            else if (!strcmp(a, "-o")) out = val;
            else if (!strcmp(a, "--stats")) stats = val;
            else if (!strcmp(a, "--mode")) {
                if (!strcmp(val, "sort-first")) p.mode = RUN_SORT_FIRST;
                else if (!strcmp(val, "sort-last")) p.mode = RUN_SORT_LAST;
                else bad = 1;
            }
            else if (!strcmp(a, "--balance")) snprintf(p.balance, sizeof p.balance, "%s", val);
            else if (!strcmp(a, "--compose")) snprintf(p.compose, sizeof p.compose, "%s", val);
            else if (!strcmp(a, "--renderer")) snprintf(p.renderer, sizeof p.renderer, "%s", val);
            else if (!strcmp(a, "--precision")) {
                if (!strcmp(val, "float")) p.precision = 0;
                else if (!strcmp(val, "half")) p.precision = 2;
                else if (!strcmp(val, "u8")) p.precision = 3;
                else bad = 1;
            }
            else if (!strcmp(a, "--tiles")) {
                int used = 0;
                if (sscanf(val, "%dx%d%n", &p.tile_w, &p.tile_h, &used) != 2 || val[used] ||
                    p.tile_w < 1 || p.tile_h < 1) bad = 1;
            }
            else if (!strcmp(a, "--granularity")) {
                char *end;
                p.granularity = strtod(val, &end);
                if (*end || !(p.granularity > 0)) bad = 1;
            }
            else if (!strcmp(a, "--nodes")) bad = parse_int(val, 1, 4096, &nodes);
            else if (!strcmp(a, "--compositors")) { bad = parse_int(val, 1, 4096, &v); p.compositors = (int)v; }
            else if (!strcmp(a, "--threads")) { bad = parse_int(val, 0, 256, &v); p.threads = (int)v; }
            else if (!strcmp(a, "--frames-in-flight")) { bad = parse_int(val, 1, 64, &v); p.in_flight = (int)v; }
            else if (!strcmp(a, "--zlib")) { bad = parse_int(val, 0, 9, &v); p.zlib = (int)v; }
            else if (!strcmp(a, "--timeout")) { bad = parse_int(val, 1, 86400, &v); p.timeout = (double)v; }
            else if (!strcmp(a, "--orbit")) { bad = parse_orbit(val, &p.orbit); p.orbit_set = 1; }
            else if (!strcmp(a, "--frames")) {
                int used = 0;
                if (sscanf(val, "%d:%d%n", &p.first, &p.count, &used) != 2 || val[used] ||
                    p.first < 0 || p.count < 1) bad = 1;
            }
            else { fprintf(stderr, "mural render: unknown option %s (see --help)\n", a); return 2; }
        }
        if (bad) { fprintf(stderr, "mural render: bad value for %s (see --help)\n", a); return 2; }
    }
    if (!scene_arg || !out) {
        fprintf(stderr, "mural render: need a SCENE and -o PATTERN (see --help)\n");
        return 2;
    }
    mural_error e = { 0, "" };
    if (run_check_params(&p, &e) || frameout_check(out, 0, &e)) {
        fprintf(stderr, "mural render: %s\n", e.msg);
        return 2;
    }
    run_source src;
    memset(&src, 0, sizeof src);
    char *text = NULL;
    scene probe;
    if (scenes_get(scene_arg, &probe) == 0) {
        snprintf(src.builtin, sizeof src.builtin, "%s", scene_arg);
    } else {
        size_t len;
        uint8_t *bytes;
        if (file_read_all(scene_arg, SCENE_FILE_MAX, &bytes, &len, &e) != 0) {
            fprintf(stderr, "mural render: not a built-in scene, and %s\n", e.msg);
            return 2;
        }
        text = (char *)bytes;
        src.text = text;
        src.len = len;
        snprintf(src.name, sizeof src.name, "%s", scene_arg);
        /* the scene's folder, absolute, so nodes started elsewhere resolve the same paths */
        char dir[sizeof src.dir * 2];
        const char *slash = strrchr(scene_arg, '/');
        int dl = slash ? (int)(slash - scene_arg) : 0;
        char cwd[sizeof src.dir];
        if (scene_arg[0] == '/') snprintf(dir, sizeof dir, "%.*s", dl, scene_arg);
        else if (getcwd(cwd, sizeof cwd))
            snprintf(dir, sizeof dir, "%s%s%.*s", cwd, dl ? "/" : "", dl, scene_arg);
        else dir[0] = '\0';
        if (strlen(dir) >= sizeof src.dir) {
            fprintf(stderr, "mural render: %s: path too long\n", scene_arg);
            mem_free(text);
            return 2;
        }
        memcpy(src.dir, dir, strlen(dir) + 1);
    }
    int rc = vm_launch(hostfile, secret, 10.0);
    if (rc) {
        fprintf(stderr, "mural: cannot open a session on the hosts of %s: %s\n", hostfile, vm_last_error());
        mem_free(text);
        return 3;
    }
    vm_set_output(show_output, NULL);
    if (nodes == 0) {
        const vm_host *h;
        int nh;
        vm_config(&h, &nh);
        for (int i = 0; i < nh; i++) nodes += h[i].slots;
        if (nodes < 1) nodes = 1;
    }
    if (run_check_layout(&p, (int)nodes, &e) != 0) {
        fprintf(stderr, "mural render: %s\n", e.msg);
        vm_exit();
        mem_free(text);
        return 2;
    }
    int n = (int)nodes + p.compositors + 2;    /* master, collector, nodes, compositors */
    int *tids = mem_calloc((size_t)n, sizeof *tids);
    comm *c = NULL;
    int status = 1;
    if (!tids) { fprintf(stderr, "mural: out of memory\n"); goto out; }
    tids[0] = vm_mytid();
    char vflag[] = "-v";
    char *nargv[] = { verbose ? vflag : NULL, NULL };
    int started = vm_spawn("mural-node", nargv, -1, n - 1, tids + 1);
    if (started != n - 1) {
        fprintf(stderr, "mural: started %d of %d node tasks: %s\n", started < 0 ? 0 : started, n - 1,
                vm_last_error());
        goto out;
    }
    if ((rc = comm_vm_share(tids, n, RANKS_TAG)) != 0 ||
        (rc = comm_vm_create(tids, n, 0, 1.0, &c)) != 0) {
        fprintf(stderr, "mural: cannot set up the run: %s\n", err_str(rc));
        goto out;
    }
    out_ctx o = { out, NULL, 0, 0, !quiet && isatty(2), clock_now() };
    scene s;
    if (src.builtin[0]) scenes_get(src.builtin, &s);
    if (stats && !(o.stats = fopen(stats, "w"))) {
        fprintf(stderr, "mural: cannot write %s: %s\n", stats, strerror(errno));
        goto out;
    }
    o.total = p.count > 0 ? p.count : (p.orbit_set ? p.orbit.frames : 0);
    run_sink sink = { &o, write_frame, write_stats, show_event };
    run_result res;
    rc = run_master(c, &p, &src, &sink, &res, &e);
    if (o.stats) fclose(o.stats);
    if (rc) {
        fprintf(stderr, "%smural: run failed: %s\n", o.progress ? "\n" : "", err_text(&e, rc));
        goto out;
    }
    char ctext[48] = "";
    if (p.compositors) snprintf(ctext, sizeof ctext, " + %d compositors", p.compositors);
    fprintf(stderr, "mural: %d frames in %.2f s (%.1f fps) on %d nodes%s, load balance mean %.3f "
                    "min %.3f%s\n", res.frames, res.seconds, res.seconds > 0 ? res.frames / res.seconds : 0,
            (int)nodes, ctext, res.lb_mean, res.lb_min, res.nodes_lost ? ", nodes lost" : "");
    status = 0;
out:
    comm_destroy(c);
    mem_free(tids);
    vm_exit();
    mem_free(text);
    return status;
}

int main(int argc, char **argv)
{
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
