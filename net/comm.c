/* The generic half of the communicator: argument checks and byte counts shared by every
 * implementation, so strategies see the same contract over threads or sockets. */
#include "net/comm.h"

#include "core/err.h"
#include "core/mem.h"

#include <string.h>

int comm_rank(const comm *c) { return c->rank; }
int comm_size(const comm *c) { return c->size; }
void comm_set_timeout(comm *c, double seconds) { c->timeout = seconds; }
uint64_t comm_bytes_sent(const comm *c) { return c->bytes_sent; }
uint64_t comm_msgs_sent(const comm *c) { return c->msgs_sent; }

int comm_send(comm *c, int dest, int tag, const void *buf, size_t len)
{
    if (!c || dest < 0 || dest >= c->size || dest == c->rank || tag < 0 || tag > COMM_TAG_MAX)
        return MURAL_EINVAL;
    if (len > COMM_MAX_MSG) return MURAL_ERANGE;
    if (len && !buf) return MURAL_EINVAL;
    int rc = c->ops->send(c, dest, tag, buf, len);
    if (rc == 0) {
        c->bytes_sent += len;
        c->msgs_sent++;
    }
    return rc;
}

int comm_recv(comm *c, int src, int tag, void **buf, size_t *len, int *from)
{
    *buf = NULL;
    *len = 0;
    if (!c || src < COMM_ANY || src >= c->size || src == c->rank || tag < 0 ||
        tag > COMM_TAG_MAX)
        return MURAL_EINVAL;
    int who = -1;
    int rc = c->ops->recv(c, src, tag, c->timeout, buf, len, &who);
    if (rc) {
        *buf = NULL;
        *len = 0;
        if (rc == MURAL_EPEER && from) *from = who;
        return rc;
    }
    c->bytes_recv += *len;
    c->msgs_recv++;
    if (from) *from = who;
    return 0;
}

int comm_recv_exact(comm *c, int src, int tag, void *buf, size_t len, int *from)
{
    void *m;
    size_t n;
    int rc = comm_recv(c, src, tag, &m, &n, from);
    if (rc) return rc;
    if (n != len) rc = MURAL_EPROTO;
    else if (n) memcpy(buf, m, n);
    mem_free(m);
    return rc;
}

int comm_peer_alive(comm *c, int rank)
{
    if (!c || rank < 0 || rank >= c->size) return 0;
    if (rank == c->rank || !c->ops->alive) return 1;
    return c->ops->alive(c, rank) != 0;
}

void comm_destroy(comm *c)
{
    if (c && c->ops && c->ops->destroy) c->ops->destroy(c);
}
