/* The task library: a PVM 3-like virtual machine over raw TCP (doc/protocol.md, doc/vm.md).
 *
 * A session is one launcher and the tasks it spawns.  The launcher is a task too (tid
 * VM_LAUNCHER_TID): it holds authenticated connections to the murald of every host in the
 * hostfile, serves as name server, group server and notify registry, and receives the tasks'
 * forwarded output.  Tasks learn who they are from their daemon, connect to the launcher, and
 * reach each other directly over TCP (one connection per pair, so messages from one sender to
 * one receiver arrive in order).
 *
 * A session is a handle (vm *), created by vm_launch or vm_attach and ended by vm_exit; all
 * its state lives there.  The library is single-threaded: every call on one handle from one
 * thread.  Everything, including a blocked receive, runs one event loop (net/ev.h) that also
 * reads incoming messages and serves the launcher's duties, so sends never deadlock against
 * each other.  The launcher must keep calling into the library (any blocking call, or
 * vm_serve) while tasks need it.  Errors: every call returns 0 (or a count) or a negative
 * MURAL_* code; vm_error(v) is the detail text of the most recent failure on that handle
 * (meaningful right after a call failed; nothing is kept between handles or processes). */
#ifndef MURAL_NET_TASK_H
#define MURAL_NET_TASK_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "net/wire.h"

#define VM_ANY            (-1)        /* wildcard source or tag */
#define VM_LAUNCHER_TID   1           /* the launcher's task id */
#define VM_NOTIFY_EXIT    1           /* vm_notify: these tasks exiting */
#define VM_NOTIFY_HOST    2           /* vm_notify: these hosts (0-based indices) lost */
#define VM_DEATH_EXIT     0           /* kinds in a notification and in DEAD */
#define VM_DEATH_SIGNAL   1
#define VM_DEATH_NOSTART  2
#define VM_DEATH_HOST     3
#define VM_MAX_ACTIONS    256         /* action ids 0..255 */
#define VM_RECV_LIMIT     ((size_t)1 << 30)   /* default receive queue bound: 1 GiB */

typedef struct vm vm;                 /* a session (opaque) */

/* A received message.  Unpack with the wire_get_* functions on &m->rd. */
typedef struct vm_msg {
    int src;                  /* sender tid */
    int tag;                  /* message tag */
    size_t len;               /* payload bytes */
    wire_reader rd;           /* reader over the payload */
    uint8_t *data;            /* private: payload storage */
    size_t cap;               /* private: bytes allocated at data */
    struct vm_msg *next;      /* private */
} vm_msg;

typedef struct vm_host {
    const char *name;         /* as in the hostfile */
    int port, slots;
    int alive;                /* 1 while its daemon session is up */
    const char *why;          /* launcher: why its daemon was not reached at start ("" if it was) */
} vm_host;

/* Called (launcher only) for each line a task printed; stream 1 = stdout, 2 = stderr. */
typedef void vm_output_fn(int tid, int stream, const char *line, size_t len, void *ud);
/* An action handler: called by vm_dispatch for a message whose tag is the action id.  The
 * message is freed after it returns; a non-zero return ends vm_dispatch_loop with that value. */
typedef int vm_action_fn(vm *v, vm_msg *m, void *ud);

/* Starts a session as launcher: reads the hostfile and the secret file (owner-only), connects
 * to and authenticates with every daemon (within timeout seconds each).  OUT: *out, the
 * session (vm_exit).  Hosts whose daemon cannot be reached make it fail (MURAL_ECLOSED,
 * MURAL_EAUTH, ...); then *out is NULL and e (may be NULL) gets the detail. */
int  vm_launch(const char *hostfile_path, const char *secret_file, double timeout, vm **out,
               mural_error *e);
/* As vm_launch, but the session starts when at least min_up hosts answer (min_up <= 0 or
 * more than the hostfile has: all of them).  The others are marked down (vm_config: alive 0
 * and `why`); nothing is placed on them and notify treats them as lost.  Errors: as
 * vm_launch; fewer than min_up up gives the first down host's code and a message that
 * counts them. */
int  vm_launch_some(const char *hostfile_path, const char *secret_file, double timeout, int min_up,
                    vm **out, mural_error *e);
/* Joins the session as a task started by murald (MURAL_ENOENT if this process was not).
 * OUT: *out as vm_launch; e gets the detail of a failure. */
int  vm_attach(vm **out, mural_error *e);
/* Ends the session and frees v (NULL is fine): a launcher tells every daemon BYE (which kills
 * any task still running), a task closes its connections after flushing what it queued
 * (bounded).  Messages still held must be freed first. */
void vm_exit(vm *v);
/* Launcher only: asks every daemon of the session to stop (each kills its sessions and exits,
 * as on SIGTERM), then ends the session as vm_exit.  MURAL_EUNSUP in a task (v stays). */
int  vm_halt(vm *v);
/* Detail text of the most recent failure on v ("" if none; never NULL). */
const char *vm_error(const vm *v);

int  vm_mytid(const vm *v);           /* this task's tid */
int  vm_parent(const vm *v);          /* spawner's tid; 0 for the launcher */
/* The address this process accepts peer connections on (ip: cap bytes). */
int  vm_address(const vm *v, char *ip, size_t cap, int *port);
/* Hosts of the session: the launcher's hostfile; in a task an array of the same length whose
 * names are NULL and ports/slots 0 (tasks are not told the hostfile). */
