/* In-process communicator (see comm_local.h).  One mutex and one condition variable for
 * the whole world: a message is appended to the queue of its (src, dst) pair and every
 * waiter is woken; receivers scan the queues they may take from.  Each message carries a
 * world-wide sequence number so that a COMM_ANY recv takes the oldest matching message,
 * which keeps runs reproducible for a given interleaving. */
#include "net/comm_local.h"

#include "core/err.h"
#include "core/mem.h"

#include <errno.h>
#include <pthread.h>
#include <string.h>
#include <time.h>

typedef struct lmsg {
    struct lmsg *next;
    int          tag;
    uint64_t     seq;
    size_t       len;
    void        *data;
} lmsg;

typedef struct lqueue { lmsg *head, *tail; } lqueue;

typedef struct lcomm {
    comm              base;     /* first, so a comm* is an lcomm* */
    comm_local_world *w;
} lcomm;

struct comm_local_world {
    int             size;
    pthread_mutex_t mu;
    pthread_cond_t  cv;
    uint64_t        seq;
    int            *dead;
    unsigned char  *told;       /* told[me * size + s]: me's COMM_ANY recv reported s dead */
    lqueue         *q;          /* q[src * size + dst] */
    lcomm          *comms;
};

static int local_send(comm *c, int dest, int tag, const void *buf, size_t len)
{
    comm_local_world *w = ((lcomm *)c)->w;
    lmsg *m = mem_alloc(sizeof *m);
    if (!m) return MURAL_ENOMEM;
    m->data = NULL;
    if (len) {
        m->data = mem_alloc(len);
        if (!m->data) {
            mem_free(m);
            return MURAL_ENOMEM;
        }
        memcpy(m->data, buf, len);
    }
    m->next = NULL;
    m->tag = tag;
    m->len = len;
    pthread_mutex_lock(&w->mu);
    if (w->dead[c->rank] || w->dead[dest]) {
        pthread_mutex_unlock(&w->mu);
        mem_free(m->data);
        mem_free(m);
        return MURAL_EPEER;
    }
    m->seq = w->seq++;
    lqueue *q = &w->q[c->rank * w->size + dest];
    if (q->tail) q->tail->next = m;
    else q->head = m;
    q->tail = m;
    pthread_cond_broadcast(&w->cv);
    pthread_mutex_unlock(&w->mu);
    return 0;
}

/* Unlinks and returns the oldest message to `me` with `tag` from src (or any); NULL if
 * none.  Caller holds the mutex. */
static lmsg *take(comm_local_world *w, int me, int src, int tag, int *from)
{
    lmsg *best = NULL, *best_prev = NULL;
    int best_src = -1;
    int s0 = src == COMM_ANY ? 0 : src, s1 = src == COMM_ANY ? w->size - 1 : src;
    for (int s = s0; s <= s1; s++) {
        lmsg *prev = NULL;
        for (lmsg *m = w->q[s * w->size + me].head; m; prev = m, m = m->next)
            if (m->tag == tag) {
                if (!best || m->seq < best->seq) {
                    best = m;
                    best_prev = prev;
                    best_src = s;
                }
                break;      /* FIFO per pair: the first match of this pair is its oldest */
            }
    }
    if (!best) return NULL;
    lqueue *q = &w->q[best_src * w->size + me];
    if (best_prev) best_prev->next = best->next;
    else q->head = best->next;
    if (q->tail == best) q->tail = best_prev;
    *from = best_src;
    return best;
}

/* The dead source that makes a recv fail: src itself, or for COMM_ANY the first dead peer
 * this rank has not been told about yet (each death is reported once to an any-source
 * receiver, like a notify, so it can go on receiving from the living).  -1 if none. */
static int source_dead(comm_local_world *w, int me, int src)
{
    if (src != COMM_ANY) return w->dead[src] ? src : -1;
    for (int s = 0; s < w->size; s++)
        if (s != me && w->dead[s] && !w->told[me * w->size + s]) {
            w->told[me * w->size + s] = 1;
            return s;
        }
    return -1;
}

static void deadline_after(double seconds, struct timespec *ts)
{
    clock_gettime(CLOCK_MONOTONIC, ts);
    time_t whole = (time_t)seconds;
    long ns = (long)((seconds - (double)whole) * 1e9);
    ts->tv_sec += whole;
    ts->tv_nsec += ns;
    if (ts->tv_nsec >= 1000000000L) {
        ts->tv_sec++;
        ts->tv_nsec -= 1000000000L;
    }
}

static int local_recv(comm *c, int src, int tag, double timeout, void **buf, size_t *len,
                      int *from)
{
    comm_local_world *w = ((lcomm *)c)->w;
    struct timespec until;
    if (timeout >= 0) deadline_after(timeout, &until);
    int rc = 0;
    lmsg *m = NULL;
    pthread_mutex_lock(&w->mu);
    for (;;) {
        if (w->dead[c->rank]) { rc = MURAL_EPEER; break; }
        m = take(w, c->rank, src, tag, from);
        if (m) break;
        int gone = source_dead(w, c->rank, src);
        if (gone >= 0) { *from = gone; rc = MURAL_EPEER; break; }
        if (timeout < 0) {
            pthread_cond_wait(&w->cv, &w->mu);
        } else if (pthread_cond_timedwait(&w->cv, &w->mu, &until) == ETIMEDOUT) {
            m = take(w, c->rank, src, tag, from);
            if (!m) rc = MURAL_ETIMEDOUT;
            break;
        }
    }
    pthread_mutex_unlock(&w->mu);
    if (m) {
        *buf = m->data;
        *len = m->len;
        mem_free(m);
    }
    return rc;
}

