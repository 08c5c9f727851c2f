/* murald: the Mural daemon, one per node.  Parses the command line, checks the secret file,
 * installs signal handlers that only set flags, optionally daemonizes and writes a pidfile,
 * then hands over to daemon_run (net/daemon.h).  `murald --stop` signals the daemon named by
 * the pidfile and waits for it to finish.  See doc/murald.md. */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/log.h"
#include "net/auth.h"
#include "net/daemon.h"
#include "net/sock.h"
#include "tools/lib/exitcodes.h"
#include "tools/lib/opts.h"

static volatile sig_atomic_t stop_flag, child_flag;

static void on_stop(int sig) { (void)sig; stop_flag = 1; }
static void on_child(int sig) { (void)sig; child_flag = 1; }

static void usage(FILE *f)
{
    fprintf(f, "usage: murald [--port P] [--bind ADDR] [--secret FILE] [--programs DIR]\n"
               "              [--foreground] [--log FILE] [--pidfile FILE] [--max-sessions N]\n"
               "              [--handshake-timeout S] [--max-preauth N] [--preauth-per-addr N]\n"
               "              [--log-level L]\n"
               "       murald --stop --pidfile FILE\n"
               "default port %d, secret $HOME/.mural/secret, programs: ../%s next to\n"
               "murald's own directory; at most %d connections authenticating at once, %d from\n"
               "one address.  See doc/murald.md.\n"
               "       murald --version\n"
               EXIT_CODES_HELP,
            DAEMON_PORT, DAEMON_LIBEXEC, DAEMON_MAX_PREAUTH, DAEMON_PREAUTH_ADDR);
}

/* Opens a file murald names on its command line without following a symlink, without
 * blocking on a FIFO, and refuses anything but a regular file owned by this user. */
static int open_own(const char *path, int flags, mode_t mode, const char *what)
{
    int fd = open(path, flags | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK | O_NOCTTY, mode);
    if (fd < 0) {
        fprintf(stderr, "murald: %s %s: %s\n", what, path,
                errno == ELOOP ? "is a symbolic link (refused)" : strerror(errno));
        return -1;
    }
    struct stat st;
    const char *bad = NULL;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) bad = "not a regular file";
    else if (st.st_uid != geteuid()) bad = "owned by another user";
    else if (st.st_mode & (S_IWGRP | S_IWOTH)) bad = "writable by group or others";
    if (bad) {
        fprintf(stderr, "murald: %s %s: %s (refused)\n", what, path, bad);
        close(fd);
        return -1;
    }
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) & ~O_NONBLOCK);
    return fd;
}

/* 1 if pid is a murald of this user: /proc/PID/exe is named murald and the process runs
 * with our effective uid (the owner of /proc/PID).  Without /proc nothing can be checked. */
static int is_our_murald(long pid, char *why, size_t cap)
{
    char p[64], exe[PATH_MAX];
    struct stat st;
    snprintf(p, sizeof p, "/proc/%ld", pid);
    if (stat(p, &st) != 0) { snprintf(why, cap, "no such process"); return 0; }
    if (st.st_uid != geteuid()) { snprintf(why, cap, "the process belongs to uid %ld", (long)st.st_uid); return 0; }
    snprintf(p, sizeof p, "/proc/%ld/exe", pid);
    ssize_t n = readlink(p, exe, sizeof exe - 1);
    if (n <= 0) { snprintf(why, cap, "cannot read %s: %s", p, strerror(errno)); return 0; }
    exe[n] = 0;
    char *del = strstr(exe, " (deleted)");   /* murald rebuilt since it started */
    if (del && del[10] == 0) *del = 0;
    const char *base = strrchr(exe, '/');
    base = base ? base + 1 : exe;
    if (strcmp(base, "murald") != 0) { snprintf(why, cap, "the process is %s, not murald", exe); return 0; }
    return 1;
}

