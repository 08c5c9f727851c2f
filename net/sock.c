/* TCP helpers.  Everything waits in poll(2) with a deadline on the monotonic clock, so a
 * signal that interrupts a wait (EINTR) just resumes it with the time that is left. */
#include "net/sock.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "core/clock.h"

int sock_set_nonblock(int fd, int on)
{
    int fl = fcntl(fd, F_GETFL);
    if (fl < 0) return MURAL_ESYS;
    fl = on ? fl | O_NONBLOCK : fl & ~O_NONBLOCK;
    return fcntl(fd, F_SETFL, fl) < 0 ? MURAL_ESYS : 0;
}

int sock_set_nodelay(int fd)
{
    int one = 1;
    return setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one) < 0 ? MURAL_ESYS : 0;
}

int sock_set_cloexec(int fd)
{
    int fl = fcntl(fd, F_GETFD);
    if (fl < 0 || fcntl(fd, F_SETFD, fl | FD_CLOEXEC) < 0) return MURAL_ESYS;
    return 0;
}

static int resolve(const char *host, int port, int passive, struct addrinfo **res, mural_error *e)
{
    struct addrinfo hints;
    char ps[16];
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_STREAM;
    if (passive) hints.ai_flags = AI_PASSIVE;
    if (port < 0 || port > 65535) return err_set(e, MURAL_EINVAL, "bad port %d", port);
    snprintf(ps, sizeof ps, "%d", port);
    int rc = getaddrinfo(host && *host ? host : NULL, ps, &hints, res);
    if (rc) return err_set(e, MURAL_EINVAL, "%s: %s", host ? host : "*", gai_strerror(rc));
    return 0;
}

int sock_listen(const char *addr, int port, int backlog, int *fd, mural_error *e)
{
    struct addrinfo *ai;
    int rc = resolve(addr, port, 1, &ai, e);
    if (rc) return rc;
    int s = socket(ai->ai_family, ai->ai_socktype, 0), one = 1;
    if (s < 0) { freeaddrinfo(ai); return err_set(e, MURAL_ESYS, "socket: %s", strerror(errno)); }
    setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sock_set_cloexec(s);
    if (bind(s, ai->ai_addr, ai->ai_addrlen) < 0 || listen(s, backlog) < 0) {
        int er = errno;
        close(s);
        freeaddrinfo(ai);
        return err_set(e, MURAL_ESYS, "listen %s:%d: %s", addr ? addr : "*", port, strerror(er));
    }
    freeaddrinfo(ai);
    *fd = s;
    return 0;
}

int sock_wait(int fd, int events, double timeout, mural_error *e)
{
    double end = clock_now() + timeout;
    for (;;) {
        int ms = -1;
        if (timeout >= 0) {
            double left = end - clock_now();
            ms = left <= 0 ? 0 : (int)(left * 1000) + 1;
        }
        struct pollfd p = { fd, (short)events, 0 };
        int n = poll(&p, 1, ms);
        if (n > 0) return 0;
        if (n == 0) return err_set(e, MURAL_ETIMEDOUT, "timed out after %.1f s", timeout);
        if (errno != EINTR) return err_set(e, MURAL_ESYS, "poll: %s", strerror(errno));
    }
}

int sock_connect(const char *host, int port, double timeout, int *fd, mural_error *e)
{
    struct addrinfo *ai;
    int rc = resolve(host, port, 0, &ai, e);
    if (rc) return rc;
    int s = socket(ai->ai_family, ai->ai_socktype, 0);
    if (s < 0) { freeaddrinfo(ai); return err_set(e, MURAL_ESYS, "socket: %s", strerror(errno)); }
    sock_set_cloexec(s);
    sock_set_nonblock(s, 1);
    if (connect(s, ai->ai_addr, ai->ai_addrlen) < 0) {
        if (errno != EINPROGRESS) {
            int er = errno;
            rc = err_set(e, er == ECONNREFUSED ? MURAL_ECLOSED : MURAL_ESYS, "connect %s:%d: %s",
                         host, port, strerror(er));
            goto fail;
        }
        if ((rc = sock_wait(s, POLLOUT, timeout, e)) != 0) {
            err_prefix(e, "connect");
            goto fail;
        }
        int er = 0;
        socklen_t len = sizeof er;
        getsockopt(s, SOL_SOCKET, SO_ERROR, &er, &len);
        if (er) {
            rc = err_set(e, er == ECONNREFUSED ? MURAL_ECLOSED : MURAL_ESYS, "connect %s:%d: %s",
                         host, port, strerror(er));
            goto fail;
        }
    }
    freeaddrinfo(ai);
    sock_set_nonblock(s, 0);
    sock_set_nodelay(s);
    *fd = s;
    return 0;
fail:
    close(s);
    freeaddrinfo(ai);
    return rc;
}

