/* net/comm.h over MPI point-to-point (see comm_mpi.h for how the contract is kept).
 *
 * State: the duplicate communicator, the sends still in flight (their copies are freed when
 * MPI_Test says done), the parked messages (received but not yet asked for, in arrival
 * order), and per rank whether it said goodbye and whether an any-source receive has
 * reported that yet. */
#include "net/mpi/comm_mpi.h"
#include "core/clock.h"
#include "core/err.h"
#include "core/mem.h"

#include <sched.h>
#include <string.h>
#include <time.h>

typedef struct parked {
    struct parked *next;
    int            src, tag;
    size_t         len;
    void          *data;
} parked;

typedef struct mcomm {
    comm           base;        /* first, so a comm* is an mcomm* */
    MPI_Comm       mc;
    unsigned char *gone, *told;
    int            ngone, said_bye, closed;
    parked        *head, *tail;
    MPI_Request   *rq;          /* sends in flight: rq[i] with its copy data[i] */
    void         **data;
    int           *done;        /* scratch for MPI_Testsome */
    int            nout, capout;
    long           completed;   /* sends completed so far (activity, for idle()) */
} mcomm;

/* Completes what it can of the sends in flight (one MPI_Testsome over all of them).
 * 0 or MURAL_EIO. */
static int progress_sends(mcomm *m)
{
    if (m->nout == 0) return 0;
    int n = 0;
    if (MPI_Testsome(m->nout, m->rq, &n, m->done, MPI_STATUSES_IGNORE) != MPI_SUCCESS)
        return MURAL_EIO;
    if (n == MPI_UNDEFINED || n == 0) return 0;
    m->completed += n;
    for (int k = 0; k < n; k++) {                    /* completed ones are MPI_REQUEST_NULL */
        mem_free(m->data[m->done[k]]);
        m->data[m->done[k]] = NULL;
    }
    int j = 0;
    for (int i = 0; i < m->nout; i++)
        if (m->rq[i] != MPI_REQUEST_NULL) {
            m->rq[j] = m->rq[i];
            m->data[j++] = m->data[i];
        }
    m->nout = j;
    return 0;
}

/* Room for one more send in flight.  0 or MURAL_ENOMEM. */
static int out_room(mcomm *m)
{
    if (m->nout < m->capout) return 0;
    int cap = m->capout ? m->capout * 2 : 16;
    MPI_Request *rq = mem_realloc(m->rq, (size_t)cap * sizeof *rq);
    if (rq) m->rq = rq;
    void **data = rq ? mem_realloc(m->data, (size_t)cap * sizeof *data) : NULL;
    if (data) m->data = data;
    int *done = data ? mem_realloc(m->done, (size_t)cap * sizeof *done) : NULL;
    if (!done) return MURAL_ENOMEM;
    m->done = done;
    m->capout = cap;
    return 0;
}

/* Posts a send of the (already copied, or NULL) bytes; the copy is ours until it completes. */
static int post(mcomm *m, int dest, int tag, void *copy, size_t len)
{
    int rc = out_room(m);
    if (rc) { mem_free(copy); return rc; }
    if (MPI_Isend(copy, (int)len, MPI_BYTE, dest, tag, m->mc, &m->rq[m->nout]) != MPI_SUCCESS) {
        mem_free(copy);
        return MURAL_EIO;
    }
    m->data[m->nout++] = copy;
    return 0;
}

/* Receives one message if one has arrived: a goodbye marks its sender gone, anything else
 * is parked (or dropped once closed).  1 if one was taken, 0 if none, or an error. */
