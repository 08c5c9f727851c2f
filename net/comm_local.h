/* In-process communicator: P ranks as P threads of one process, one FIFO queue per
 * (sender, receiver) pair, all guarded by one mutex (P is small; simplicity beats
 * contention here).  Used by unit tests of every strategy and by single-process runs.
 *
 * A rank can be marked dead (comm_local_kill) to test failure handling: its queued
 * messages stay receivable, but a recv that would have to wait for it returns MURAL_EPEER,
 * sends to it return MURAL_EPEER, and the dead rank's own calls return MURAL_EPEER. */
#ifndef MURAL_NET_COMM_LOCAL_H
#define MURAL_NET_COMM_LOCAL_H

#include "net/comm.h"

typedef struct comm_local_world comm_local_world;

/* Creates a world of `size` ranks (1..COMM_LOCAL_MAX_RANKS), each recv timeout set to
 * `timeout` seconds (< 0: forever).  OUT: *out.  Errors: MURAL_EINVAL, MURAL_ENOMEM,
 * MURAL_ESYS (mutex/condvar). */
#define COMM_LOCAL_MAX_RANKS 1024
int  comm_local_create(int size, double timeout, comm_local_world **out);

/* Frees the world, its communicators and every undelivered message.  No thread may still
 * be using one of its communicators.  Accepts NULL. */
void comm_local_destroy(comm_local_world *w);

/* The communicator of `rank`, owned by the world (comm_destroy on it does nothing).
 * NULL if rank is out of range. */
comm *comm_local_get(comm_local_world *w, int rank);

/* Marks rank dead and wakes every waiting receiver.  Thread-safe. */
void comm_local_kill(comm_local_world *w, int rank);
/* 1 if rank was marked dead. Thread-safe. */
int  comm_local_is_dead(comm_local_world *w, int rank);

/* The body of one rank for comm_local_run. */
typedef int (*comm_local_fn)(comm *c, void *arg);

/* Runs fn(comm of rank r, args ? args[r] : NULL) on one new thread per rank and joins them
 * all.  A rank whose fn returns non-zero is marked dead at once, so peers waiting for it
 * fail with MURAL_EPEER instead of waiting for the timeout.  OUT: rcs[r] (may be NULL) gets
 * each rank's return value.  Returns 0, or MURAL_ESYS if threads could not be started (the
 * ones started are still joined). */
int  comm_local_run(comm_local_world *w, comm_local_fn fn, void **args, int *rcs);

#endif
