/* Internal state of the task library (net/task*.c): the session handle and the one small
 * interface between its files.
 *
 * Layers (each file calls only the ones below it; the transport reaches up only through
 * the hooks the launcher installs):
 *   task_msg.c, task_group.c   public calls of every task (attach, send/recv, groups, actions)
 *   task_launch.c              the launcher and its daemons; vm_spawn/vm_kill/vm_notify
 *   task_srv.c                 the launcher's services to tasks (names, deaths, groups)
 *   task_conn.c                the transport: connections, the event loop, frames, replies
 *   task_hs.c, task_queue.c    under it: a peer handshake's proofs; the receive queue
 *
 * Invariants:
 * - conns[] holds every open socket: daemon sessions (launcher only) and peer connections.
 *   A peer connection is attributed to a tid once its PAUTH is verified (acceptor) or from
 *   the start (connector); frames on it must then carry that src.
 * - peers[] has one entry per tid this process knows of.  send_conn, once chosen, is never
 *   changed while open: that is what keeps per-pair FIFO order.  A peer is dead when its DEAD
 *   has arrived (announced) and no connection from it is still open (nopen == 0), so data it
 *   sent before dying is read first.
 * - Each outgoing frame is an outitem on its connection's queue; items referencing caller
 *   memory (owned == NULL) are only queued by a send that waits until they are written. */
#ifndef MURAL_NET_TASK_INT_H
#define MURAL_NET_TASK_INT_H

#include <sys/uio.h>

#include "net/auth.h"
#include "net/frame.h"
#include "net/hostfile.h"
#include "net/seal.h"
#include "net/task.h"

enum { CK_PEER = 1, CK_DAEMON = 2 };
/* Connection states.  Connector: WAIT_CHAL (PCHAL expected) -> WAIT_ACK (PAUTH sent, PACK
 * expected) -> READY.  Acceptor: WAIT_AUTH (PCHAL sent, PAUTH expected) -> READY (PACK sent).
 * Daemon connections start READY.  Only handshake frames are written before READY; every
 * frame after it is sealed (net/seal.h) in both directions. */
enum { CS_WAIT_CHAL = 1, CS_WAIT_AUTH = 2, CS_READY = 3, CS_WAIT_ACK = 4 };

typedef struct outitem {
    struct outitem *next;
    uint8_t hdr[FRAME_HDR];
    struct iovec iov[4], *cur;    /* header, payload (up to two pieces), MAC */
    int ncur;
    int hs;                       /* a handshake frame: not sealed, may go before READY */
    int needmac;                  /* sealed, MAC not computed yet (done when writing starts) */
    const void *pl[2];            /* the payload pieces the MAC covers */
    size_t npl[2];
    uint8_t mac[SEAL_MAC];
    uint8_t *owned;               /* payload copy to free, or NULL */
    int autofree;                 /* copied frame: freed once written (nobody waits) */
    int done;                     /* 1 written, <0 failed */
} outitem;

typedef struct vconn {
    int fd, kind, state, closed;
    int paused;                   /* not read while the receive queue is full */
    double since;                 /* clock_now() when accepted (drop if never authenticated) */
    long long closed_pass;        /* v->pass when it closed: the slot is reused only in a
                                   * later pass, once every waiter has seen it closed */
    char from[48];                /* accepted: the peer's ip:port */
    uint32_t peer;                /* tid (CK_PEER) or host index (CK_DAEMON) */
    uint8_t na[AUTH_PEER_NONCE];  /* the acceptor's nonce (PCHAL) */
    uint8_t nc[AUTH_PEER_NONCE];  /* the connector's nonce (PAUTH) */
    seal sl;                      /* keyed once READY */
    uint8_t hdr[FRAME_HDR];
    size_t nhdr, npay, paycap;
    uint8_t mac[SEAL_MAC];        /* the incoming frame's MAC trailer */
    size_t nmac;
    frame_hdr h;
    uint8_t *pay;
    outitem *qhead, *qtail;
} vconn;

typedef struct vpeer {
    uint32_t tid;
    int send_conn;                /* index in conns or -1 */
    int nopen;                    /* open connections attributed to it */
    int announced, kind, code;    /* death */
    int registered;               /* launcher: its PAUTH arrived (ip/port valid) */
    char ip[64];
    int port;
    int host;                     /* launcher: host index it was spawned on */
} vpeer;

