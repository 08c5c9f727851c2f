/* TCP helpers in the style of redis's anet: listen, connect with a timeout, socket options,
 * and "fully" reads/writes that wait with poll(2) so they work on blocking and nonblocking
 * descriptors alike.  Writes use sendmsg with MSG_NOSIGNAL: a closed peer gives MURAL_ECLOSED
 * instead of SIGPIPE.  Timeouts are seconds; a negative timeout waits forever.  Detail of a
 * failure goes into e (may be NULL).  Any thread may call these on its own descriptors. */
#ifndef MURAL_NET_SOCK_H
#define MURAL_NET_SOCK_H

#include <stddef.h>
#include <sys/uio.h>

#include "core/err.h"

/* Listens on addr:port (addr NULL or "" = all interfaces, port 0 = ephemeral) with
 * SO_REUSEADDR, close-on-exec.  *fd gets the socket.  MURAL_ESYS/EINVAL on failure. */
int sock_listen(const char *addr, int port, int backlog, int *fd, mural_error *e);
/* Connects to host:port within timeout seconds; *fd is a blocking, close-on-exec socket with
 * TCP_NODELAY.  MURAL_ETIMEDOUT, MURAL_ECLOSED (refused) or MURAL_ESYS. */
int sock_connect(const char *host, int port, double timeout, int *fd, mural_error *e);
/* Accepts one connection: *fd close-on-exec with TCP_NODELAY; peer (if not NULL) gets
 * "ip:port".  MURAL_EAGAIN when none is pending on a nonblocking listener. */
int sock_accept(int lfd, int *fd, char *peer, size_t peerlen, mural_error *e);
/* The local address ("ip") and port of a socket. */
int sock_local(int fd, char *ip, size_t iplen, int *port, mural_error *e);

int sock_set_nonblock(int fd, int on);   /* 0 or MURAL_ESYS */
int sock_set_nodelay(int fd);            /* 0 or MURAL_ESYS */
int sock_set_cloexec(int fd);            /* 0 or MURAL_ESYS */

/* Waits until fd is readable (events POLLIN) or writable (POLLOUT) for timeout seconds:
 * 0 when ready, MURAL_ETIMEDOUT, MURAL_ESYS. */
int sock_wait(int fd, int events, double timeout, mural_error *e);
/* Reads exactly n bytes: 0, MURAL_ECLOSED (EOF first), MURAL_ETIMEDOUT (overall), MURAL_EIO. */
int sock_read_full(int fd, void *p, size_t n, double timeout, mural_error *e);
/* Writes exactly n bytes: 0, MURAL_ECLOSED, MURAL_ETIMEDOUT, MURAL_EIO. */
int sock_write_full(int fd, const void *p, size_t n, double timeout, mural_error *e);
/* One nonblocking scatter/gather write: sends what the kernel takes and advances iov and niov
 * past it (iov entries are modified).  0 when everything went, MURAL_EAGAIN when some is left,
 * MURAL_ECLOSED or MURAL_EIO. */
int sock_writev_some(int fd, struct iovec **iov, int *niov, mural_error *e);
/* Writes all of iov (modified) waiting as needed: like sock_write_full. */
int sock_writev_full(int fd, struct iovec *iov, int niov, double timeout, mural_error *e);

#endif
