/* mural: the launcher.  `mural render` opens a session on the hosts of a hostfile, spawns a
 * collector and render nodes (mural-node), drives the frame loop as the run's master
 * (render/run/run.h) and writes the frames; `mural hosts` says who is up.  Thin: argument
 * parsing and wiring only.  Exit codes: 0 done, 1 the run failed, 2 usage, 3 no cluster. */
#include <fcntl.h>
#include <pwd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/mem.h"
#include "net/comm_vm.h"
#include "net/task.h"
#include "tools/lib/opts.h"
#include "tools/lib/renderopts.h"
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
        "  --nodes N               render nodes (default: the slots of the hosts that are\n"
        "                          up); the collector and any --compositors are tasks on top\n"
        "  --min-nodes N           run only if the hosts that are up offer N slots (default:\n"
        "                          one live host is enough; hosts that are down are named)\n");
    render_options_help(f);
    fprintf(f,
        "exit status: 0 all frames written, 1 the run failed, 2 bad usage, 3 cannot reach the cluster\n");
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
static void print_balance(void *ud, const run_params *p, const run_result *res, int nodes)
{
    vm *ses = ud;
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

/* Parses `mural render`'s arguments into *o and checks them.  -1: go on; else the exit
 * status to end with (0 after --help). */
static int render_args(int argc, char **argv, render_opts *o)
{
    render_opts_init(o);
    o->hostfile = default_path("MURAL_HOSTS", "hosts", o->hb, sizeof o->hb);
    o->secret = default_path("MURAL_SECRET", "secret", o->sb, sizeof o->sb);
    return render_parse(o, argc, argv, 2, "mural render", usage);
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
    if (render_scene_knobs(&o, &src, &text, "mural render") != 0) {
        mem_free(text);
        return 2;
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
        status = render_drive(&o, c, &src, print_balance, ses);
    }
    comm_destroy(c);
    mem_free(tids);
    vm_exit(ses);
    mem_free(text);
    return status;
}

int main(int argc, char **argv)
{
    opt_keep_heap();   /* freed frame and message buffers stay in the heap */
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
