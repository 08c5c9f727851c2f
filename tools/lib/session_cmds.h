/* The commands of `mural session` (doc/session.md) on one session's state: each command line
 * gives exactly one reply line, "ok ..." or "error: ...".  Used by tools/lib/cmd_session.c for
 * the lines of a script, of standard input and of the control socket. */
#ifndef MURAL_TOOLS_LIB_SESSION_CMDS_H
#define MURAL_TOOLS_LIB_SESSION_CMDS_H

#include <signal.h>
#include <stddef.h>

#include "net/task.h"

typedef struct msess msess;

/* A session on ses (owned: freed by msess_destroy), spawning nodes (0: the live slots). */
int  msess_create(vm *ses, long nodes, int verbose, msess **out);
void msess_destroy(msess *s);
/* Runs one command line; the reply (no newline) into reply.  1 after `quit`, else 0. */
int  msess_exec(msess *s, const char *line, char *reply, size_t cap);
/* While a render runs: called between frames; non-zero stops the render (the session was
 * closed).  The callback may answer control-socket clients. */
void msess_set_poll(msess *s, int (*poll)(void *ud), void *ud);

/* For the view page (tools/lib/session_view.c).  The state as one JSON object: frames
 * delivered so far ("seq"), whether a render runs ("busy"), the current camera (eye, center,
 * up, fov), volume 0's transfer-function points ("tf": [[value, r, g, b, a], ...]), nodes.
 * 0, or MURAL_ERANGE when cap is too small. */
int  msess_state_json(msess *s, char *out, size_t cap);
/* The last frame delivered as PNG (new buffer, mem_free it).  MURAL_ENOENT before the first. */
int  msess_last_png(msess *s, unsigned char **png, size_t *len);
/* The stats lines of the last frames (at most 64) as a JSON array (new buffer, mem_free). */
int  msess_stats_json(msess *s, char **out);

#endif
