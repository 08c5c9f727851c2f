/* The collector role: frame layouts come from the master, pieces from the nodes in any
 * order (a piece for a frame whose layout is still on its way is held back); each piece is
 * decoded and checked (render/run/assemble.h) and acknowledged to the master (M_GOT), or reported
 * (M_BAD) so the master has it rendered again; a complete frame is finished into output
 * pixels (render/scene/job.h job_finish, the same code as mural-render) and sent to the master. */
#include "render/run/common.h"
#include "core/clock.h"
#include "core/mem.h"
#include "render/run/assemble.h"
#include "render/scene/job.h"

#include <string.h>

#define HELD_MAX 4096

typedef struct held { void *buf; size_t len; int from, frame; } held;

typedef struct coll {
    comm             *c;
    const run_params *p;
    const scene      *s;
    collector        *col;
    held             *held;
    int               nheld;
    wire_buf          b;
    int               max_declared;  /* frames are declared in increasing order */
} coll;

static void send_bad(coll *k, int frame, int piece, int from, const mural_error *why)
{
    proto_begin(&k->b, M_BAD);
    wire_put_i32(&k->b, frame);
    wire_put_i32(&k->b, piece);
    wire_put_i32(&k->b, from);
    wire_put_str(&k->b, why->msg[0] ? why->msg : "malformed piece");
    proto_send(k->c, RUN_MASTER, &k->b);
}

static int finish_frame(coll *k, int frame, mural_error *e)
{
    double t[4] = { clock_now(), 0, 0, 0 };   /* finish start, finished, encoded, sent */
    image full, out;
    int rc = collect_take(k->col, frame, &full);
    if (rc) return err_set(e, rc, "frame %d: cannot take it", frame);
    rc = run_finish_frame(k->p, k->s, &full, &out, e);
    if (rc) return rc;
    t[1] = clock_now();
    /* zlib only when asked (--zlib): on a fast link deflating the frame costs more than it
     * saves.  The stamps precede the image: written as zeros, then again once known. */
    proto_begin(&k->b, M_FRAME);
    wire_put_i32(&k->b, frame);
    size_t at = k->b.len;
    proto_put_times(&k->b, t, 4);
    rc = proto_put_image(&k->b, &out, k->p->zlib, e);
    image_fini(&out);
    t[2] = t[3] = clock_now();
    size_t end = k->b.len;
    k->b.len = at;
    proto_put_times(&k->b, t, 4);
    k->b.len = end;
    if (!rc) rc = proto_send(k->c, RUN_MASTER, &k->b);
    return rc;
}

/* A piece message (reader after the type).  Returns 0 unless the run must stop. */
static int piece(coll *k, wire_reader *r, int from, mural_error *e)
{
    int32_t frame = -1, pc = -1;
    mural_error why = { 0, "" };
    if (wire_get_i32(r, &frame, &why) || wire_get_i32(r, &pc, &why)) {
        send_bad(k, frame, pc, from, &why);
        return 0;
    }
    double t0 = clock_now();
    image im;
    int rc = proto_get_image(r, (long)k->s->width * k->s->height, &im, &why);
    if (!rc) rc = collect_add(k->col, frame, pc, &im, &why);
    image_fini(&im);
    double t1 = clock_now();
    if (rc < 0) {
        send_bad(k, frame, pc, from, &why);
        return 0;
    }
    if (rc == 0) {
        proto_begin(&k->b, M_GOT);
        wire_put_i32(&k->b, frame);
        wire_put_i32(&k->b, pc);
        double t[3] = { t0, t1, clock_now() };    /* collect start, end, sent */
        proto_put_times(&k->b, t, 3);
        proto_send(k->c, RUN_MASTER, &k->b);
        if (collect_complete(k->col, frame) == 1) return finish_frame(k, frame, e);
    }
    return 0;
}

