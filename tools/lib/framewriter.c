/* The writer pool (tools/lib/framewriter.h): a ring of queued frames under one mutex, two
 * condition variables (work queued; room freed). */
#include "tools/lib/framewriter.h"
#include "core/clock.h"
#include "core/mem.h"
#include "tools/lib/frameout.h"
#include "tools/lib/imgfile.h"

#include <pthread.h>
#include <string.h>

#define FW_MAX_THREADS 16

typedef struct fw_item { int frame; image im; } fw_item;

struct frame_writer {
    char            pattern[4096];
    int             level, nthreads, cap;
    fw_done_fn      done;
    void           *ud;
    pthread_mutex_t mu;
    pthread_cond_t  work, room;
    fw_item        *q;
    int             head, len, stop;
    int             err;
    mural_error     first;
    pthread_t       th[FW_MAX_THREADS];
    int             started;
};


static void *writer_main(void *arg)
{
    frame_writer *w = ((void **)arg)[0];
    int k = (int)(size_t)((void **)arg)[1];
    mem_free(arg);
    pthread_mutex_lock(&w->mu);
    for (;;) {
        while (w->len == 0 && !w->stop) pthread_cond_wait(&w->work, &w->mu);
        if (w->len == 0) break;
        fw_item it = w->q[w->head];
        w->head = (w->head + 1) % w->cap;
        w->len--;
        pthread_cond_signal(&w->room);
        int failed = w->err != 0;
        pthread_mutex_unlock(&w->mu);
        mural_error e = { 0, "" };
        int rc = 0;
        double t0 = clock_now();
        if (!failed) {
            char path[4096];
            rc = frameout_path(w->pattern, it.frame, path, sizeof path, &e);
            if (!rc) rc = frameout_mkdirs(path, &e);
            if (!rc) rc = imgfile_write_level(path, &it.im, w->level, &e);
        }
        double t1 = clock_now();
        image_fini(&it.im);
        if (!failed && !rc && w->done) w->done(w->ud, it.frame, t0, t1, k);
        pthread_mutex_lock(&w->mu);
        if (rc && !w->err) { w->err = rc; w->first = e; }
    }
    pthread_mutex_unlock(&w->mu);
    return NULL;
}

int fw_open(const char *pattern, int png_level, int threads, int queue, fw_done_fn done,
            void *ud, frame_writer **out, mural_error *e)
{
    *out = NULL;
    int rc = frameout_check(pattern, 0, e);
    if (rc) return rc;
    if (threads < 1 || threads > FW_MAX_THREADS || queue < 1 || png_level < -1 || png_level > 9 ||
        strlen(pattern) >= sizeof ((frame_writer *)0)->pattern)
        return err_set(e, MURAL_EINVAL, "frame writer: bad parameters");
    frame_writer *w = mem_calloc(1, sizeof *w);
    if (!w) return err_set(e, MURAL_ENOMEM, "out of memory");
    memcpy(w->pattern, pattern, strlen(pattern) + 1);
    w->level = png_level;
    w->cap = queue;
    w->done = done;
    w->ud = ud;
    w->q = mem_calloc((size_t)queue, sizeof *w->q);
    if (!w->q) { mem_free(w); return err_set(e, MURAL_ENOMEM, "out of memory"); }
    pthread_mutex_init(&w->mu, NULL);
    pthread_cond_init(&w->work, NULL);
    pthread_cond_init(&w->room, NULL);
    for (int k = 0; k < threads; k++) {
        void **a = mem_alloc(2 * sizeof *a);
        if (!a) break;
        a[0] = w;
        a[1] = (void *)(size_t)k;
        if (pthread_create(&w->th[k], NULL, writer_main, a) != 0) { mem_free(a); break; }
        w->started++;
    }
    w->nthreads = w->started;
    if (w->started == 0) {
        fw_close(w, NULL);
        return err_set(e, MURAL_EIO, "cannot start a writer thread");
    }
    *out = w;
    return 0;
}

int fw_put(frame_writer *w, int frame, image *im, mural_error *e)
{
    pthread_mutex_lock(&w->mu);
    while (w->len == w->cap && !w->err) pthread_cond_wait(&w->room, &w->mu);
    int rc = w->err;
    if (rc) {
        if (e) *e = w->first;
    } else {
        fw_item *it = &w->q[(w->head + w->len) % w->cap];
        it->frame = frame;
        it->im = *im;
        memset(im, 0, sizeof *im);
        w->len++;
        pthread_cond_signal(&w->work);
    }
    pthread_mutex_unlock(&w->mu);
    return rc;
}

int fw_close(frame_writer *w, mural_error *e)
{
    if (!w) return 0;
    pthread_mutex_lock(&w->mu);
    w->stop = 1;
    pthread_cond_broadcast(&w->work);
    pthread_mutex_unlock(&w->mu);
    for (int k = 0; k < w->started; k++) pthread_join(w->th[k], NULL);
    int rc = w->err;
    if (rc && e) *e = w->first;
    for (int i = 0; i < w->len; i++) image_fini(&w->q[(w->head + i) % w->cap].im);
    pthread_cond_destroy(&w->work);
    pthread_cond_destroy(&w->room);
    pthread_mutex_destroy(&w->mu);
    mem_free(w->q);
    mem_free(w);
    return rc;
}