int  vm_config(const vm *v, const vm_host **hosts, int *n);

/* Starts n copies of program (a name in the daemons' program directory) with argv
 * (NULL-terminated, without argv[0]; may be NULL), on host index `host` or, with host < 0,
 * spread over the hosts in proportion to their slots.  tids[i] gets each new tid or a negative
 * code.  Returns how many started (>= 0) or a negative code.  In a task the launcher spawns on
 * its behalf (the new tasks' parent is the caller); the launcher must be in the library. */
int  vm_spawn(vm *v, const char *program, char *const argv[], int host, int n, int *tids);
/* Sends sig (e.g. 9) to task tid through its daemon (from a task: via the launcher).  The
 * task's end is then reported like any other (notify, DEAD). */
int  vm_kill(vm *v, int tid, int sig);
/* Asks for a message with `tag` when any of the n tasks exits (VM_NOTIFY_EXIT) or hosts is
 * lost (VM_NOTIFY_HOST).  The message's src is the dead task (or 0 for a host) and it carries
 * int32 tid (or host), int32 kind (VM_DEATH_*), int32 code.  Already-dead targets notify now. */
int  vm_notify(vm *v, int what, int tag, const int *list, int n);
/* Launcher only: callback for forwarded output (NULL drops it). */
void vm_set_output(vm *v, vm_output_fn *fn, void *ud);

/* The send buffer: vm_initsend empties it and returns it for wire_put_*. */
wire_buf *vm_initsend(vm *v);
/* Sends the send buffer to tid with tag (tag >= 0).  Blocks until it is handed to the kernel
 * while still reading incoming data.  MURAL_EPEER if tid is dead or unknown. */
int  vm_send(vm *v, int tid, int tag);
/* As vm_send, with extra bytes appended to the payload straight from the caller's memory
 * (scatter/gather, no copy): for images and other large blocks. */
int  vm_sendv(vm *v, int tid, int tag, const void *extra, size_t extra_len);
/* Sends the send buffer to each of n tids (self skipped); returns the first error. */
int  vm_mcast(vm *v, const int *tids, int n, int tag);
/* Receives the first queued message matching src and tag (VM_ANY for either), waiting up to
 * timeout seconds (< 0: forever).  *out must be freed with vm_msg_free.  MURAL_ETIMEDOUT;
 * MURAL_EPEER when src is a dead task and nothing of it is queued, or (tasks) the launcher is
 * gone.  A notify about src's death is sent by the launcher and can arrive after the death is
 * known here: wait for notifies with src VM_ANY. */
int  vm_recv(vm *v, int src, int tag, double timeout, vm_msg **out);
/* Non-blocking receive: MURAL_EAGAIN when nothing matches now. */
int  vm_nrecv(vm *v, int src, int tag, vm_msg **out);
/* 1 if a matching message is queued (after reading what has arrived), else 0; never blocks. */
int  vm_probe(vm *v, int src, int tag);
void vm_msg_free(vm *v, vm_msg *m);
/* The receive queue's bound in payload bytes (0: VM_RECV_LIMIT).  While the queued messages
 * reach it, no more is read from other tasks (their sends wait: TCP back-pressure), and a
 * receive that finds nothing matching fails at once with MURAL_ELIMIT instead of waiting for
 * what can no longer arrive (a task waiting on the launcher, src VM_LAUNCHER_TID, still
 * waits).  The queue may pass the bound by one message per connection. */
int  vm_set_recv_limit(vm *v, size_t bytes);
/* Payload bytes of the messages queued now. */
size_t vm_queued(const vm *v);
/* Runs the poll loop for up to timeout seconds (launcher duties, reading ahead). */
int  vm_serve(vm *v, double timeout);

/* Groups (served by the launcher).  join returns the instance number (>= 0). */
int  vm_joingroup(vm *v, const char *group);
int  vm_lvgroup(vm *v, const char *group);
int  vm_gsize(vm *v, const char *group);
/* Returns when count members of group have called it; MURAL_EPEER if a member died. */
int  vm_barrier(vm *v, const char *group, int count);
/* Sends the send buffer to every member of group except the caller. */
int  vm_bcast(vm *v, const char *group, int tag);
/* Tids of the group's members into tids (cap entries); returns the member count. */
int  vm_gmembers(vm *v, const char *group, int *tids, int cap);

/* Action tables (PVR-style active messages): a handler per tag 0..VM_MAX_ACTIONS-1.
 * Messages whose tag has no handler are never taken by dispatch: they stay queued for
 * vm_recv.  fn NULL removes the handler.  MURAL_EINVAL for an action outside the range. */
int  vm_action_set(vm *v, int action, vm_action_fn *fn, void *ud);
/* Waits up to timeout seconds (< 0 forever; 0 = poll, MURAL_EAGAIN) for the first queued
 * message whose tag has a handler, runs the handler (which may send, receive, change the
 * table, dispatch again) and frees the message: returns the handler's value.  MURAL_ENOENT
 * at once when no handler is set; MURAL_ETIMEDOUT; MURAL_EPEER when the session ended. */
int  vm_dispatch(vm *v, double timeout);
/* Dispatches until a handler returns non-zero (returned: use positive values to stop, as
 * negative ones are indistinguishable from errors), a receive fails, or timeout seconds (< 0
 * forever) pass (MURAL_ETIMEDOUT). */
int  vm_dispatch_loop(vm *v, double timeout);

#endif
