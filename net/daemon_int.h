/* Internal to the daemon's files (daemon_sess.c, daemon_task.c): one session's state. */
#ifndef MURAL_NET_DAEMON_INT_H
#define MURAL_NET_DAEMON_INT_H

#include <sys/types.h>

#include "net/daemon.h"
#include "net/ev.h"
#include "net/frame.h"
#include "net/seal.h"
#include "net/wire.h"

#define DTASK_KEEP_MAX  4                  /* descriptors a task inherits besides 0, 1, 2 */
#define DSESS_OUT_HIGH  ((size_t)4 << 20)  /* stop reading task pipes above this backlog */

typedef struct dtask {
    uint32_t tid;
    pid_t pid;
    int fd[2];                      /* stdout, stderr pipe read ends; -1 once closed */
    char line[2][DAEMON_LINE];      /* partial line per stream */
    size_t nline[2];
    int reaped;
} dtask;

typedef struct dsess {
    const daemon_cfg *cfg;
    int fd;                         /* the launcher's connection */
    ev_loop *ev;
    uint8_t hdr[FRAME_HDR];         /* incoming frame being assembled */
    size_t nhdr;
    frame_hdr h;
    uint8_t *pay;
    size_t npay;
    uint8_t mac[SEAL_MAC];          /* the incoming frame's MAC trailer */
    size_t nmac;
    seal sl;                        /* every frame after the handshake is sealed (net/seal.h) */
    wire_buf out;                   /* frames waiting to go to the launcher */
    size_t out_off;
    dtask *tasks;
    int ntasks, cap, live, spawned;
    uint8_t root[SEAL_KEY];         /* the session root while a SPAWN is served (child_keep) */
    pid_t anchor;                   /* leader of the tasks' process group, 0 if none */
    int anchor_fd;                  /* its pipe: EOF tells it the handler is gone */
    int paused;                     /* pipes not polled (output backlog) */
    int ending;                     /* 0 running, else the reason code */
} dsess;

/* daemon_session, with ctl (-1 for none) the handler's end of a socket to the accept loop:
 * after the handshake the handler asks there for a session slot, and closes it when the
 * session is over (daemon.c). */
int  dsess_run(const daemon_cfg *cfg, int fd, int ctl);
/* Sends REFUSE "too many sessions" (plain: before a session exists) and closes fd. */
void daemon_refuse_busy(int fd);
/* Queues one frame for the launcher. */
int  dsess_queue(dsess *s, int type, int32_t tag, uint32_t src, const void *p, size_t n);
/* Handles a SPAWN request payload; queues the SPAWNED reply. */
void dtask_spawn(dsess *s, int32_t tag, const uint8_t *p, size_t n);
/* Handles a KILL payload. */
void dtask_kill(dsess *s, const uint8_t *p, size_t n);
/* Reaps exited tasks, forwarding their last output and an EXIT for each. */
void dtask_reap(dsess *s, int block);
/* Registers the pipes of live tasks with the loop (or removes them when paused). */
void dtask_watch(dsess *s, int on);
/* Kills the session's process group, reaps all tasks and the group's anchor, closes pipes. */
void dtask_kill_all(dsess *s);
/* In a forked child: closes every descriptor from lowfd up (inherited ones included). */
void dtask_close_from(int lowfd);

/* The daemon's own pid, recorded in a session handler right after fork (HALT signals it). */
extern pid_t daemon_parent_pid;

#endif
