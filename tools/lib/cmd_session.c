/* mural session [SCRIPT]: a session that keeps the tasks and their data between renders
 * (doc/session.md).  Commands come from SCRIPT, or standard input (a prompt on a terminal),
 * and from the control socket RUN/session-NAME.sock (mode 0600) that `mural send NAME ...`
 * writes to; each gets one reply line on standard output (socket clients get theirs back).
 * SIGINT/SIGTERM close the session, also in the middle of a render.  --view PORT serves the
 * view page (tools/lib/session_view.h) on 127.0.0.1. */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "core/clock.h"
#include "net/task.h"
#include "render/session/lang.h"
#include "tools/lib/cluster.h"
#include "tools/lib/cmds.h"
#include "tools/lib/opts.h"
#include "tools/lib/session_cmds.h"
#include "tools/lib/session_view.h"

static volatile sig_atomic_t stop_flag;
static void on_signal(int sig) { (void)sig; stop_flag = 1; }

typedef struct ctl {
    int    lfd;                 /* listening control socket, -1 none */
    char   path[sizeof ((struct sockaddr_un *)0)->sun_path];
    msess *s;
    sview *view;                /* --view PORT, or NULL */
    int    closing;             /* a client asked close/quit during a render */
} ctl;

int session_socket_path(const char *name, char *buf, size_t n);
int session_socket_path(const char *name, char *buf, size_t n)
{
    char run[1024];
    if (cluster_run_dir(run, sizeof run) != 0) return -1;
    int k = snprintf(buf, n, "%s/session-%s.sock", run, name);
    return k > 0 && (size_t)k < n ? 0 : -1;
}