typedef struct vreply {
    struct vreply *next;
    int ci;                       /* the connection the reply must come on (-1: local) */
    int32_t id;
    int type, got;
    uint8_t *data;
    size_t len;
} vreply;

/* Calls from the transport (task_conn.c) up into the launcher's services (task_srv.c), set
 * by vms_init: the transport never names the layer above it.  All NULL in a task. */
typedef struct vm_hooks {
    void (*frame)(vm *v, int ci, const frame_hdr *h, const uint8_t *p);  /* a frame it does not handle */
    void (*registered)(vm *v, uint32_t tid);                             /* tid's PAUTH verified */
    void (*host_lost)(vm *v, int host);                                  /* a daemon connection closed */
    void (*idle)(vm *v);                                                 /* after each loop pass */
    void (*fini)(vm *v);                  /* vmc_destroy, before the connections are flushed */
} vm_hooks;

#define VM_BUF_CACHE 4
#define VM_BUF_CACHE_MIN ((size_t)64 << 10)   /* smaller receive buffers are not recycled */

/* The session.  Each group of fields is owned (written) by one file; the others read them
 * only through the functions declared below. */
struct vm {
    /* identity, set once by vm_launch (task_launch.c) or vm_attach (task_msg.c) */
    int launcher;
    uint32_t tid, parent;
    uint8_t key[SEAL_KEY];        /* the session's peer key (tasks' common key) */
    uint8_t own[SEAL_KEY];        /* a task: its own key, shared with the launcher only */
    uint8_t root[SEAL_KEY];       /* the launcher: the session root (auth_session_root) */
    uint8_t nonce[AUTH_SESSION_NONCE];   /* the launcher: the session nonce */
    int nhosts;
    vm_host *hosts;               /* nhosts entries (names NULL in a task) */
    mural_error err;              /* detail of the latest failure (vm_set_err) */
    /* task_conn.c: connections, peers, the receive queue, pending replies */
    int lfd;                      /* our listener */
    char myip[64];
    int myport;
    vconn *conns;
    int nconn, cconn;
    vpeer *peers;
    int npeer, cpeer;
    vm_msg *qhead, *qtail;        /* received messages, arrival order */
    size_t qbytes, qlimit;        /* their payload bytes; the bound (vm_set_recv_limit) */
    int rpaused;                  /* peer connections are paused (qbytes >= qlimit) */
    vreply *replies;
    int32_t next_id;
    int launcher_conn;            /* tasks: conn index of the launcher, -1 if lost */
    struct { uint8_t *p; size_t cap; } bcache[VM_BUF_CACHE];   /* recycled big buffers */
    vm_hooks hooks;
    struct ev_loop *loop;         /* every wait runs one pass of it (vmc_pump) */
    int *fdci;                    /* fd -> conn index (-1 none), nfdci entries */
    int nfdci;
    long long auth_timer;         /* ev timer dropping unauthenticated peers, or -1 */
    long long pass;               /* vmc_pump calls so far */
    int max_preauth, preauth_per_addr;   /* 0: VM_MAX_PREAUTH, VM_PREAUTH_PER_ADDR */
    int draining;                 /* connections close_all still waits to see closed */
    /* task_msg.c */
    wire_buf sbuf;                /* the send buffer */
    /* task_group.c */
    struct { vm_action_fn *fn; void *ud; } actions[VM_MAX_ACTIONS];
    int nactions;                 /* handlers set */
    /* task_launch.c (launcher only) */
    struct vlaunch *lch;
    /* task_srv.c (launcher only) */
    struct vsrv *srv;
};

typedef struct vlaunch vlaunch;

/* Makes room for one more element in arr (n used, *cap allocated, elements of size sz),
 * doubling from 16: 1, or 0 when out of memory (arr unchanged). */
int     vm_grow(void **arr, int n, int *cap, size_t sz);
#define GROW(arr, n, cap) vm_grow((void **)&(arr), (n), &(cap), sizeof *(arr))

/* A predicate over queued messages. */
typedef int vm_match_fn(const vm_msg *m, const void *arg);

