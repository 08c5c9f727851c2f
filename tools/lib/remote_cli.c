/* The command line of mural up and mural down (tools/lib/remote.h): options, the secret, the
 * report line per daemon and the exit status. */
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/mem.h"
#include "net/auth.h"
#include "net/hostfile.h"
#include "tools/lib/cluster.h"
#include "tools/lib/exitcodes.h"
#include "tools/lib/remote.h"

#define REMOTE_SSH_DEFAULT "ssh -T -o BatchMode=yes"

/* Our own install prefix: the directory above the one holding this executable. */
static int own_prefix(char *buf, size_t n)
{
    char exe[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);   /* already resolved */
    if (len <= 0) return -1;
    exe[len] = 0;
    for (int k = 0; k < 2; k++) {
        char *s = strrchr(exe, '/');
        if (!s) return -1;
        *s = 0;
    }
    snprintf(buf, n, "%s", exe[0] ? exe : "/");
    return 0;
}

int remote_cli(remote_action a, int argc, char **argv)
{
    const char *cmd = a == REMOTE_UP ? "up" : "down";
    char hb[1024], sb[1024], pb[PATH_MAX];
    const char *hosts = NULL, *secret = cluster_default_path("MURAL_SECRET", "secret", sb, sizeof sb);
    remote_opts o = { REMOTE_SSH_DEFAULT, NULL, "", "", 60.0 };
    for (int i = 2; i < argc; i++) {
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(argv[i], "--hostfile") && v) hosts = argv[++i];
        else if (!strcmp(argv[i], "--secret") && v && a == REMOTE_UP) secret = argv[++i];
        else if (!strcmp(argv[i], "--ssh") && v) o.ssh = argv[++i];
        else if (!strcmp(argv[i], "--prefix") && v) o.prefix = argv[++i];
        else if (!strcmp(argv[i], "--run-dir") && v) o.run_dir = argv[++i];
        else if (!strcmp(argv[i], "--bind") && v && a == REMOTE_UP) o.bind = argv[++i];
        else if (!strcmp(argv[i], "--timeout") && v) {
            char *end;
            o.timeout = strtod(argv[++i], &end);
            if (*end || !(o.timeout > 0 && o.timeout <= 86400)) {
                fprintf(stderr, "mural %s: bad value for --timeout: '%s' (seconds, > 0)\n", cmd, argv[i]);
                return EXIT_USAGE;
            }
        } else if (argv[i][0] != '-' && !hosts) hosts = argv[i];
        else {
            fprintf(stderr, "mural %s: %s %s (see mural --help)\n", cmd,
                    argv[i][0] == '-' && !v ? "missing value or unknown option" : "unknown option",
                    argv[i]);
            return EXIT_USAGE;
        }
    }
    if (!hosts && a == REMOTE_UP) {
        fprintf(stderr, "mural up: which hosts? usage: mural up HOSTFILE [options]\n");
        return EXIT_USAGE;
    }
    if (!hosts) hosts = cluster_default_path("MURAL_HOSTS", "hosts", hb, sizeof hb);
    if (!o.ssh[0]) { fprintf(stderr, "mural %s: --ssh is empty\n", cmd); return EXIT_USAGE; }
    if (!o.prefix) {
        if (own_prefix(pb, sizeof pb) != 0) {
            fprintf(stderr, "mural %s: cannot find my own install prefix; give --prefix\n", cmd);
            return EXIT_USAGE;
        }
        o.prefix = pb;
    }
    hostfile hf = { 0 };
    mural_error e = { 0, "" };
    int rc = hostfile_load(hosts, &hf, &e);
    if (rc) { fprintf(stderr, "mural %s: %s\n", cmd, err_text(&e, rc)); return EXIT_USAGE; }
    uint8_t key[AUTH_SECRET_MAX];
    size_t klen = 0;
    if (a == REMOTE_UP && (rc = auth_load_secret(secret, key, sizeof key, &klen, &e)) != 0) {
        fprintf(stderr, "mural up: cluster secret: %s (make one: umask 077; head -c 32 "
                        "/dev/urandom | od -An -tx1 | tr -d ' \\n' > FILE)\n", err_text(&e, rc));
        hostfile_free(&hf);
        return EXIT_USAGE;
    }
    remote_result *res = mem_calloc((size_t)hf.n, sizeof *res);
    if (!res) { fprintf(stderr, "mural %s: out of memory\n", cmd); hostfile_free(&hf); return EXIT_FAILED; }
    struct sigaction sa, old;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &sa, &old);   /* an ssh that exits before reading the secret */
    rc = remote_run(&hf, a, &o, a == REMOTE_UP ? key : NULL, klen, res, &e);
    sigaction(SIGPIPE, &old, NULL);
    memset(key, 0, sizeof key);
    if (rc) {
        fprintf(stderr, "mural %s: %s\n", cmd, err_text(&e, rc));
        mem_free(res);
        hostfile_free(&hf);
        return rc == MURAL_EINVAL ? EXIT_USAGE : EXIT_FAILED;
    }
    int count[REMOTE_FAILED + 1] = { 0 };
    for (int i = 0; i < hf.n; i++) {
        const remote_result *r = &res[i];
        count[r->state]++;
        if (r->pid && r->why[0]) printf("%s:%d %s (pid %ld, log %s)\n", hf.hosts[i].name,
                                        hf.hosts[i].port, remote_state_name(r->state), r->pid, r->why);
        else if (r->pid) printf("%s:%d %s (pid %ld)\n", hf.hosts[i].name, hf.hosts[i].port,
                                remote_state_name(r->state), r->pid);
        else printf("%s:%d %s (%s)\n", hf.hosts[i].name, hf.hosts[i].port,
                    remote_state_name(r->state), r->why);
    }
    int failed = count[REMOTE_FAILED];
    if (a == REMOTE_UP)
        printf("mural up: %d of %d daemon%s running (%d started, %d already running, %d failed)\n",
               count[REMOTE_STARTED] + count[REMOTE_RUNNING], hf.n, hf.n == 1 ? "" : "s",
               count[REMOTE_STARTED], count[REMOTE_RUNNING], failed);
    else
        printf("mural down: %d stopped, %d not running, %d failed\n", count[REMOTE_STOPPED],
               count[REMOTE_NOT_RUNNING], failed);
    mem_free(res);
    hostfile_free(&hf);
    return failed ? EXIT_FAILED : EXIT_DONE;
}
