/* The master's record of where a run's time goes (render/run/): the clock offset of every
 * rank (each worker stamps its messages with its clock_now(); the least of receive time
 * minus send time over all its messages is the best estimate of its clock against the
 * master's, off by at most the quickest one-way delay), and, when a tracer is given, the
 * stage intervals of every task for run_tracer (Chrome trace events at the launcher). */
#ifndef MURAL_RENDER_RUN_TRACE_H
#define MURAL_RENDER_RUN_TRACE_H

#include <stddef.h>

#include "render/run/run.h"

typedef struct rtrace_ev { int rank, frame; const char *stage; double t0, t1; } rtrace_ev;

typedef struct run_trace {
    int        nranks;
    int        keep;          /* 1: store events (a tracer was given) */
    double    *off;           /* per rank: master clock minus the rank's, +inf unknown */
    rtrace_ev *ev;
    size_t     n, cap;
} run_trace;

/* Errors: MURAL_ENOMEM.  The store is finalisable either way. */
int    rtrace_init(run_trace *t, int nranks, int keep);
void   rtrace_fini(run_trace *t);
/* A message from rank stamped `sent` (its clock) arrived at `recvd` (the master's). */
void   rtrace_clock(run_trace *t, int rank, double sent, double recvd);
/* rank's time `at` on the master's clock (the best offset so far; unchanged if none). */
double rtrace_to_master(const run_trace *t, int rank, double at);
/* Records stage [t0, t1] of rank (its own clock) for frame (-1: none).  Stages with t1 < t0
 * or t0 == 0 (not measured) are skipped; a full store drops events silently. */
void   rtrace_add(run_trace *t, int rank, int frame, const char *stage, double t0, double t1);
/* Hands every event, on the master's clock with the final offsets, to h->event. */
void   rtrace_emit(const run_trace *t, const run_hooks *h);

#endif