int sock_accept(int lfd, int *fd, char *peer, size_t peerlen, mural_error *e)
{
    struct sockaddr_in sa;
    socklen_t len = sizeof sa;
    int s;
    do s = accept(lfd, (struct sockaddr *)&sa, &len); while (s < 0 && errno == EINTR);
    if (s < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == ECONNABORTED) return MURAL_EAGAIN;
        return err_set(e, MURAL_ESYS, "accept: %s", strerror(errno));
    }
    sock_set_cloexec(s);
    sock_set_nodelay(s);
    if (peer && peerlen) {
        char ip[INET_ADDRSTRLEN] = "?";
        inet_ntop(AF_INET, &sa.sin_addr, ip, sizeof ip);
        snprintf(peer, peerlen, "%s:%d", ip, ntohs(sa.sin_port));
    }
    *fd = s;
    return 0;
}

int sock_local(int fd, char *ip, size_t iplen, int *port, mural_error *e)
{
    struct sockaddr_in sa;
    socklen_t len = sizeof sa;
    if (getsockname(fd, (struct sockaddr *)&sa, &len) < 0)
        return err_set(e, MURAL_ESYS, "getsockname: %s", strerror(errno));
    if (ip && !inet_ntop(AF_INET, &sa.sin_addr, ip, (socklen_t)iplen))
        return err_set(e, MURAL_ESYS, "inet_ntop: %s", strerror(errno));
    if (port) *port = ntohs(sa.sin_port);
    return 0;
}

int sock_read_full(int fd, void *p, size_t n, double timeout, mural_error *e)
{
    double end = clock_now() + timeout;
    char *c = p;
    while (n) {
        /* With a deadline, wait first: a blocking descriptor must not block in read(). */
        if (timeout >= 0) {
            double left = end - clock_now();
            int rc = sock_wait(fd, POLLIN, left > 0 ? left : 0, e);
            if (rc) return rc;
        }
        ssize_t got = read(fd, c, n);
        if (got > 0) { c += got; n -= (size_t)got; continue; }
        if (got == 0) return err_set(e, MURAL_ECLOSED, "connection closed by peer");
        if (errno == EINTR) continue;
        if (errno != EAGAIN && errno != EWOULDBLOCK)
            return err_set(e, MURAL_EIO, "read: %s", strerror(errno));
        double left = timeout < 0 ? -1 : end - clock_now();
        if (timeout >= 0 && left <= 0) return err_set(e, MURAL_ETIMEDOUT, "read timed out");
        int rc = sock_wait(fd, POLLIN, left, e);
        if (rc) return rc;
    }
    return 0;
}

int sock_writev_some(int fd, struct iovec **iov, int *niov, mural_error *e)
{
    while (*niov > 0) {
        struct msghdr m;
        memset(&m, 0, sizeof m);
        m.msg_iov = *iov;
        m.msg_iovlen = *niov > 64 ? 64 : *niov;
        ssize_t put = sendmsg(fd, &m, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (put < 0) {
            if (errno == EINTR) continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK) return MURAL_EAGAIN;
            if (errno == EPIPE || errno == ECONNRESET)
                return err_set(e, MURAL_ECLOSED, "write: %s", strerror(errno));
            return err_set(e, MURAL_EIO, "write: %s", strerror(errno));
        }
        size_t left = (size_t)put;
        while (*niov > 0 && left >= (*iov)->iov_len) {
            left -= (*iov)->iov_len;
            (*iov)++;
            (*niov)--;
        }
        if (*niov > 0) {
            (*iov)->iov_base = (char *)(*iov)->iov_base + left;
            (*iov)->iov_len -= left;
        }
    }
    return 0;
}

int sock_writev_full(int fd, struct iovec *iov, int niov, double timeout, mural_error *e)
{
    double end = clock_now() + timeout;
    for (;;) {
        int rc = sock_writev_some(fd, &iov, &niov, e);
        if (rc != MURAL_EAGAIN) return rc;
        double left = timeout < 0 ? -1 : end - clock_now();
        if (timeout >= 0 && left <= 0) return err_set(e, MURAL_ETIMEDOUT, "write timed out");
        if ((rc = sock_wait(fd, POLLOUT, left, e)) != 0) return rc;
    }
}

int sock_write_full(int fd, const void *p, size_t n, double timeout, mural_error *e)
{
    struct iovec v = { (void *)(uintptr_t)p, n };
    return sock_writev_full(fd, &v, 1, timeout, e);
}
