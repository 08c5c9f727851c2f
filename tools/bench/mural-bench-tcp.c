/* mural-bench-tcp: raw TCP throughput on one path, the baseline the sort-first benchmark
 * (scripts/bench-sortfirst.sh) puts its bytes per frame against.
 *
 * The sender writes N MiB in 256 KiB writes, shuts down its write side and waits for the
 * receiver's close, so the time it prints covers the bytes arriving, not only leaving the
 * socket buffer.  MB/s are 10^6 bytes per second.
 *
 *   mural-bench-tcp [--mib N]                   loopback: a forked child sends N MiB
 *                                               (default 256) to the parent over
 *                                               127.0.0.1; also prints memcpy of the same
 *                                               bytes (out of cache) as the in-run
 *                                               baseline and the ratio
 *   mural-bench-tcp --listen ADDR:PORT          receive one connection, print, exit
 *   mural-bench-tcp --send ADDR:PORT [--mib N]  send N MiB (default 64) to a listener
 *
 * Addresses must be numeric IPv4 (the benchmark uses 127.0.0.1 or a network namespace's
 * 10.250.0.I).  Output: one line "tcp: N MiB in T s: X MB/s" (and the memcpy line).  Not a
 * test: it never fails on a slow figure; exit 1 only when the connection fails. */
#include "core/clock.h"
#include "core/mem.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#define CHUNK ((size_t)256 * 1024)
#define MAX_MIB 65536

static int parse_addr(const char *s, struct sockaddr_in *sa)
{
    char host[64];
    const char *colon = strrchr(s, ':');
    if (!colon || (size_t)(colon - s) >= sizeof host) return -1;
    memcpy(host, s, (size_t)(colon - s));
    host[colon - s] = 0;
    char *end;
    long port = strtol(colon + 1, &end, 10);
    if (*end || port < 0 || port > 65535) return -1;
    memset(sa, 0, sizeof *sa);
    sa->sin_family = AF_INET;
    sa->sin_port = htons((unsigned short)port);
    return inet_pton(AF_INET, host, &sa->sin_addr) == 1 ? 0 : -1;
}

static int listen_on(const struct sockaddr_in *sa, unsigned short *port)
{
    int s = socket(AF_INET, SOCK_STREAM, 0);
    if (s < 0) return -1;
    int one = 1;
    setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    struct sockaddr_in a = *sa;
    socklen_t len = sizeof a;
    if (bind(s, (const struct sockaddr *)&a, sizeof a) || listen(s, 1) ||
        getsockname(s, (struct sockaddr *)&a, &len)) {
        close(s);
        return -1;
    }
    if (port) *port = ntohs(a.sin_port);
    return s;
}

/* Receives until EOF, then closes: the sender's wait for that close ends its timing. */
static long long receive_all(int ls, unsigned char *buf)
{
    int s = accept(ls, NULL, NULL);
    if (s < 0) return -1;
    long long total = 0;
    for (;;) {
        ssize_t n = read(s, buf, CHUNK);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        total += n;
    }
    close(s);
    return total;
}

static double send_all(const struct sockaddr_in *sa, unsigned char *buf, long mib)
{
    int s = socket(AF_INET, SOCK_STREAM, 0);
    if (s < 0) return -1;
    for (int tries = 0; connect(s, (const struct sockaddr *)sa, sizeof *sa); tries++) {
        if (tries == 50) { close(s); return -1; }          /* the listener may be starting */
        clock_sleep(0.1);
        close(s);
        if ((s = socket(AF_INET, SOCK_STREAM, 0)) < 0) return -1;
    }
    double t0 = clock_now();
    long long left = (long long)mib << 20;
    while (left > 0) {
        size_t want = left < (long long)CHUNK ? (size_t)left : CHUNK;
        ssize_t n = write(s, buf, want);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) { close(s); return -1; }
        left -= n;
    }
    shutdown(s, SHUT_WR);
    while (read(s, buf, CHUNK) > 0) { }
    double t = clock_now() - t0;
    close(s);
    return t;
}

static void report(long mib, double t)
{
    printf("tcp: %ld MiB in %.3f s: %.1f MB/s\n", mib, t, t > 0 ? (double)(mib << 20) / t / 1e6 : 0);
}

