/* A fixed pool of worker threads with a parallel-for.
 *
 * pool_for(p, n, fn, arg) calls fn(arg, i, worker) once for every i in [0, n) and returns when
 * all calls have finished.  Indices are handed out dynamically (next free index), so which
 * worker runs which index varies from run to run; results stay deterministic as long as fn
 * writes only to outputs owned by index i (a tile) and uses `worker` only to pick scratch
 * memory.  The calling thread works too (as worker 0).  One pool_for at a time per pool; do not
 * call pool_for from inside fn.  A NULL pool runs everything on the caller. */
#ifndef MURAL_CORE_POOL_H
#define MURAL_CORE_POOL_H

typedef struct pool pool;

typedef void (*pool_fn)(void *arg, int index, int worker);

/* nthreads total workers including the caller; 0 = number of online CPUs.  Errors:
 * MURAL_EINVAL, MURAL_ENOMEM, MURAL_ESYS (pthread_create failed). */
int  pool_create(int nthreads, pool **out);
void pool_destroy(pool *p);               /* joins the workers; accepts NULL */
int  pool_size(const pool *p);            /* workers including the caller; 1 for NULL */
void pool_for(pool *p, int n, pool_fn fn, void *arg);

#endif
