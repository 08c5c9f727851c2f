/* Workers sleep on a condition variable until pool_for publishes a job (generation counter);
 * each then claims indices under the mutex until none is left.  The claim is a mutex-protected
 * counter rather than an atomic because C99 has no atomics and tiles are coarse (the lock is
 * taken once per tile, not per pixel). */
#include "core/pool.h"
#include "core/err.h"
#include "core/mem.h"

#include <pthread.h>
#include <unistd.h>

struct pool {
    int             nthreads;        /* including the caller */
    pthread_t      *threads;         /* nthreads - 1 */
    pthread_mutex_t lock;
    pthread_cond_t  wake, done;
    unsigned long   gen;             /* bumped per job */
    int             quit;
    pool_fn         fn;
    void           *arg;
    int             n, next, active; /* job size, next index, workers still busy */
};

typedef struct worker_arg { pool *p; int id; } worker_arg;

static void run_job(pool *p, int id)
{
    for (;;) {
        pthread_mutex_lock(&p->lock);
        int i = p->next < p->n ? p->next++ : -1;
        pthread_mutex_unlock(&p->lock);
        if (i < 0) return;
        p->fn(p->arg, i, id);
    }
}

static void *worker_main(void *v)
{
    worker_arg *wa = v;
    pool *p = wa->p;
    int id = wa->id;
    mem_free(wa);
    unsigned long seen = 0;
    pthread_mutex_lock(&p->lock);
    for (;;) {
        while (!p->quit && p->gen == seen) pthread_cond_wait(&p->wake, &p->lock);
        if (p->quit) break;
        seen = p->gen;
        pthread_mutex_unlock(&p->lock);
        run_job(p, id);
        pthread_mutex_lock(&p->lock);
        if (--p->active == 0) pthread_cond_signal(&p->done);
    }
    pthread_mutex_unlock(&p->lock);
    return NULL;
}

int pool_create(int nthreads, pool **out)
{
    *out = NULL;
    if (nthreads == 0) {
        long c = sysconf(_SC_NPROCESSORS_ONLN);
        nthreads = c > 0 ? (int)c : 1;
    }
    if (nthreads < 1 || nthreads > 1024) return MURAL_EINVAL;
    pool *p = mem_calloc(1, sizeof *p);
    if (!p) return MURAL_ENOMEM;
    p->nthreads = nthreads;
    pthread_mutex_init(&p->lock, NULL);
    pthread_cond_init(&p->wake, NULL);
    pthread_cond_init(&p->done, NULL);
    if (nthreads > 1) {
        p->threads = mem_calloc((size_t)nthreads - 1, sizeof *p->threads);
        if (!p->threads) { p->nthreads = 1; pool_destroy(p); return MURAL_ENOMEM; }
    }
    for (int i = 1; i < nthreads; i++) {
        worker_arg *wa = mem_alloc(sizeof *wa);
        int ok = wa != NULL;
        if (ok) {
            wa->p = p; wa->id = i;
            ok = pthread_create(&p->threads[i - 1], NULL, worker_main, wa) == 0;
            if (!ok) mem_free(wa);
        }
        if (!ok) {
            p->nthreads = i;       /* join the ones started */
            pool_destroy(p);
            return wa ? MURAL_ESYS : MURAL_ENOMEM;
        }
    }
    *out = p;
    return 0;
}

void pool_destroy(pool *p)
{
    if (!p) return;
    pthread_mutex_lock(&p->lock);
    p->quit = 1;
    pthread_cond_broadcast(&p->wake);
    pthread_mutex_unlock(&p->lock);
    for (int i = 1; i < p->nthreads; i++) pthread_join(p->threads[i - 1], NULL);
    pthread_mutex_destroy(&p->lock);
    pthread_cond_destroy(&p->wake);
    pthread_cond_destroy(&p->done);
    mem_free(p->threads);
    mem_free(p);
}

int pool_size(const pool *p) { return p ? p->nthreads : 1; }

void pool_for(pool *p, int n, pool_fn fn, void *arg)
{
    if (n <= 0) return;
    if (!p || p->nthreads == 1) {
        for (int i = 0; i < n; i++) fn(arg, i, 0);
        return;
    }
    pthread_mutex_lock(&p->lock);
    p->fn = fn; p->arg = arg; p->n = n; p->next = 0;
    p->active = p->nthreads - 1;
    p->gen++;
    pthread_cond_broadcast(&p->wake);
    pthread_mutex_unlock(&p->lock);
    run_job(p, 0);
    pthread_mutex_lock(&p->lock);
    while (p->active > 0) pthread_cond_wait(&p->done, &p->lock);
    pthread_mutex_unlock(&p->lock);
}
