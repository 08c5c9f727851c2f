/* Chrome trace-event JSON (the format Perfetto and chrome://tracing open): the launcher's
 * timeline of a run (--trace; doc/tracing.md).  Events are complete events ("ph": "X"), one
 * track ("tid") per task: 0 the master, 1 the collector, 2.. nodes, 1000 + k writer thread k;
 * times in microseconds since the launcher started.  Adding is thread-safe. */
#ifndef MURAL_TOOLS_LIB_TRACE_H
#define MURAL_TOOLS_LIB_TRACE_H

#include "core/err.h"

typedef struct mural_trace mural_trace;

/* Creates path now (so a bad path fails before the run).  t0: clock_now() of time 0.
 * NULL on error, with e set. */
mural_trace *mural_trace_open(const char *path, double t0, mural_error *e);
/* Stage [t0, t1] (clock_now() seconds) of task track `tid` for frame (-1: none).  stage must
 * be a static string.  NULL t: nothing. */
void mural_trace_add(mural_trace *t, int tid, int frame, const char *stage, double t0, double t1);
/* Writes the file and frees t.  Errors: MURAL_EIO. */
int  mural_trace_close(mural_trace *t, mural_error *e);

#endif
