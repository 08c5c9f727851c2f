/* Internal state of the task library (net/task*.c).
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

#include "net/frame.h"
#include "net/hostfile.h"
#include "net/task.h"

enum { CK_PEER = 1, CK_DAEMON = 2 };
enum { CS_WAIT_CHAL = 1, CS_WAIT_AUTH = 2, CS_READY = 3 };

typedef struct outitem {
    struct outitem *next;
    uint8_t hdr[FRAME_HDR];
    struct iovec iov[3], *cur;
    int ncur;
    uint8_t *owned;               /* payload copy to free, or NULL */
    int autofree;                 /* copied frame: freed once written (nobody waits) */
    int done;                     /* 1 written, <0 failed */
} outitem;

typedef struct vconn {
    int fd, kind, state, closed;
    double since;                 /* clock_now() when accepted (drop if never authenticated) */
    uint32_t peer;                /* tid (CK_PEER) or host index (CK_DAEMON) */
    uint8_t nonce[16];            /* acceptor: the challenge sent */
    uint8_t hdr[FRAME_HDR];
    size_t nhdr, npay, paycap;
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
    int32_t id;
    int type, got;
    uint8_t *data;
    size_t len;
} vreply;

typedef struct vm_state {
    int up, launcher;
    uint32_t tid, parent;
    uint8_t key[64];
    size_t klen;
    int lfd;                      /* our listener */
    char myip[64];
    int myport;
    vconn *conns;
    int nconn, cconn;
    vpeer *peers;
    int npeer, cpeer;
    vm_msg *qhead, *qtail;        /* received messages, arrival order */
    vreply *replies;
    int32_t next_id;
    wire_buf sbuf;
    int launcher_conn;            /* tasks: conn index of the launcher, -1 if lost */
    int nhosts;
    /* launcher only */
    hostfile hf;
    vm_host *hosts;
    int *daemon_conn;             /* per host: conn index or -1 */
    int *next_local;              /* per host: next local task number */
    char (*seen_ip)[64];          /* per host: our address as that daemon sees it */
    vm_output_fn *out_fn;
    void *out_ud;
    struct vsrv *srv;             /* name/group/notify server state (task_srv.c) */
    mural_error err;
} vm_state;

extern vm_state vm_g;

/* task_conn.c */
int     vmc_add(int fd, int kind, int state, uint32_t peer);
int     vmc_queue(int c, int type, int32_t tag, uint32_t src, uint32_t dst, const void *p,
                  size_t n, const void *extra, size_t extra_len, int copy, outitem **out);
int     vmc_pump(double timeout);
int     vmc_wait_item(int c, outitem *it);
vpeer  *vm_peer(uint32_t tid, int create);
int     vm_peer_dead(uint32_t tid);
void    vm_enqueue_msg(uint32_t src, int32_t tag, uint8_t *data, size_t len, size_t cap);
uint8_t *vm_buf_get(size_t len, size_t *cap);
void    vm_buf_put(uint8_t *p, size_t cap);
void    vm_buf_drop_all(void);
void    vm_close_all(double flush_timeout);
int     vm_request(int c, int type, const void *p, size_t n, int reply_type, double timeout,
                   vreply **out);
int32_t vm_new_id(void);
vreply *vm_reply_new(void);
int     vm_reply_wait(vreply *r, int ci, int reply_type, double timeout);
void    vm_reply_free(vreply *r);
void    vm_store_reply(int32_t id, int type, uint8_t *data, size_t len);
int     vm_set_err(int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* task_srv.c (launcher side) */
int     vms_init(void);
void    vms_free(void);
int    *vms_placed(void);
void    vms_frame(int c, const frame_hdr *h, const uint8_t *p);
void    vms_death(uint32_t tid, int kind, int code);
void    vms_host_lost(int host);
void    vms_registered(uint32_t tid);
int     vms_group_local(int op, const char *name, int count, int32_t id);
int     vms_spawn_for(uint32_t parent, const char *program, char *const argv[], int host,
                      int n, int *tids);
void    vms_idle(void);
int     vms_notify_local(uint32_t watcher, int what, int tag, const int *list, int n);

#endif
