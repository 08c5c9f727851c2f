/* The launcher's side of a cluster, shared by mural's commands (tools/lib/cmds.h): where the
 * hostfile and secret are by default, opening a session, spawning a run's tasks. */
#include <fcntl.h>
#include <pwd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "net/auth.h"
#include "net/comm_vm.h"
#include "net/hostfile.h"
#include "tools/lib/exitcodes.h"
#include "tools/lib/cluster.h"
#include "tools/lib/opts.h"

void cluster_show_output(int tid, int stream, const char *line, size_t len, void *ud)
{
    (void)ud; (void)stream;
    fprintf(stderr, "[t%d] %.*s\n", tid, (int)len, line);
}

/* The home directory: $HOME, else the password database's. */
const char *cluster_home_dir(void)
{
    const char *h = getenv("HOME");
    if (h && h[0]) return h;
    struct passwd *pw = getpwuid(geteuid());
    return pw && pw->pw_dir ? pw->pw_dir : ".";
}

/* The run directory of scripts/rundir.sh (the same rules): $MURAL_RUN, else
 * $XDG_RUNTIME_DIR/mural, else the directory named in ~/.mural/rundir.  0 if there is one and
 * it is private (a directory of ours, no group or other bits, not a symlink). */
int cluster_run_dir(char *buf, size_t n)
{
    const char *run = getenv("MURAL_RUN"), *xdg = getenv("XDG_RUNTIME_DIR");
    if (run && run[0]) snprintf(buf, n, "%s", run);
    else if (xdg && xdg[0]) snprintf(buf, n, "%s/mural", xdg);
    else {
        char rec[4096];
        snprintf(rec, sizeof rec, "%s/.mural/rundir", cluster_home_dir());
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
const char *cluster_default_path(const char *env, const char *name, char *buf, size_t n)
{
    const char *v = getenv(env);
    if (v && v[0]) return v;
    char run[900];
    if (cluster_run_dir(run, sizeof run) == 0) snprintf(buf, n, "%s/%s", run, name);
    else snprintf(buf, n, "%s/.mural/%s", cluster_home_dir(), name);
    if (!strcmp(name, "secret") && access(buf, R_OK) != 0)
        snprintf(buf, n, "%s/.mural/secret", cluster_home_dir());
    return buf;
}

int cluster_launch(const char *prog, const char *hosts_path, const char *secret, double timeout,
                   int min_up, vm **ses)
{
    mural_error e = { 0, "" };
    hostfile hf = { 0 };
    int rc = hostfile_load(hosts_path, &hf, &e);
    hostfile_free(&hf);
    if (rc) {
        fprintf(stderr, "%s: hostfile %s: %s\n", prog, hosts_path, err_text(&e, rc));
        return EXIT_USAGE;
    }
    uint8_t key[AUTH_SECRET_MAX + 1];
    size_t klen;
    rc = auth_load_secret(secret, key, sizeof key, &klen, &e);
    memset(key, 0, sizeof key);
    if (rc) {
        fprintf(stderr, "%s: secret %s: %s\n", prog, secret, err_text(&e, rc));
        return EXIT_USAGE;
    }
    if (vm_launch_some(hosts_path, secret, timeout, min_up, ses, &e) != 0) {
        fprintf(stderr, "%s: cannot reach the cluster of %s: %s\n", prog, hosts_path, e.msg);
        return EXIT_CLUSTER;
    }
    return 0;
}

/* The options of the commands that only talk to the daemons: --hostfile, --secret.  Opens
 * the session.  Returns 0, or the exit status to end with. */
int cluster_open(const char *cmd, int argc, char **argv, vm **ses)
{
    char hb[1024], sb[1024];
    const char *hosts_path = cluster_default_path("MURAL_HOSTS", "hosts", hb, sizeof hb);
    const char *secret = cluster_default_path("MURAL_SECRET", "secret", sb, sizeof sb);
    for (int i = 2; i < argc; i++) {
        int known = !strcmp(argv[i], "--hostfile") || !strcmp(argv[i], "--secret");
        if (known && i + 1 >= argc) {
            fprintf(stderr, "mural %s: %s needs a value (see --help)\n", cmd, argv[i]);
            return 2;
        }
        if (!strcmp(argv[i], "--hostfile")) hosts_path = argv[++i];
        else if (!strcmp(argv[i], "--secret")) secret = argv[++i];
        else if (argv[i][0] == '-') {
            fprintf(stderr, "mural %s: unknown option %s (see --help)\n", cmd, argv[i]);
            return 2;
        } else {
            fprintf(stderr, "mural %s: takes no argument '%s' (see --help)\n", cmd, argv[i]);
            return 2;
        }
    }
    /* one live daemon is enough: hosts lists the others as down, halt stops the live ones */
    char prog[32];
    snprintf(prog, sizeof prog, "mural %s", cmd);
    return cluster_launch(prog, hosts_path, secret, 5.0, 1, ses);
}

/* Spawns the run's n - 1 tasks (collector, nodes, compositors) and makes the communicator;
 * tids[0] is this launcher.  0, or 1 with the reason printed. */
int cluster_start_tasks(vm *ses, const render_opts *o, int n, int *tids, comm **c)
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
long cluster_live_slots(vm *ses, int quiet)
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


void cluster_hosts_json(vm *ses, char *buf, size_t n)
{
    const vm_host *h;
    int nh = 0;
    vm_config(ses, &h, &nh);
    size_t k = (size_t)snprintf(buf, n, "[");
    for (int i = 0; i < nh && k + 340 < n; i++) {
        char name[256];
        snprintf(name, sizeof name, "%s", h[i].name ? h[i].name : "");
        for (char *c = name; *c; c++)
            if (*c == '"' || *c == '\\' || (unsigned char)*c < 0x20) *c = '_';
        k += (size_t)snprintf(buf + k, n - k, "%s{\"host\": \"%s\", \"port\": %d, \"slots\": %d, "
                              "\"up\": %s}", i ? ", " : "", name, h[i].port, h[i].slots,
                              h[i].alive ? "true" : "false");
    }
    if (k + 2 <= n) snprintf(buf + k, n - k, "]");
    else snprintf(buf, n, "[]");
}