static int valid_name(const char *s)
{
    if (!*s || strlen(s) > 40) return 0;
    for (; *s; s++)
        if (!((*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') || (*s >= '0' && *s <= '9') ||
              *s == '-' || *s == '_'))
            return 0;
    return 1;
}

static int ctl_listen(ctl *c, const char *name)
{
    if (session_socket_path(name, c->path, sizeof c->path) != 0) {
        fprintf(stderr, "mural session: no private run directory for the control socket "
                        "(scripts/rundir.sh; $MURAL_RUN)\n");
        return -1;
    }
    int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    if (fd < 0) return -1;
    struct sockaddr_un a;
    memset(&a, 0, sizeof a);
    a.sun_family = AF_UNIX;
    snprintf(a.sun_path, sizeof a.sun_path, "%s", c->path);
    if (connect(fd, (struct sockaddr *)&a, sizeof a) == 0) {
        fprintf(stderr, "mural session: a session named '%s' is running (%s)\n", name, c->path);
        close(fd);
        return -1;
    }
    close(fd);
    unlink(c->path);                      /* a stale socket of a session that died */
    fd = socket(AF_UNIX, SOCK_STREAM, 0);
    mode_t old = umask(077);
    int rc = fd < 0 ? -1 : bind(fd, (struct sockaddr *)&a, sizeof a);
    umask(old);
    if (rc == 0) rc = chmod(c->path, 0600);
    if (rc == 0) rc = listen(fd, 16);
    if (rc != 0) {
        fprintf(stderr, "mural session: cannot listen on %s: %s\n", c->path, strerror(errno));
        if (fd >= 0) close(fd);
        return -1;
    }
    fcntl(fd, F_SETFL, O_NONBLOCK);
    c->lfd = fd;
    return 0;
}

/* Reads one line from a client (bounded: SESS_LINE_MAX bytes, 5 s). */
static int read_client_line(int fd, char *buf, size_t cap)
{
    size_t n = 0;
    double until = clock_now() + 5.0;
    while (n + 1 < cap) {
        struct pollfd p = { fd, POLLIN, 0 };
        int left = (int)((until - clock_now()) * 1000);
        if (left <= 0 || poll(&p, 1, left) <= 0) return -1;
        ssize_t k = read(fd, buf + n, cap - 1 - n);
        if (k <= 0) break;
        n += (size_t)k;
        if (memchr(buf, '\n', n)) break;
    }
    buf[n] = 0;
    char *nl = strchr(buf, '\n');
    if (nl) *nl = 0;
    else if (n + 1 >= cap) return -1;
    return 0;
}

static void write_line(int fd, const char *s)
{
    size_t n = strlen(s), off = 0;
    while (off < n) {
        ssize_t k = write(fd, s + off, n - off);
        if (k <= 0) return;
        off += (size_t)k;
    }
    if (write(fd, "\n", 1) < 0) return;
}

/* One client: one command, one reply.  busy: a render runs (only close/quit are taken). 1
 * after quit. */
static int serve_client(ctl *c, int busy)
{
    int fd = accept(c->lfd, NULL, NULL);
    if (fd < 0) return 0;
    fcntl(fd, F_SETFL, 0);
    char line[SESS_LINE_MAX], r[4096];
    int quit = 0;
    if (read_client_line(fd, line, sizeof line) != 0) {
        write_line(fd, "error: expected one command line (at most 8191 bytes, within 5 s)");
    } else if (busy) {
        char w[16] = "";
        sscanf(line, "%15s", w);
        if (!strcmp(w, "close") || !strcmp(w, "quit")) {
            c->closing = !strcmp(w, "quit") ? 2 : 1;
            write_line(fd, "ok closing: the render is stopped");
        } else {
            write_line(fd, "error: busy rendering (only close and quit are taken now)");
        }
    } else {
        quit = msess_exec(c->s, line, r, sizeof r);
        printf("%s\n", r);
        fflush(stdout);
        write_line(fd, r[0] ? r : "ok");
    }
    close(fd);
    return quit;
}

/* Between frames of a render: a signal or a client's close stops it. */
static int render_poll(void *ud)
{
    ctl *c = ud;
    if (c->lfd >= 0) {
        struct pollfd p = { c->lfd, POLLIN, 0 };
        while (!c->closing && poll(&p, 1, 0) > 0) serve_client(c, 1);
    }
    if (c->view) {                         /* the page sees the frames as they arrive */
        struct pollfd p = { sview_fd(c->view), POLLIN, 0 };
        for (int k = 0; k < 16 && poll(&p, 1, 0) > 0; k++) sview_serve(c->view, 1);
    }
    return stop_flag || c->closing;
}

int cmd_session(int argc, char **argv)
{
    const char *hostfile = NULL, *secret = NULL, *script = NULL, *name = "default";
    char hb[1024], sb[1024];
    long nodes = 0, view_port = -1;
    int no_input = 0, verbose = 0;
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--hostfile") && i + 1 < argc) hostfile = argv[++i];
        else if (!strcmp(argv[i], "--secret") && i + 1 < argc) secret = argv[++i];
        else if (!strcmp(argv[i], "--name") && i + 1 < argc) name = argv[++i];
        else if (!strcmp(argv[i], "--nodes") && i + 1 < argc) {
            if (opt_int(argv[++i], 1, 4096, &nodes)) {
                fprintf(stderr, "mural session: expected --nodes 1..4096, got '%s'\n", argv[i]);
                return 2;
            }
        } else if (!strcmp(argv[i], "--view") && i + 1 < argc) {
            if (opt_int(argv[++i], 0, 65535, &view_port)) {
                fprintf(stderr, "mural session: expected --view PORT (0..65535), got '%s'\n", argv[i]);
                return 2;
            }
        } else if (!strcmp(argv[i], "--no-input")) no_input = 1;
        else if (!strcmp(argv[i], "--verbose")) verbose = 1;
        else if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "mural session: unknown option %s (see --help)\n", argv[i]);
            return 2;
        } else if (!script) script = argv[i];
        else { fprintf(stderr, "mural session: one SCRIPT at most\n"); return 2; }
    }
    if (!valid_name(name)) {
        fprintf(stderr, "mural session: a name is 1..40 letters, digits, '-' or '_'\n");
        return 2;
    }
    if (!hostfile) hostfile = cluster_default_path("MURAL_HOSTS", "hosts", hb, sizeof hb);
    if (!secret) secret = cluster_default_path("MURAL_SECRET", "secret", sb, sizeof sb);
    int in = -1;
    if (script && !(in = open(script, O_RDONLY), in >= 0)) {
        fprintf(stderr, "mural session: cannot read %s: %s\n", script, strerror(errno));
        return 2;
    }
    if (!script && !no_input) in = 0;
    ctl c;
    memset(&c, 0, sizeof c);
    c.lfd = -1;
    if (ctl_listen(&c, name) != 0) { if (in > 0) close(in); return 2; }
    vm *ses;
    mural_error e = { 0, "" };
    if (vm_launch_some(hostfile, secret, 10.0, 1, &ses, &e) != 0) {
        fprintf(stderr, "mural: cannot open a session on the hosts of %s: %s\n", hostfile, e.msg);
        close(c.lfd);
        unlink(c.path);
        if (in > 0) close(in);
        return 3;
    }
    vm_set_output(ses, cluster_show_output, NULL);
    if (msess_create(ses, nodes, verbose, &c.s) != 0) {
        vm_exit(ses);
        close(c.lfd);
        unlink(c.path);
        return 1;
    }
    msess_set_poll(c.s, render_poll, &c);
    if (view_port >= 0) {
        char url[200];
        if (sview_open((int)view_port, c.s, &c.view, url, sizeof url) != 0) {
            msess_destroy(c.s);
            close(c.lfd);
            unlink(c.path);
            if (in > 0) close(in);
            return 2;
        }
        fprintf(stderr, "mural session '%s': view %s\n", name, url);
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    fprintf(stderr, "mural session '%s': control socket %s\n", name, c.path);
    int prompt = in == 0 && isatty(0);
    char line[SESS_LINE_MAX], r[4096];
    size_t have = 0;
    int quit = 0;
    if (prompt) { printf("mural> "); fflush(stdout); }
    while (!quit && !stop_flag && !c.closing) {
        char *nl;
        while (!quit && in >= 0 && (nl = memchr(line, '\n', have)) != NULL) {   /* whole lines */
            *nl = 0;
            quit = msess_exec(c.s, line, r, sizeof r);
            if (r[0]) printf("%s\n", r);
            size_t used = (size_t)(nl + 1 - line);
            memmove(line, nl + 1, have - used);
            have -= used;
            if (prompt && !quit) printf("mural> ");
            fflush(stdout);
            if (stop_flag || c.closing) break;
        }
        if (quit || stop_flag || c.closing) break;
        struct pollfd p[3] = { { c.lfd, POLLIN, 0 }, { c.view ? sview_fd(c.view) : -1, POLLIN, 0 },
                               { in, POLLIN, 0 } };
        int np = in >= 0 ? 3 : 2;
        int k = poll(p, (nfds_t)np, 1000);
        if (k < 0 && errno != EINTR) break;
        if (k <= 0) { vm_serve(ses, 0); continue; }
        if (p[0].revents & POLLIN) quit = serve_client(&c, 0);
        if (!quit && c.view && (p[1].revents & POLLIN)) quit = sview_serve(c.view, 0);
        if (np == 3 && (p[2].revents & (POLLIN | POLLHUP))) {
            ssize_t got = read(in, line + have, sizeof line - 1 - have);
            if (got <= 0) {                               /* end of the script or input */
                if (have) { line[have++] = '\n'; continue; }
                if (in > 0) close(in);
                in = -1;
                if (!no_input) break;
            } else {
                have += (size_t)got;
                if (have == sizeof line - 1 && !memchr(line, '\n', have)) {
                    printf("error: line longer than %d bytes\n", SESS_LINE_MAX - 1);
                    have = 0;
                }
            }
        }
    }
    if (stop_flag || c.closing) printf("ok closed%s\n", stop_flag ? " (signal)" : "");
    fflush(stdout);
    sview_close(c.view);
    msess_destroy(c.s);                    /* tells the tasks to quit, ends the session */
    close(c.lfd);
    unlink(c.path);
    if (in > 0) close(in);
    return 0;
}
