/* A session's node side (doc/session.md): the action-table loop of a task that stays up
 * between renders and keeps its data (PVR's node loop: receive an action, run its handler).
 *
 * Every command the session's master (the launcher, render/session/master.h) sends a node
 * is a task-library message whose tag is an action id (net/task.h vm_action_set); the node
 * registers one handler per action and runs vm_dispatch_loop until SESS_A_QUIT.  Messages
 * with an action tag from anyone but the launcher are ignored.
 *
 *   SESS_A_RENDER  i32 epoch, i32 n, i32 tids[n]: join a run as rank (index of this task in
 *                  tids) over a communicator of that epoch (net/comm_vm.h), run the run
 *                  layer's worker keeping its data in the node's cache (render/run/cache.h),
 *                  then answer SESS_ACK_TAG on that communicator to rank 0 with the node's
 *                  figures (below) and the worker's result.
 *   SESS_A_STATS   answer SESS_REPLY_TAG to the launcher with the figures.
 *   SESS_A_DROP    forget the kept data (the next render loads anew); answer as STATS.
 *   SESS_A_QUIT    leave the loop.
 *
 * Figures (sess_figures on the wire): i32 code (0 or the worker's error), str message,
 * u64 bytes read from data files by this process so far (core/fileio.h), u64 bytes of scene
 * data held, i32 loads, i32 reuses, i32 re-prepares, i32 process id. */
#ifndef MURAL_RENDER_SESSION_NODE_H
#define MURAL_RENDER_SESSION_NODE_H

#include <stdint.h>

#include "core/err.h"
#include "net/task.h"
#include "net/wire.h"

enum { SESS_A_RENDER = 200, SESS_A_STATS = 201, SESS_A_DROP = 202, SESS_A_QUIT = 203 };
#define SESS_REPLY_TAG 210           /* node -> launcher, outside a render */
#define SESS_ACK_TAG   1000000       /* node -> rank 0 on a render's communicator */

typedef struct sess_figures {
    int32_t  code;
    char     msg[256];
    uint64_t bytes_read, data_bytes;
    int32_t  loads, reuses, reprepares, pid;
} sess_figures;

void sess_put_figures(wire_buf *b, const sess_figures *f);
/* MURAL_EPROTO on a short or bad payload. */
int  sess_get_figures(wire_reader *r, sess_figures *f);

/* The node's loop on session ses (joined as a task): registers the handlers and dispatches
 * until SESS_A_QUIT (0) or the launcher is gone (MURAL_EPEER).  e gets the reason. */
int  sess_node_main(vm *ses, mural_error *e);

#endif