static int stop_daemon(const char *pidfile)
{
    int fd = open_own(pidfile, O_RDONLY, 0, "pidfile");
    char buf[32] = "", why[PATH_MAX + 64];
    long pid = 0;
    if (fd < 0) return 1;
    ssize_t r = read(fd, buf, sizeof buf - 1);
    close(fd);
    if (r > 0) buf[r] = 0;
    char *end;
    pid = strtol(buf, &end, 10);
    if (r <= 0 || end == buf || (*end && *end != '\n') || pid <= 1 || pid > INT_MAX) {
        fprintf(stderr, "murald: cannot read a pid from %s\n", pidfile);
        return 1;
    }
    if (!is_our_murald(pid, why, sizeof why)) {
        fprintf(stderr, "murald: %s names pid %ld: %s; not signalling it\n", pidfile, pid, why);
        return 1;
    }
    if (kill((pid_t)pid, SIGTERM) != 0) {
        fprintf(stderr, "murald: pid %ld: %s\n", pid, strerror(errno));
        return 1;
    }
    for (int i = 0; i < 200; i++) {
        if (kill((pid_t)pid, 0) != 0) return 0;
        clock_sleep(0.05);
    }
    fprintf(stderr, "murald: pid %ld still running after 10 s\n", pid);
    return 1;
}

static char *absolute(const char *p)
{
    char cwd[PATH_MAX], buf[2 * PATH_MAX + 2];
    if (!p) return NULL;
    if (p[0] == '/' || !getcwd(cwd, sizeof cwd)) return strdup(p);
    snprintf(buf, sizeof buf, "%s/%s", cwd, p);
    return strdup(buf);
}

static int daemonize(void)
{
    pid_t p = fork();
    if (p < 0) return -1;
    if (p > 0) _exit(0);
    setsid();
    p = fork();
    if (p < 0) return -1;
    if (p > 0) _exit(0);
    if (chdir("/") != 0) return -1;
    int nul = open("/dev/null", O_RDWR);
    if (nul >= 0) { dup2(nul, 0); dup2(nul, 1); dup2(nul, 2); if (nul > 2) close(nul); }
    return 0;
}

static int is_value_option(const char *a)
{
    static const char *const names[] = { "--port", "--bind", "--secret", "--programs", "--log",
        "--pidfile", "--log-level", "--max-sessions", "--handshake-timeout", "--max-preauth",
        "--preauth-per-addr" };
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (!strcmp(a, names[i])) return 1;
    return 0;
}

