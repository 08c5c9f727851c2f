/* A sort-first render node: renders each task (screen rectangle) the master assigns or the
 * queue hands it, encodes it, streams it to the collector as one piece and reports the task
 * and its CPU time to the master (M_TDONE, with the stamps of its stages: render/run/trace.h). */
#include "render/run/common.h"
#include "core/clock.h"
#include "core/mem.h"
#include "render/scene/job.h"

#include <pthread.h>
#include <string.h>

static pthread_mutex_t turn = PTHREAD_MUTEX_INITIALIZER;   /* run_params.exclusive */

int run_node_sf(comm *c, const run_params *p, const scene *s, run_cache *kc, mural_error *e)
{
    job_opts o;
    memset(&o, 0, sizeof o);
    o.renderer = p->renderer[0] ? p->renderer : NULL;
    o.threads = p->threads;
    job *j;
    int rc = run_cache_find(kc, s, &o, NULL, 0, &j, e);    /* kept from the last run? */
    int kept = rc == 1;
    if (rc == 0) rc = run_cache_open(kc, s, &o, NULL, 0, &j, e);
    if (rc < 0) { proto_send_error(c, RUN_MASTER, rc, e); return rc; }
    rc = 0;
    /* Warm up: one throwaway render of the first frame faults in the renderer's buffers and
     * fills its caches before any task is timed, so frame 0 is not charged for them (on this
     * kind of VM a fresh 8 MB buffer costs milliseconds of page faults).  A kept job is
     * warm already. */
    img_rect all = { 0, 0, s->width, s->height };
    image warm;
    if (!kept && job_render(j, p->first, all, &warm, e) == 0) image_fini(&warm);
    err_clear(e);
    wire_buf b, piece;
    wire_buf_init(&b);
    wire_buf_init(&piece);
    proto_begin(&b, M_READY);
    wire_put_i64(&b, (int64_t)job_data_bytes(j));
    wire_put_i64(&b, (int64_t)job_triangles(j));
    double now = clock_now();
    proto_put_times(&b, &now, 1);
    rc = proto_send(c, RUN_MASTER, &b);
    int done_tasks = 0;
    double idle_since = clock_now();
    double free_since = idle_since;          /* end of the last task: waiting for work since */
    while (!rc) {
        void *buf;
        size_t len;
        rc = run_recv(c, RUN_MASTER, &buf, &len, NULL);
        if (rc == MURAL_ETIMEDOUT) {
            rc = clock_now() - idle_since > p->timeout ? err_set(e, rc, "no word from the master") : 0;
            continue;
        }
        if (rc) break;
        idle_since = clock_now();
        wire_reader r;
        int type = 0;
        if (proto_open(buf, len, &r, &type) || type == M_QUIT) { mem_free(buf); break; }
        int32_t frame = 0, n = 0;
        if (type != M_ASSIGN || wire_get_i32(&r, &frame, e) || wire_get_i32(&r, &n, e)) {
            mem_free(buf);
            continue;                                  /* not for us: ignore */
        }
        for (int32_t i = 0; i < n && !rc; i++) {
            int32_t task;
            img_rect rect;
            if (wire_get_i32(&r, &task, e) || proto_get_rect(&r, &rect, e)) break;
            run_straggle(p, comm_rank(c), done_tasks + 1);     /* test knob: slow, hang */
            if (p->exclusive) pthread_mutex_lock(&turn);
            double t_start = clock_now();
            double c0 = run_cpu_now(p);
            image im;
            rc = job_render(j, frame, rect, &im, e);
            double c1 = run_cpu_now(p);
            for (int k = 1; !rc && k < p->measure_reps; k++) {     /* measurement mode */
                image again;
                double a0 = run_cpu_now(p);
                if (job_render(j, frame, rect, &again, e) != 0) break;
                double a1 = run_cpu_now(p);
                image_fini(&again);
                if (a1 - a0 < c1 - c0) { c0 = a0; c1 = a1; }
            }
            if (rc) {
                if (p->exclusive) pthread_mutex_unlock(&turn);
                proto_send_error(c, RUN_MASTER, rc, e);
                break;
            }
            double render_cpu = c1 - c0, c_enc = run_cpu_now(p), t_rendered = clock_now();
            proto_begin(&piece, M_PIECE);
            wire_put_i32(&piece, frame);
            wire_put_i32(&piece, task);
            rc = proto_put_image(&piece, &im, p->zlib, e);
            image_fini(&im);
            double c2 = run_cpu_now(p), t_encoded = clock_now();
            if (p->exclusive) pthread_mutex_unlock(&turn);
            if (rc) { proto_send_error(c, RUN_MASTER, rc, e); break; }
            int inject = run_fail_here(p, comm_rank(c), ++done_tasks);
            if (inject && (p->fail_mode == RUN_FAULT_TRUNC || p->fail_mode == RUN_FAULT_TRUNC_ALL))
                piece.len -= (piece.len - 9) / 2;                            /* truncate */
            rc = proto_send(c, RUN_COLLECTOR, &piece);
            if (rc) { err_set(e, rc, "cannot reach the collector"); break; }
            proto_begin(&b, M_TDONE);
            wire_put_i32(&b, frame);
            wire_put_i32(&b, task);
            wire_put_double(&b, render_cpu);
            wire_put_double(&b, c2 - c_enc);
            wire_put_i64(&b, (int64_t)piece.len);
            /* stamps: waiting since, render start, render end, encode end, sent, now */
            double t[6] = { free_since, t_start, t_rendered, t_encoded, clock_now(), 0 };
            free_since = t[4];
            t[5] = clock_now();
            proto_put_times(&b, t, 6);
            rc = proto_send(c, RUN_MASTER, &b);
            if (inject && p->fail_mode == RUN_FAULT_STOP)
                rc = err_set(e, MURAL_EPEER, "node %d: injected failure after %d tasks",
                             comm_rank(c), done_tasks);
        }
        mem_free(buf);
    }
    wire_buf_fini(&b);
    wire_buf_fini(&piece);
    run_cache_release(kc, j);
    return rc;
}
