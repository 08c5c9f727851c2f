/* A worker's data kept between runs: what lets a session (render/session/) render again
 * without reloading.  A node that runs several runs in a row (mural-node --session) passes
 * one cache to run_worker_ex for each; a render node then reuses the job (render/scene/job.h:
 * the renderer with its data loaded and prepared) of the previous run when the new setup
 * names the same data, renderer, threads and share (sort-last: the same kd-tree leaf box or
 * mesh partition), retargeted to the new camera, size and transfer functions; otherwise it
 * closes the old job and loads anew.  One cache per worker; used by one thread. */
#ifndef MURAL_RENDER_RUN_CACHE_H
#define MURAL_RENDER_RUN_CACHE_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/volume.h"
#include "net/comm.h"
#include "render/scene/job.h"

typedef struct run_cache run_cache;

typedef struct run_cache_stats {
    int      loads;        /* jobs opened (data loaded) */
    int      reuses;       /* runs that reused the kept job */
    int      reprepares;   /* of those, how many prepared the renderer again (tf, lights) */
    uint64_t data_bytes;   /* bytes of scene data the kept job holds */
} run_cache_stats;

/* OUT: *out (run_cache_destroy).  MURAL_ENOMEM. */
int  run_cache_create(run_cache **out);
/* Closes the kept job and frees k (NULL is fine). */
void run_cache_destroy(run_cache *k);
/* Closes the kept job: the next run loads anew. */
void run_cache_drop(run_cache *k);
void run_cache_get_stats(const run_cache *k, run_cache_stats *st);

/* run_worker (render/run/run.h) keeping data in k between runs (k NULL: run_worker). */
int  run_worker_ex(comm *c, run_cache *k, mural_error *e);

/* For the roles (render/run/): the kept job if it fits scene s, options o (o->meshes is
 * ignored) and share (bytes that name the node's share; NULL/0 for the whole scene): it is
 * retargeted to s and *out set (1 returned).  0: none fits (the kept one is closed).
 * Negative: retargeting failed (the job is closed).  k NULL: 0. */
int  run_cache_find(run_cache *k, const scene *s, const job_opts *o, const void *share,
                    size_t slen, job **out, mural_error *e);
/* job_open, keeping the result in k with the key of (s, o, share) (k NULL: job_open). */
int  run_cache_open(run_cache *k, const scene *s, const job_opts *o, const void *share,
                    size_t slen, job **out, mural_error *e);
/* A role is done with j: kept when it is k's, closed otherwise. */
void run_cache_release(run_cache *k, job *j);
/* load_volume_info of volume 0, kept while the data stays the same (no header read). */
int  run_cache_volume_info(run_cache *k, const scene *s, volume *info, mural_error *e);

#endif