int main(int argc, char **argv)
{
    int port = DAEMON_PORT, fg = 0, do_stop = 0, max_sessions = DAEMON_MAX_SESSIONS;
    int max_pre = DAEMON_MAX_PREAUTH, pre_addr = DAEMON_PREAUTH_ADDR;
    const char *bind = "0.0.0.0", *secret = NULL, *programs = NULL, *logfile = NULL;
    const char *pidfile = NULL, *level = "info";
    double hs_timeout = 5.0;
    char defsecret[PATH_MAX];
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int takes = 1;
        if (!strcmp(a, "--port") && v) port = atoi(v);
        else if (!strcmp(a, "--bind") && v) bind = v;
        else if (!strcmp(a, "--secret") && v) secret = v;
        else if (!strcmp(a, "--programs") && v) programs = v;
        else if (!strcmp(a, "--log") && v) logfile = v;
        else if (!strcmp(a, "--pidfile") && v) pidfile = v;
        else if (!strcmp(a, "--log-level") && v) level = v;
        else if (!strcmp(a, "--max-sessions") && v) max_sessions = atoi(v);
        else if (!strcmp(a, "--handshake-timeout") && v) hs_timeout = atof(v);
        else if (!strcmp(a, "--max-preauth") && v) max_pre = atoi(v);
        else if (!strcmp(a, "--preauth-per-addr") && v) pre_addr = atoi(v);
        else {
            takes = 0;
            if (!strcmp(a, "--foreground")) fg = 1;
            else if (!strcmp(a, "--stop")) do_stop = 1;
            else if (!strcmp(a, "--help") || !strcmp(a, "-h")) { usage(stdout); return 0; }
            else if (!strcmp(a, "--version")) { opt_version("murald"); return 0; }
            else if (!v && is_value_option(a)) {
                fprintf(stderr, "murald: %s needs a value (see --help)\n", a);
                return 2;
            }
            else { fprintf(stderr, "murald: unknown option %s (see --help)\n", a); return 2; }
        }
        i += takes;
    }
    if (log_level_parse(level) < 0) {
        fprintf(stderr, "murald: bad value for --log-level '%s' (expected debug, info, warn, "
                        "error or off)\n", level);
        return 2;
    }
    if (do_stop) {
        if (!pidfile) { fprintf(stderr, "murald: --stop needs --pidfile\n"); return 2; }
        return stop_daemon(pidfile);
    }
    if (port <= 0 || port > 65535 || max_sessions <= 0 || hs_timeout <= 0 || max_pre <= 0 ||
        pre_addr <= 0) {
        fprintf(stderr, "murald: bad value: expected --port 1..65535 and positive --max-sessions, "
                        "--handshake-timeout, --max-preauth, --preauth-per-addr (see --help)\n");
        return 2;
    }
    if (!secret) {
        const char *home = getenv("HOME");
        snprintf(defsecret, sizeof defsecret, "%s/.mural/secret", home ? home : ".");
        secret = defsecret;
    }
    uint8_t key[AUTH_SECRET_MAX];
    size_t klen = 0;
    mural_error e = { 0 };
    int rc = auth_load_secret(secret, key, sizeof key, &klen, &e);
    if (rc) { fprintf(stderr, "murald: %s\n", err_text(&e, rc)); return 2; }   /* bad input */
    char progdir[PATH_MAX], given[PATH_MAX];
    if (programs) snprintf(given, sizeof given, "%s", programs);
    else if ((rc = daemon_progdir_default(given, sizeof given, &e)) != 0) {
        fprintf(stderr, "murald: %s\n", err_text(&e, rc));
        return 1;
    }
    if ((rc = daemon_progdir_check(given, progdir, sizeof progdir, &e)) != 0) {
        fprintf(stderr, "murald: %s\n", err_text(&e, rc));
        return 1;
    }
    char *abs_pid = pidfile ? absolute(pidfile) : NULL;
    int lfd;
    if ((rc = sock_listen(bind, port, 64, &lfd, &e)) != 0) {
        fprintf(stderr, "murald: %s\n", err_text(&e, rc));
        return 1;
    }
    if (logfile) {
        int lf = open_own(logfile, O_WRONLY | O_CREAT | O_APPEND, 0600, "log");
        if (lf < 0) return 1;
        log_set_fd(lf);
    }
    int pidfd = -1;
    if (pidfile && (pidfd = open_own(abs_pid ? abs_pid : pidfile, O_WRONLY | O_CREAT, 0644, "pidfile")) < 0)
        return 1;
    if (log_level_parse(level) >= 0) log_set_level(log_level_parse(level));
    char host[256] = "localhost", prefix[300];
    gethostname(host, sizeof host - 1);
    snprintf(prefix, sizeof prefix, "murald@%s:%d", bind, port);
    log_set_prefix(prefix);
    if (!fg && daemonize() != 0) { fprintf(stderr, "murald: cannot daemonize\n"); return 1; }
    if (pidfd >= 0) {
        char line[32];
        int len = snprintf(line, sizeof line, "%ld\n", (long)getpid());
        if (ftruncate(pidfd, 0) != 0 || write(pidfd, line, (size_t)len) != len)
            log_warn("pidfile %s: %s", pidfile, strerror(errno));
        close(pidfd);
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sigemptyset(&sa.sa_mask);
    sa.sa_handler = on_stop;
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    sa.sa_handler = on_child;
    sa.sa_flags = SA_NOCLDSTOP;
    sigaction(SIGCHLD, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    daemon_cfg cfg = { progdir, key, klen, host, max_sessions, DAEMON_MAX_TASKS, hs_timeout,
                       max_pre, pre_addr, &stop_flag, &child_flag };
    log_info("listening on %s:%d, programs in %s", bind, port, progdir);
    rc = daemon_run(&cfg, lfd, &e);
    if (rc == DAEMON_HANDLER_DONE) _exit(0);
    log_info("stopped");
    if (pidfile) unlink(abs_pid ? abs_pid : pidfile);
    free(abs_pid);
    if (rc) { log_error("%s", err_text(&e, rc)); return 1; }
    return 0;
}
