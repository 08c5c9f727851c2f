/* The view page's server (tools/lib/session_view.h).  Single-threaded, inside the session's
 * loop: one connection at a time, read within 3 s and at most HTTP_MAX bytes, answered and
 * closed.  Every request needs the token (?t=...): without it, 403. */
#include "tools/lib/session_view.h"
#include "core/clock.h"
#include "core/mem.h"
#include "net/http.h"
#include "tools/lib/session_page.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#define SVIEW_READ_S 3.0   /* a request must arrive within this */

struct sview {
    int    lfd;
    msess *s;
    char   token[33];
};

int sview_fd(const sview *v) { return v->lfd; }

int sview_open(int port, msess *s, sview **out, char *url, size_t cap)
{
    *out = NULL;
    sview *v = mem_calloc(1, sizeof *v);
    if (!v) return -1;
    v->s = s;
    unsigned char r[16];
    int fd = open("/dev/urandom", O_RDONLY);
    if (fd < 0 || read(fd, r, sizeof r) != (ssize_t)sizeof r) {
        fprintf(stderr, "mural session: no random token (/dev/urandom)\n");
        if (fd >= 0) close(fd);
        mem_free(v);
        return -1;
    }
    close(fd);
    for (int i = 0; i < 16; i++) snprintf(v->token + 2 * i, 3, "%02x", r[i]);
    v->lfd = socket(AF_INET, SOCK_STREAM, 0);
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((unsigned short)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);          /* 127.0.0.1 only */
    int one = 1;
    if (v->lfd >= 0) setsockopt(v->lfd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    socklen_t al = sizeof a;
    if (v->lfd < 0 || bind(v->lfd, (struct sockaddr *)&a, sizeof a) != 0 || listen(v->lfd, 16) != 0 ||
        getsockname(v->lfd, (struct sockaddr *)&a, &al) != 0) {
        fprintf(stderr, "mural session: cannot serve the view on 127.0.0.1:%d: %s\n", port, strerror(errno));
        if (v->lfd >= 0) close(v->lfd);
        mem_free(v);
        return -1;
    }
    fcntl(v->lfd, F_SETFL, O_NONBLOCK);
    snprintf(url, cap, "http://127.0.0.1:%d/?t=%s", ntohs(a.sin_port), v->token);
    *out = v;
    return 0;
}

void sview_close(sview *v)
{
    if (!v) return;
    close(v->lfd);
    mem_free(v);
}

static void write_all(int fd, const void *p, size_t n)
{
    const char *b = p;
    double until = clock_now() + 5.0;
    while (n > 0 && clock_now() < until) {
        ssize_t k = write(fd, b, n);
        if (k < 0 && (errno == EINTR || errno == EAGAIN)) {
            struct pollfd q = { fd, POLLOUT, 0 };
            poll(&q, 1, 100);
            continue;
        }
        if (k <= 0) return;
        b += k;
        n -= (size_t)k;
    }
}

static void respond(int fd, int code, const char *type, const void *body, size_t len)
{
    const char *what = code == 200 ? "OK" : code == 400 ? "Bad Request" : code == 403 ? "Forbidden"
                     : code == 404 ? "Not Found" : code == 409 ? "Conflict" : code == 413 ? "Too Large"
                     : "Error";
    char h[256];
    int n = snprintf(h, sizeof h, "HTTP/1.1 %d %s\r\nContent-Type: %s\r\nContent-Length: %zu\r\n"
                     "Cache-Control: no-store\r\nConnection: close\r\n\r\n", code, what, type, len);
    write_all(fd, h, (size_t)n);
    write_all(fd, body, len);
}

static void text(int fd, int code, const char *s)
{
    respond(fd, code, "text/plain; charset=utf-8", s, strlen(s));
}

/* The token, compared in constant time. */
static int token_ok(const sview *v, const http_req *r)
{
    char t[64];
    if (http_query_get(r->query, "t", t, sizeof t) != 0 || strlen(t) != 32) return 0;
    unsigned d = 0;
    for (int i = 0; i < 32; i++) d |= (unsigned)(t[i] ^ v->token[i]);
    return d == 0;
}

int sview_serve(sview *v, int busy)
{
    int fd = accept(v->lfd, NULL, NULL);
    if (fd < 0) return 0;
    fcntl(fd, F_SETFL, O_NONBLOCK);
    char *buf = mem_alloc(HTTP_MAX + 1);
    if (!buf) { close(fd); return 0; }
    size_t n = 0;
    http_req r;
    mural_error e = { 0, "" };
    int rc = 1, quit = 0;
    double until = clock_now() + SVIEW_READ_S;
    while (rc == 1) {
        struct pollfd q = { fd, POLLIN, 0 };
        int left = (int)((until - clock_now()) * 1000);
        if (left <= 0 || poll(&q, 1, left) <= 0) break;
        ssize_t k = read(fd, buf + n, HTTP_MAX - n);
        if (k < 0 && (errno == EINTR || errno == EAGAIN)) continue;
        if (k <= 0) break;
        n += (size_t)k;
        rc = http_parse(buf, n, &r, &e);
        if (rc == 1 && n >= HTTP_MAX) rc = MURAL_ERANGE;
    }
    if (rc == 1) {
        text(fd, 400, "expected a whole request within 3 s\n");
    } else if (rc < 0) {
        char m[300];
        snprintf(m, sizeof m, "%s\n", e.msg);
        text(fd, rc == MURAL_ERANGE ? 413 : 400, m);
    } else if (!token_ok(v, &r)) {
        text(fd, 403, "forbidden: the page's token is missing or wrong\n");
    } else if (!strcmp(r.path, "/") && !strcmp(r.method, "GET")) {
        size_t len = 0, k = 0;
        for (int i = 0; session_page_html[i]; i++) len += strlen(session_page_html[i]);
        char *page = mem_alloc(len + 1);
        for (int i = 0; page && session_page_html[i]; i++) {
            memcpy(page + k, session_page_html[i], strlen(session_page_html[i]));
            k += strlen(session_page_html[i]);
        }
        if (page) respond(fd, 200, "text/html; charset=utf-8", page, len);
        else text(fd, 500, "out of memory\n");
        mem_free(page);
    } else if (!strcmp(r.path, "/state")) {
        char js[8192];
        msess_state_json(v->s, js, sizeof js);
        respond(fd, 200, "application/json", js, strlen(js));
    } else if (!strcmp(r.path, "/frame")) {
        unsigned char *png;
        size_t len;
        if (msess_last_png(v->s, &png, &len) != 0) text(fd, 404, "no frame yet\n");
        else { respond(fd, 200, "image/png", png, len); mem_free(png); }
    } else if (!strcmp(r.path, "/stats")) {
        char *js;
        if (msess_stats_json(v->s, &js) != 0) text(fd, 500, "out of memory\n");
        else { respond(fd, 200, "application/json", js, strlen(js)); mem_free(js); }
    } else if (!strcmp(r.path, "/cmd") && !strcmp(r.method, "POST")) {
        char line[8192], reply[4096];
        if (busy) {
            text(fd, 409, "error: busy rendering\n");
        } else if (r.body_len >= sizeof line || memchr(r.body, '\n', r.body_len)) {
            text(fd, 400, "error: expected one command line\n");
        } else {
            memcpy(line, r.body, r.body_len);
            line[r.body_len] = 0;
            quit = msess_exec(v->s, line, reply, sizeof reply);
            printf("%s\n", reply[0] ? reply : "ok");
            fflush(stdout);
            text(fd, 200, reply[0] ? reply : "ok");
        }
    } else {
        text(fd, 404, "no such page\n");
    }
    mem_free(buf);
    close(fd);
    return quit;
}
