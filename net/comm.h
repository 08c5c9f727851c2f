/* The communicator: how render/ strategies (compositors, balancers) reach their peers.
 *
 * A communicator is a vtable plus a rank and a size, the way IceT hides MPI behind its own
 * struct: strategies call only the comm_* functions below, so they run unchanged over the
 * in-process implementation (net/comm_local.h: P pthreads, used by tests and single-process
 * runs) and over TCP between tasks (net/ task layer, written separately).
 *
 * Semantics every implementation must give (strategies rely on them):
 *  - Messages are byte strings with an int tag >= 0.  Between one sender and one receiver
 *    messages with the same tag arrive in the order sent (per-pair FIFO).
 *  - send is *eager*: it copies or queues the bytes and returns without waiting for the
 *    matching recv, so two ranks may both send to each other before either receives
 *    (binary swap does exactly that).  An implementation over sockets must therefore queue
 *    outgoing data or keep making progress on it while blocked in recv.
 *  - recv blocks until a message with the given tag arrives from the given source (or from
 *    any source with COMM_ANY), the communicator's timeout passes (MURAL_ETIMEDOUT) or the
 *    source is known to be dead (MURAL_EPEER).  For COMM_ANY each peer's death is reported
 *    once (MURAL_EPEER with *from = the dead rank, when nothing matching is queued), like a
 *    PVM notify; later any-source receives go on with the living.  Messages already
 *    delivered before a peer died are still received.
 *  - Every call is made by the one thread that owns the communicator (rank).  Different
 *    ranks' communicators may be used from different threads at the same time.
 * Byte counts of everything sent are kept here, in the generic part, so every
 * implementation reports the same figures (for benchmarks against the theoretical minimum).
 */
#ifndef MURAL_NET_COMM_H
#define MURAL_NET_COMM_H

#include <stddef.h>
#include <stdint.h>

#define COMM_ANY      (-1)          /* recv: from any source */
#define COMM_MAX_MSG  (1u << 30)    /* larger messages are refused (MURAL_ERANGE) */
#define COMM_TAG_MAX  0x3fffffff

typedef struct comm comm;

/* What an implementation provides.  Called only through the comm_* wrappers, which have
 * already checked the arguments (dest/src in range and not self, tag in range, len within
 * COMM_MAX_MSG). */
typedef struct comm_ops {
    const char *name;
    /* Queue len bytes of buf for dest. 0, MURAL_EPEER (dest dead), MURAL_ENOMEM, ... */
    int  (*send)(comm *c, int dest, int tag, const void *buf, size_t len);
    /* Wait (at most timeout seconds, < 0 = forever) for a message; hand over an allocated
     * buffer (mem_alloc; NULL when len is 0) that the caller frees with mem_free. */
    int  (*recv)(comm *c, int src, int tag, double timeout, void **buf, size_t *len, int *from);
    void (*destroy)(comm *c);
    /* 1 if rank is believed alive, 0 if known dead.  May be NULL (always alive). */
    int  (*alive)(comm *c, int rank);
} comm_ops;

/* The generic part every implementation embeds first.  Fields are read through the
 * accessors below; implementations fill ops, rank, size and set timeout. */
struct comm {
    const comm_ops *ops;
    int      rank, size;
    double   timeout;           /* seconds a recv may wait; < 0 = forever */
    uint64_t bytes_sent, msgs_sent, bytes_recv, msgs_recv;
};

/* This rank, 0..size-1, and the number of ranks. */
int  comm_rank(const comm *c);
int  comm_size(const comm *c);

/* Sends len bytes (buf may be NULL when len is 0) to rank dest with tag.  Returns once the
 * bytes are queued (eager; the caller may reuse buf).  Errors: MURAL_EINVAL (dest out of
 * range or self, tag out of range), MURAL_ERANGE (len > COMM_MAX_MSG), MURAL_EPEER (dest
 * dead), MURAL_ENOMEM. */
int  comm_send(comm *c, int dest, int tag, const void *buf, size_t len);

/* Receives the next message with tag from src (or COMM_ANY) into a new buffer.
 * OUT: *buf (mem_alloc'd, caller mem_free's it; NULL for an empty message), *len, *from
 * (may be NULL; on MURAL_EPEER it names the dead rank).  On error *buf is NULL and *len 0.
 * Errors: MURAL_EINVAL, MURAL_ETIMEDOUT, MURAL_EPEER, MURAL_ENOMEM. */
int  comm_recv(comm *c, int src, int tag, void **buf, size_t *len, int *from);

/* Receives into a caller buffer of exactly len bytes: a message of any other length is
 * consumed and rejected with MURAL_EPROTO (buf untouched).  OUT: *from (may be NULL). */
int  comm_recv_exact(comm *c, int src, int tag, void *buf, size_t len, int *from);

/* 1 if rank is believed alive (always 1 when the implementation cannot tell), 0 if dead. */
int  comm_peer_alive(comm *c, int rank);

/* Sets the timeout of every later recv (seconds; < 0 waits forever). */
void comm_set_timeout(comm *c, double seconds);

/* Totals since the communicator was made (sent: payload bytes handed to comm_send). */
uint64_t comm_bytes_sent(const comm *c);
uint64_t comm_msgs_sent(const comm *c);

/* Frees the communicator (its implementation's destroy).  Accepts NULL. */
void comm_destroy(comm *c);

#endif