static void local_destroy(comm *c) { (void)c; /* owned by the world */ }

static int local_alive(comm *c, int rank)
{
    return !comm_local_is_dead(((lcomm *)c)->w, rank);
}

static const comm_ops local_ops = { "local", local_send, local_recv, local_destroy,
                                    local_alive };

/* Frees the world's arrays and the world itself; returns rc (for the error paths). */
static int free_world(comm_local_world *w, int rc)
{
    mem_free(w->told);
    mem_free(w->dead);
    mem_free(w->q);
    mem_free(w->comms);
    mem_free(w);
    return rc;
}

int comm_local_create(int size, double timeout, comm_local_world **out)
{
    *out = NULL;
    if (size < 1 || size > COMM_LOCAL_MAX_RANKS) return MURAL_EINVAL;
    comm_local_world *w = mem_calloc(1, sizeof *w);
    if (!w) return MURAL_ENOMEM;
    w->size = size;
    w->dead = mem_calloc((size_t)size, sizeof *w->dead);
    w->told = mem_calloc((size_t)size * (size_t)size, 1);
    w->q = mem_calloc((size_t)size * (size_t)size, sizeof *w->q);
    w->comms = mem_calloc((size_t)size, sizeof *w->comms);
    if (!w->dead || !w->told || !w->q || !w->comms) return free_world(w, MURAL_ENOMEM);
    pthread_condattr_t ca;
    int ok = pthread_condattr_init(&ca) == 0;
    if (ok) {
        ok = pthread_condattr_setclock(&ca, CLOCK_MONOTONIC) == 0 &&
             pthread_cond_init(&w->cv, &ca) == 0;
        pthread_condattr_destroy(&ca);
    }
    if (ok && pthread_mutex_init(&w->mu, NULL) != 0) {
        pthread_cond_destroy(&w->cv);
        ok = 0;
    }
    if (!ok) return free_world(w, MURAL_ESYS);
    for (int r = 0; r < size; r++) {
        w->comms[r].base.ops = &local_ops;
        w->comms[r].base.rank = r;
        w->comms[r].base.size = size;
        w->comms[r].base.timeout = timeout;
        w->comms[r].w = w;
    }
    *out = w;
    return 0;
}

void comm_local_destroy(comm_local_world *w)
{
    if (!w) return;
    for (int i = 0; i < w->size * w->size; i++)
        for (lmsg *m = w->q[i].head, *n; m; m = n) {
            n = m->next;
            mem_free(m->data);
            mem_free(m);
        }
    pthread_mutex_destroy(&w->mu);
    pthread_cond_destroy(&w->cv);
    free_world(w, 0);
}

comm *comm_local_get(comm_local_world *w, int rank)
{
    if (!w || rank < 0 || rank >= w->size) return NULL;
    return &w->comms[rank].base;
}

void comm_local_kill(comm_local_world *w, int rank)
{
    if (!w || rank < 0 || rank >= w->size) return;
    pthread_mutex_lock(&w->mu);
    w->dead[rank] = 1;
    pthread_cond_broadcast(&w->cv);
    pthread_mutex_unlock(&w->mu);
}

int comm_local_is_dead(comm_local_world *w, int rank)
{
    if (!w || rank < 0 || rank >= w->size) return 0;
    pthread_mutex_lock(&w->mu);
    int d = w->dead[rank];
    pthread_mutex_unlock(&w->mu);
    return d;
}

typedef struct runner {
    comm_local_world *w;
    comm_local_fn     fn;
    void             *arg;
    int               rank, rc;
} runner;

static void *run_one(void *p)
{
    runner *r = p;
    r->rc = r->fn(&r->w->comms[r->rank].base, r->arg);
    if (r->rc) comm_local_kill(r->w, r->rank);
    return NULL;
}

int comm_local_run(comm_local_world *w, comm_local_fn fn, void **args, int *rcs)
{
    if (!w || !fn) return MURAL_EINVAL;
    runner *rs = mem_calloc((size_t)w->size, sizeof *rs);
    pthread_t *th = mem_calloc((size_t)w->size, sizeof *th);
    int *started = mem_calloc((size_t)w->size, sizeof *started);
    if (!rs || !th || !started) {
        mem_free(rs);
        mem_free(th);
        mem_free(started);
        return MURAL_ENOMEM;
    }
    int rc = 0;
    for (int r = 0; r < w->size; r++) {
        rs[r] = (runner){ w, fn, args ? args[r] : NULL, r, 0 };
        if (pthread_create(&th[r], NULL, run_one, &rs[r]) == 0) {
            started[r] = 1;
        } else {
            rc = MURAL_ESYS;
            rs[r].rc = MURAL_ESYS;
            comm_local_kill(w, r);
        }
    }
    for (int r = 0; r < w->size; r++) {
        if (started[r]) pthread_join(th[r], NULL);
        if (rcs) rcs[r] = rs[r].rc;
    }
    mem_free(rs);
    mem_free(th);
    mem_free(started);
    return rc;
}