static int pull_one(mcomm *m)
{
    int flag = 0;
    MPI_Status st;
    if (MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, m->mc, &flag, &st) != MPI_SUCCESS) return MURAL_EIO;
    if (!flag) return 0;
    int n = 0;
    if (MPI_Get_count(&st, MPI_BYTE, &n) != MPI_SUCCESS || n < 0) return MURAL_EIO;
    parked *p = mem_alloc(sizeof *p);
    void *data = n > 0 ? mem_alloc((size_t)n) : NULL;
    if (!p || (n > 0 && !data)) {        /* the message stays queued in MPI for a later try */
        mem_free(p);
        mem_free(data);
        return MURAL_ENOMEM;
    }
    /* single-threaded: the receive matching the probed source and tag gets that message */
    if (MPI_Recv(data, n, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, m->mc, MPI_STATUS_IGNORE) !=
        MPI_SUCCESS) {
        mem_free(p);
        mem_free(data);
        return MURAL_EIO;
    }
    int src = st.MPI_SOURCE;
    if (st.MPI_TAG == COMM_MPI_BYE_TAG || m->closed || src < 0 || src >= m->base.size) {
        if (st.MPI_TAG == COMM_MPI_BYE_TAG && src >= 0 && src < m->base.size && !m->gone[src]) {
            m->gone[src] = 1;
            m->ngone++;
        }
        mem_free(p);
        mem_free(data);
        return 1;
    }
    p->next = NULL;
    p->src = src;
    p->tag = st.MPI_TAG;
    p->len = (size_t)n;
    p->data = data;
    if (m->tail) m->tail->next = p;
    else m->head = p;
    m->tail = p;
    return 1;
}

/* Takes in everything that has arrived and moves the sends on.  OUT: *got (may be NULL):
 * 1 if a message arrived or a send completed.  0 or an error. */
static int progress(mcomm *m, int *got)
{
    int rc, any = 0;
    long before = m->completed;
    while ((rc = pull_one(m)) == 1) any = 1;
    if (rc >= 0) rc = progress_sends(m);
    if (got) *got = any || m->completed != before;
    return rc < 0 ? rc : 0;
}

/* Unlinks the oldest parked message matching (src, tag); NULL if none. */
static parked *unpark(mcomm *m, int src, int tag)
{
    for (parked **pp = &m->head, *prev = NULL; *pp; prev = *pp, pp = &(*pp)->next) {
        parked *p = *pp;
        if (p->tag != tag || (src != COMM_ANY && p->src != src)) continue;
        *pp = p->next;
        if (m->tail == p) m->tail = prev;
        return p;
    }
    return NULL;
}

/* The rank that makes a receive fail: src if it said goodbye, or for COMM_ANY the first
 * gone rank not reported yet (reported once, like a notify).  -1 if none. */
static int dead_source(mcomm *m, int src)
{
    if (src != COMM_ANY) return m->gone[src] ? src : -1;
    for (int r = 0; r < m->base.size; r++)
        if (r != m->base.rank && m->gone[r] && !m->told[r]) {
            m->told[r] = 1;
            return r;
        }
    return -1;
}

/* One turn of waiting, by how long nothing has happened: spin for 50 us, then yield the
 * core between polls until 2 ms (a peer that shares our core gets to run), then sleep 50 us
 * doubling to 1 ms, so an idle rank leaves the cores to the renderers (a yielding rank is
 * still runnable and takes its share of a busy core).  While sends are in flight the sleeps
 * stay at 50 us: MPI moves their bytes (rendezvous, fragments) only while we call it. */
static void idle(const mcomm *m, double quiet, long *sleep_ns)
{
    if (quiet < 50e-6) return;
    if (quiet < 2e-3) { sched_yield(); return; }
    if (m->nout) *sleep_ns = 50000;
    struct timespec ts = { 0, *sleep_ns };
    nanosleep(&ts, NULL);
    if (*sleep_ns < 1000000L) *sleep_ns *= 2;
}

static int mpi_send(comm *c, int dest, int tag, const void *buf, size_t len)
{
    mcomm *m = (mcomm *)c;
    if (m->closed) return MURAL_EINVAL;
    int rc = progress(m, NULL);
    if (rc) return rc;
    if (m->gone[dest]) return MURAL_EPEER;
    void *copy = NULL;
    if (len) {
        if (!(copy = mem_alloc(len))) return MURAL_ENOMEM;
        memcpy(copy, buf, len);
    }
    if ((rc = post(m, dest, tag, copy, len)) != 0) return rc;
    return progress_sends(m);
}

static int mpi_recv(comm *c, int src, int tag, double timeout, void **buf, size_t *len,
                    int *from)
{
    mcomm *m = (mcomm *)c;
    if (m->closed) return MURAL_EINVAL;
    double t0 = clock_now(), quiet_since = t0;
    long sleep_ns = 50000;
    for (;;) {
        int got = 0;
        int rc = progress(m, &got);
        parked *p = unpark(m, src, tag);
        if (p) {
            *buf = p->data;
            *len = p->len;
            *from = p->src;
            mem_free(p);
            return 0;
        }
        if (rc) return rc;
        int dead = dead_source(m, src);
        if (dead >= 0) { *from = dead; return MURAL_EPEER; }
        double now = clock_now();
        if (timeout >= 0 && now - t0 >= timeout) return MURAL_ETIMEDOUT;
        if (got) { quiet_since = now; sleep_ns = 50000; continue; }   /* others' traffic */
        idle(m, now - quiet_since, &sleep_ns);
    }
}

