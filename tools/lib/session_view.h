/* `mural session --view PORT` (doc/session.md): a web page on 127.0.0.1:PORT behind a random
 * token, one self-contained HTML page showing the session's frames as they arrive, a chart of
 * frame time and per-node load per frame, mouse orbit and zoom, and a transfer-function
 * editor; every interaction is a session command (POST /cmd), so the page is one more client
 * of the same language.  Requests are parsed by net/http.h, bounded in size and in time. */
#ifndef MURAL_TOOLS_LIB_SESSION_VIEW_H
#define MURAL_TOOLS_LIB_SESSION_VIEW_H

#include <stddef.h>

#include "tools/lib/session_cmds.h"

typedef struct sview sview;

/* Listens on 127.0.0.1:port (0: any free port) with a new random token.  OUT: *out, the
 * page's address with the token in url.  -1 with the reason printed. */
int  sview_open(int port, msess *s, sview **out, char *url, size_t cap);
int  sview_fd(const sview *v);
/* Serves one connection that is waiting (accept, read at most HTTP_MAX bytes within 3 s,
 * answer, close).  busy: a render runs: commands are refused (409).  Returns 1 after a
 * `quit` command, else 0. */
int  sview_serve(sview *v, int busy);
void sview_close(sview *v);

#endif