/* task_conn.c: the transport.  A handle with no connections (NULL when out of memory). */
vm     *vmc_create(void);
/* Runs hooks.fini, flushes queued frames (up to flush_timeout s), closes all, frees v. */
void    vmc_destroy(vm *v, double flush_timeout);
/* Opens the listener for peer connections on ip (any port; v->myport gets it). */
int     vmc_listen(vm *v, const char *ip, int backlog);
int     vmc_add(vm *v, int fd, int kind, int state, uint32_t peer);
int     vmc_queue(vm *v, int c, int type, int32_t tag, uint32_t src, uint32_t dst, const void *p,
                  size_t n, const void *extra, size_t extra_len, int copy, outitem **out);
int     vmc_pump(vm *v, double timeout);
int     vmc_wait_item(vm *v, int c, outitem *it);
vpeer  *vm_peer(vm *v, uint32_t tid, int create);
int     vm_peer_dead(vm *v, uint32_t tid);
/* The first queued message match accepts (unlinked if remove), or NULL. */
vm_msg *vmc_take(vm *v, vm_match_fn *match, const void *arg, int remove);
void    vm_enqueue_msg(vm *v, uint32_t src, int32_t tag, uint8_t *data, size_t len, size_t cap);
int     vm_request(vm *v, int c, int type, const void *p, size_t n, int reply_type, double timeout,
                   vreply **out);
int32_t vm_new_id(vm *v);
vreply *vm_reply_new(vm *v, int ci);
int     vm_reply_wait(vm *v, vreply *r, int ci, int reply_type, double timeout);
void    vm_reply_free(vreply *r);
void    vm_store_reply(vm *v, int ci, int32_t id, int type, uint8_t *data, size_t len);
int     vm_set_err(vm *v, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* task_queue.c: the receive queue (raw: the transport's vm_enqueue_msg and vmc_take add the
 * bound's pausing) and the receive buffer cache. */
uint8_t *vm_buf_get(vm *v, size_t len, size_t *cap);
void    vm_buf_put(vm *v, uint8_t *p, size_t cap);
void    vm_buf_drop_all(vm *v);
void    vmq_push(vm *v, uint32_t src, int32_t tag, uint8_t *data, size_t len, size_t cap);
vm_msg *vmq_take(vm *v, vm_match_fn *match, const void *arg, int remove);
int     vmq_full(const vm *v);
void    vmq_free_all(vm *v);                  /* and the buffer cache */

/* task_hs.c: a peer handshake's proofs.  The acceptor's check of PAUTH p (fills c->nc, ip,
 * port and the PACK proof, keys c's seal): 0, MURAL_EPROTO, MURAL_EAUTH.  The connector's
 * PAUTH for the challenge na, into b.  The connector's check of PACK p (keys c's seal). */
int     vmh_check_pauth(const vm *v, vconn *c, const frame_hdr *h, const uint8_t *p, char ip[64],
                        uint32_t *port, uint8_t pack[32]);
int     vmh_make_pauth(vm *v, vconn *c, const uint8_t na[AUTH_PEER_NONCE], wire_buf *b);
int     vmh_check_pack(vm *v, vconn *c, const frame_hdr *h, const uint8_t *p);

/* task_msg.c: waits up to timeout s (< 0 forever) for a message match accepts; src (or VM_ANY)
 * is the sender whose death ends the wait with MURAL_EPEER.  MURAL_EAGAIN for timeout 0. */
int     vm_wait_msg(vm *v, vm_match_fn *match, const void *arg, int src, double timeout,
                    vm_msg **out);

/* task_srv.c: the launcher's services (state in v->srv). */
int     vms_init(vm *v);
void    vms_free(vm *v);
/* A control frame from a task: MURAL_ENOENT if it is not a service request. */
int     vms_frame(vm *v, int ci, const frame_hdr *h, const uint8_t *p);
void    vms_death(vm *v, uint32_t tid, int kind, int code);
void    vms_host_lost(vm *v, int host);
void    vms_registered(vm *v, uint32_t tid);
int     vms_group_local(vm *v, int op, const char *name, int count, int32_t id);
int     vms_notify_local(vm *v, uint32_t watcher, int what, int tag, const int *list, int n);

#endif