static int mpi_alive(comm *c, int rank)
{
    mcomm *m = (mcomm *)c;
    if (!m->closed) progress(m, NULL);
    return !m->gone[rank];
}

int comm_mpi_goodbye(comm *c, double limit)
{
    mcomm *m = (mcomm *)c;
    if (!m) return MURAL_EINVAL;
    if (!m->closed) {
        m->closed = 1;
        for (parked *p = m->head, *n; p; p = n) {     /* nobody will ask for these now */
            n = p->next;
            mem_free(p->data);
            mem_free(p);
        }
        m->head = m->tail = NULL;
    }
    int rc = 0;
    if (!m->said_bye) {
        m->said_bye = 1;
        for (int r = 0; r < m->base.size && !rc; r++)
            if (r != m->base.rank) rc = post(m, r, COMM_MPI_BYE_TAG, NULL, 0);
        if (rc) return rc;
    }
    double t0 = clock_now();
    long sleep_ns = 50000;
    for (;;) {
        int got = 0;
        if ((rc = progress(m, &got)) != 0) return rc;
        if (m->ngone == m->base.size - 1 && m->nout == 0) return 0;
        double waited = clock_now() - t0;
        if (limit >= 0 && waited >= limit) return MURAL_ETIMEDOUT;
        if (got) sleep_ns = 50000;
        idle(m, got ? 0 : waited, &sleep_ns);
    }
}

int comm_mpi_gone(const comm *c)
{
    return c ? ((const mcomm *)c)->ngone : 0;
}

static void mpi_destroy(comm *c)
{
    mcomm *m = (mcomm *)c;
    if (!m->said_bye) comm_mpi_goodbye(c, 10.0);
    for (parked *p = m->head, *n; p; p = n) {
        n = p->next;
        mem_free(p->data);
        mem_free(p);
    }
    /* sends still in flight (a goodbye that timed out) keep their buffers: MPI may still
     * read them until MPI_Abort or MPI_Finalize */
    if (m->nout == 0) {
        mem_free(m->rq);
        mem_free(m->data);
        MPI_Comm_free(&m->mc);
    }
    mem_free(m->done);
    mem_free(m->gone);
    mem_free(m->told);
    mem_free(m);
}

static const comm_ops mpi_ops = { "mpi", mpi_send, mpi_recv, mpi_destroy, mpi_alive };

int comm_mpi_create(MPI_Comm world, double timeout, comm **out)
{
    *out = NULL;
    int size = 0, rank = 0, *ub = NULL, flag = 0;
    if (MPI_Comm_size(world, &size) != MPI_SUCCESS || MPI_Comm_rank(world, &rank) != MPI_SUCCESS)
        return MURAL_EIO;
    if (MPI_Comm_get_attr(world, MPI_TAG_UB, &ub, &flag) != MPI_SUCCESS || !flag || !ub ||
        *ub < COMM_MPI_BYE_TAG)
        return MURAL_EUNSUP;
    mcomm *m = mem_calloc(1, sizeof *m);
    if (!m) return MURAL_ENOMEM;
    m->gone = mem_calloc((size_t)size, 1);
    m->told = mem_calloc((size_t)size, 1);
    if (!m->gone || !m->told) {
        mem_free(m->gone);
        mem_free(m->told);
        mem_free(m);
        return MURAL_ENOMEM;
    }
    if (MPI_Comm_dup(world, &m->mc) != MPI_SUCCESS) {
        mem_free(m->gone);
        mem_free(m->told);
        mem_free(m);
        return MURAL_EIO;
    }
    MPI_Comm_set_errhandler(m->mc, MPI_ERRORS_RETURN);
    m->base.ops = &mpi_ops;
    m->base.rank = rank;
    m->base.size = size;
    m->base.timeout = timeout;
    *out = &m->base;
    return 0;
}