/* Copy bandwidth out of cache (two 32 MiB buffers): loopback TCP is copies through the
 * kernel, so this says how far from memory speed the socket path is. */
#define COPY_BUF ((size_t)32 << 20)
static double memcpy_mbs(long mib)
{
    unsigned char *src = mem_alloc(COPY_BUF), *dst = mem_alloc(COPY_BUF);
    double best = 0;
    if (src && dst) {
        memset(src, 0x5a, COPY_BUF);
        memset(dst, 0, COPY_BUF);
        for (int rep = 0; rep < 3; rep++) {
            double t0 = clock_now();
            long long done = 0;
            for (; done < ((long long)mib << 20); done += (long long)COPY_BUF) {
                memcpy(dst, src, COPY_BUF);
                src[done % COPY_BUF] ^= dst[COPY_BUF - 1];
            }
            double t = clock_now() - t0;
            double v = t > 0 ? (double)done / t / 1e6 : 0;
            if (v > best) best = v;
        }
    }
    mem_free(src);
    mem_free(dst);
    return best;
}

int main(int argc, char **argv)
{
    const char *listen_addr = NULL, *send_addr = NULL;
    long mib = -1;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--listen") && i + 1 < argc) listen_addr = argv[++i];
        else if (!strcmp(argv[i], "--send") && i + 1 < argc) send_addr = argv[++i];
        else if (!strcmp(argv[i], "--mib") && i + 1 < argc) {
            char *end;
            mib = strtol(argv[++i], &end, 10);
            if (*end || mib < 1 || mib > MAX_MIB) {
                fprintf(stderr, "mural-bench-tcp: --mib takes 1..%d\n", MAX_MIB);
                return 2;
            }
        } else {
            fprintf(stderr, "usage: mural-bench-tcp [--mib N] | --listen ADDR:PORT | "
                            "--send ADDR:PORT [--mib N]\n");
            return 2;
        }
    }
    signal(SIGPIPE, SIG_IGN);
    unsigned char *buf = mem_alloc(CHUNK);
    if (!buf) { fprintf(stderr, "mural-bench-tcp: out of memory\n"); return 1; }
    for (size_t i = 0; i < CHUNK; i++) buf[i] = (unsigned char)(i * 131u + 7u);
    struct sockaddr_in sa;
    int rc = 0;
    if (listen_addr) {
        int ls = parse_addr(listen_addr, &sa) ? -1 : listen_on(&sa, NULL);
        if (ls < 0) { fprintf(stderr, "mural-bench-tcp: cannot listen on %s\n", listen_addr); rc = 1; }
        else {
            long long n = receive_all(ls, buf);
            close(ls);
            if (n < 0) rc = 1;
            else printf("tcp: received %lld bytes\n", n);
        }
    } else if (send_addr) {
        double t = parse_addr(send_addr, &sa) ? -1 : send_all(&sa, buf, mib > 0 ? mib : 64);
        if (t < 0) { fprintf(stderr, "mural-bench-tcp: cannot send to %s\n", send_addr); rc = 1; }
        else report(mib > 0 ? mib : 64, t);
    } else {
        if (mib < 0) mib = 256;
        unsigned short port = 0;
        parse_addr("127.0.0.1:0", &sa);
        int ls = listen_on(&sa, &port);
        if (ls < 0) { fprintf(stderr, "mural-bench-tcp: cannot listen on loopback\n"); mem_free(buf); return 1; }
        fflush(stdout);
        pid_t child = fork();
        if (child < 0) { close(ls); mem_free(buf); return 1; }
        if (child == 0) {
            long long n = receive_all(ls, buf);
            _exit(n < 0 ? 1 : 0);
        }
        close(ls);
        sa.sin_port = htons(port);
        double t = send_all(&sa, buf, mib);
        int st = 0;
        waitpid(child, &st, 0);
        if (t < 0) { fprintf(stderr, "mural-bench-tcp: loopback transfer failed\n"); rc = 1; }
        else {
            report(mib, t);
            double mc = memcpy_mbs(mib);
            double tcp = (double)(mib << 20) / t / 1e6;
            printf("memcpy baseline: %.1f MB/s; tcp loopback / memcpy = %.3f\n", mc, mc > 0 ? tcp / mc : 0);
        }
    }
    mem_free(buf);
    return rc;
}
