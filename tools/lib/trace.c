/* The launcher's trace file (tools/lib/trace.h): events kept in memory, written at the end
 * sorted by track and time, with a thread_name record per track. */
#include "tools/lib/trace.h"
#include "core/mem.h"

#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TRACE_MAX_EVENTS (8u << 20)

typedef struct tev { int tid, frame; const char *stage; double t0, t1; } tev;

struct mural_trace {
    FILE           *f;
    char            path[1024];
    double          base;
    pthread_mutex_t mu;
    tev            *ev;
    size_t          n, cap;
};

mural_trace *mural_trace_open(const char *path, double t0, mural_error *e)
{
    mural_trace *t = mem_calloc(1, sizeof *t);
    if (!t) { err_set(e, MURAL_ENOMEM, "out of memory"); return NULL; }
    if (!(t->f = fopen(path, "w"))) {
        err_set(e, MURAL_EIO, "cannot write %s: %s", path, strerror(errno));
        mem_free(t);
        return NULL;
    }
    snprintf(t->path, sizeof t->path, "%s", path);
    t->base = t0;
    pthread_mutex_init(&t->mu, NULL);
    return t;
}

void mural_trace_add(mural_trace *t, int tid, int frame, const char *stage, double t0, double t1)
{
    if (!t || !(t1 >= t0)) return;
    pthread_mutex_lock(&t->mu);
    if (t->n == t->cap && t->cap < TRACE_MAX_EVENTS) {
        size_t nc = t->cap ? 2 * t->cap : 4096;
        tev *ne = mem_realloc(t->ev, nc * sizeof *ne);
        if (ne) { t->ev = ne; t->cap = nc; }
    }
    if (t->n < t->cap) {
        tev ev = { tid, frame, stage, t0, t1 };
        t->ev[t->n++] = ev;
    }
    pthread_mutex_unlock(&t->mu);
}

static int by_track_time(const void *a, const void *b)
{
    const tev *x = a, *y = b;
    if (x->tid != y->tid) return x->tid < y->tid ? -1 : 1;
    return x->t0 < y->t0 ? -1 : x->t0 > y->t0;
}

static void track_name(int tid, char *buf, size_t n)
{
    if (tid == 0) snprintf(buf, n, "master (launcher)");
    else if (tid == 1) snprintf(buf, n, "collector");
    else if (tid >= 1000) snprintf(buf, n, "writer %d", tid - 1000);
    else snprintf(buf, n, "node %d", tid);
}

int mural_trace_close(mural_trace *t, mural_error *e)
{
    if (!t) return 0;
    qsort(t->ev, t->n, sizeof *t->ev, by_track_time);
    FILE *f = t->f;
    fprintf(f, "{\"displayTimeUnit\": \"ms\", \"traceEvents\": [\n");
    fprintf(f, "{\"name\": \"process_name\", \"ph\": \"M\", \"pid\": 1, \"args\": {\"name\": \"mural run\"}}");
    for (size_t i = 0; i < t->n; i++) {
        const tev *v = &t->ev[i];
        if (i == 0 || v->tid != t->ev[i - 1].tid) {
            char name[64];
            track_name(v->tid, name, sizeof name);
            fprintf(f, ",\n{\"name\": \"thread_name\", \"ph\": \"M\", \"pid\": 1, \"tid\": %d, "
                       "\"args\": {\"name\": \"%s\"}}", v->tid, name);
            fprintf(f, ",\n{\"name\": \"thread_sort_index\", \"ph\": \"M\", \"pid\": 1, \"tid\": %d, "
                       "\"args\": {\"sort_index\": %d}}", v->tid, v->tid);
        }
        fprintf(f, ",\n{\"name\": \"%s\", \"cat\": \"%s\", \"ph\": \"X\", \"pid\": 1, \"tid\": %d, "
                   "\"ts\": %.1f, \"dur\": %.1f, \"args\": {\"frame\": %d}}",
                v->stage, v->stage, v->tid, (v->t0 - t->base) * 1e6, (v->t1 - v->t0) * 1e6, v->frame);
    }
    fprintf(f, "\n]}\n");
    int bad = ferror(f);
    if (fclose(f) != 0) bad = 1;
    int rc = bad ? err_set(e, MURAL_EIO, "%s: write failed", t->path) : 0;
    pthread_mutex_destroy(&t->mu);
    mem_free(t->ev);
    mem_free(t);
    return rc;
}