static int layout(coll *k, wire_reader *r, mural_error *e)
{
    int32_t frame, n;
    if (wire_get_i32(r, &frame, e) || wire_get_i32(r, &n, e) || n < 1 || n > (1 << 20))
        return err_set(e, MURAL_EPROTO, "bad frame layout from the master");
    img_rect *rects = mem_alloc_array((size_t)n, sizeof *rects);
    if (!rects) return err_set(e, MURAL_ENOMEM, "out of memory");
    int rc = 0;
    for (int i = 0; i < n && !rc; i++) rc = proto_get_rect(r, &rects[i], e);
    if (!rc) rc = collect_begin(k->col, frame, rects, n, e);
    mem_free(rects);
    if (rc) return rc;
    if (frame > k->max_declared) k->max_declared = frame;
    /* replay pieces that came before their layout */
    for (int i = 0; i < k->nheld && !rc; i++) {
        if (k->held[i].frame != frame) continue;
        held h = k->held[i];
        k->held[i--] = k->held[--k->nheld];
        wire_reader hr;
        int type;
        proto_open(h.buf, h.len, &hr, &type);
        rc = piece(k, &hr, h.from, e);
        mem_free(h.buf);
    }
    return rc;
}

/* Pieces for an undeclared frame are held back until its layout arrives. */
static int hold(coll *k, void *buf, size_t len, int from, int frame, mural_error *e)
{
    if (k->nheld >= HELD_MAX) return err_set(e, MURAL_ELIMIT, "too many pieces without a layout");
    held h = { buf, len, from, frame };
    k->held[k->nheld++] = h;
    return 0;
}

int run_collector_main(comm *c, const run_params *p, const scene *s, mural_error *e)
{
    coll k;
    memset(&k, 0, sizeof k);
    k.c = c; k.p = p; k.s = s;
    k.max_declared = -1;
    wire_buf_init(&k.b);
    int rc = collect_create(s->width, s->height, run_piece_planes(p, s), 2 * p->in_flight + 4, &k.col);
    k.held = mem_calloc(HELD_MAX, sizeof *k.held);
    if (rc || !k.held) {
        rc = err_set(e, rc ? rc : MURAL_ENOMEM, "collector: cannot set up %dx%d frames", s->width, s->height);
        proto_send_error(c, RUN_MASTER, rc, e);
        goto done;
    }
    proto_begin(&k.b, M_READY);
    double now = clock_now();
    proto_put_times(&k.b, &now, 1);
    rc = proto_send(c, RUN_MASTER, &k.b);
    while (!rc) {
        void *buf;
        size_t len;
        int from = -1;
        rc = run_recv(c, COMM_ANY, &buf, &len, &from);
        if (rc == MURAL_ETIMEDOUT || (rc == MURAL_EPEER && from != RUN_MASTER)) { rc = 0; continue; }
        if (rc) { err_set(e, rc, "collector: %s", err_str(rc)); break; }
        wire_reader r;
        int type = 0;
        proto_open(buf, len, &r, &type);
        if (type == M_QUIT && from == RUN_MASTER) { mem_free(buf); break; }
        if (type == M_LAYOUT && from == RUN_MASTER) {
            rc = layout(&k, &r, e);
            if (rc) proto_send_error(c, RUN_MASTER, rc, e);
        } else if (type == M_PIECE) {
            wire_reader peek = r;
            int32_t frame = -1;
            wire_get_i32(&peek, &frame, NULL);
            int known = collect_complete(k.col, frame) != MURAL_ENOENT;
            if (!known && frame <= k.max_declared) {
                /* a late copy of a piece of a frame already finished: drop it */
            } else if (!known && frame >= 0) {
                rc = hold(&k, buf, len, from, frame, e);
                buf = NULL;                            /* kept */
                if (rc) proto_send_error(c, RUN_MASTER, rc, e);
            } else {
                rc = piece(&k, &r, from, e);
                if (rc) proto_send_error(c, RUN_MASTER, rc, e);
            }
        }
        mem_free(buf);
        /* the master gone while a frame was on its way to it: the run is over (it stopped
         * after a failure, or it died), not an error of this collector's */
        if (rc == MURAL_EPEER && !comm_peer_alive(c, RUN_MASTER)) rc = 0;
    }
done:
    for (int i = 0; k.held && i < k.nheld; i++) mem_free(k.held[i].buf);
    mem_free(k.held);
    collect_destroy(k.col);
    wire_buf_fini(&k.b);
    return rc;
}
