/* Clock offsets and stage events of a run (render/run/trace.h). */
#include "render/run/trace.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

#define RTRACE_MAX_EVENTS (4u << 20)      /* ~160 MB at most: a very long traced run */

int rtrace_init(run_trace *t, int nranks, int keep)
{
    memset(t, 0, sizeof *t);
    t->off = mem_alloc_array((size_t)nranks, sizeof *t->off);
    if (!t->off) return MURAL_ENOMEM;
    for (int r = 0; r < nranks; r++) t->off[r] = r == RUN_MASTER ? 0.0 : INFINITY;
    t->nranks = nranks;
    t->keep = keep;
    return 0;
}

void rtrace_fini(run_trace *t)
{
    mem_free(t->off);
    mem_free(t->ev);
    memset(t, 0, sizeof *t);
}

void rtrace_clock(run_trace *t, int rank, double sent, double recvd)
{
    if (!t->off || rank <= RUN_MASTER || rank >= t->nranks || !(sent > 0)) return;
    double d = recvd - sent;
    if (d < t->off[rank]) t->off[rank] = d;
}

double rtrace_to_master(const run_trace *t, int rank, double at)
{
    if (!t->off || rank < 0 || rank >= t->nranks || !isfinite(t->off[rank])) return at;
    return at + t->off[rank];
}

void rtrace_add(run_trace *t, int rank, int frame, const char *stage, double t0, double t1)
{
    if (!t->keep || !(t0 > 0) || !(t1 >= t0)) return;
    if (t->n == t->cap) {
        if (t->cap >= RTRACE_MAX_EVENTS) return;
        size_t nc = t->cap ? 2 * t->cap : 1024;
        rtrace_ev *ne = mem_realloc(t->ev, nc * sizeof *ne);
        if (!ne) return;
        t->ev = ne;
        t->cap = nc;
    }
    rtrace_ev ev = { rank, frame, stage, t0, t1 };
    t->ev[t->n++] = ev;
}

void rtrace_emit(const run_trace *t, const run_hooks *h)
{
    if (!h || !h->event) return;
    for (size_t i = 0; i < t->n; i++) {
        const rtrace_ev *ev = &t->ev[i];
        run_trace_event out = { ev->rank, ev->frame, ev->stage,
                                rtrace_to_master(t, ev->rank, ev->t0),
                                rtrace_to_master(t, ev->rank, ev->t1) };
        h->event(h->ud, &out);
    }
}
