/* Sort-last recovery, the render node's side (doc/sort-last.md, "Losing a node"): keeping
 * the master's M_SLREPART when it comes while the node waits for something else, reading
 * it, the epoch's M_READY and the tags of each epoch's communicator.  The node loop that
 * uses them is sl_node.c. */
#include "render/run/common.h"
#include "core/clock.h"
#include "core/mem.h"
#include "render/compose/compose.h"

#include <string.h>

void run_sl_stash_clear(run_sl_stash *st)
{
    mem_free(st->buf);
    st->buf = NULL;
    st->len = 0;
}

/* One master message in buf: 1 QUIT, 2 kept as the newest M_SLREPART (buf taken), 3 of type
 * `want` (buf left to the caller), 0 dropped (an M_SLPING answered first). */
static int sort(comm *c, void *buf, size_t len, int want, run_sl_stash *st)
{
    wire_reader r;
    int type = 0;
    if (proto_open(buf, len, &r, &type) != 0) type = 0;
    int32_t id;
    if (type == M_SLPING && wire_get_i32(&r, &id, NULL) == 0) {
        wire_buf b;
        wire_buf_init(&b);
        proto_begin(&b, M_SLPONG);
        wire_put_i32(&b, id);
        proto_send(c, RUN_MASTER, &b);             /* a lost master shows elsewhere */
        wire_buf_fini(&b);
    }
    if (type == M_QUIT) {
        mem_free(buf);
        return 1;
    }
    if (type == M_SLREPART) {
        run_sl_stash_clear(st);
        st->buf = buf;
        st->len = len;
        return 2;
    }
    if (want && type == want) return 3;
    mem_free(buf);
    return 0;
}

int run_sl_poll_master(comm *c, run_sl_stash *st)
{
    double saved = c->timeout;
    comm_set_timeout(c, 0);
    void *buf;
    size_t len;
    int quit = 0;
    while (!quit && run_recv(c, RUN_MASTER, &buf, &len, NULL) == 0)
        quit = sort(c, buf, len, 0, st) == 1;
    comm_set_timeout(c, saved);
    if (quit || !comm_peer_alive(c, RUN_MASTER)) return 1;
    return st->buf ? 2 : 0;
}

int run_sl_await_master(comm *c, double timeout, int want, void **buf, size_t *len,
                        run_sl_stash *st, mural_error *e)
{
    double t0 = clock_now();
    for (;;) {
        if (st->buf) return 2;
        int rc = run_recv(c, RUN_MASTER, buf, len, NULL);
        if (rc == MURAL_ETIMEDOUT) {
            if (clock_now() - t0 > timeout) return err_set(e, rc, "no word from the master");
            continue;
        }
        if (rc == MURAL_EPEER) return 1;                  /* the master is gone */
        if (rc) return err_set(e, rc, "waiting for the master: %s", err_str(rc));
        int v = sort(c, *buf, *len, want, st);
        if (v == 1) return 1;
        if (v == 3) return 0;
    }
}

int run_sl_ready_epoch(comm *c, const run_params *p, wire_buf *b, int epoch, int64_t bytes,
                       int64_t tris, run_sl_stash *st, mural_error *e)
{
    proto_begin(b, M_READY);
    wire_put_i64(b, bytes);
    wire_put_i64(b, tris);
    double now = clock_now();
    proto_put_times(b, &now, 1);
    wire_put_i32(b, epoch);
    int rc = proto_send(c, RUN_MASTER, b);
    if (rc) return err_set(e, rc, "cannot reach the master");
    void *buf;
    size_t len;
    rc = run_sl_await_master(c, p->timeout, M_SLGO, &buf, &len, st, e);
    if (rc == 0) mem_free(buf);
    return rc;
}

int run_sl_repart_open(const run_sl_stash *st, run_sl_repart *h, wire_reader *r,
                       mural_error *e)
{
    int type = 0;
    int32_t ep, resume, coll, n;
    memset(h, 0, sizeof *h);
    if (!st->buf || proto_open(st->buf, st->len, r, &type) != 0 || type != M_SLREPART ||
        wire_get_i32(r, &ep, NULL) || wire_get_i32(r, &resume, NULL) ||
        wire_get_i32(r, &coll, NULL) || wire_get_i32(r, &n, NULL) || ep < 1 || resume < 0 ||
        (coll != RUN_MASTER && coll != RUN_COLLECTOR) || n < 1 || n > PART_MAX_PARTS)
        return err_set(e, MURAL_EPROTO, "bad re-partition from the master");
    h->epoch = ep;
    h->resume = resume;
    h->collector = coll;
    h->n = n;
    for (int i = 0; i < n; i++) {
        int32_t rk;
        if (wire_get_i32(r, &rk, NULL) || rk < RUN_FIRST_NODE)
            return err_set(e, MURAL_EPROTO, "bad re-partition from the master: rank %d", i);
        for (int k = 0; k < i; k++)
            if (h->rank[k] == rk)
                return err_set(e, MURAL_EPROTO, "re-partition names rank %d twice", (int)rk);
        h->rank[i] = rk;
    }
    return 0;
}

int run_sl_epoch_tag(int P0, int epoch)
{
    return RUN_SL_TAG_BASE + epoch * (RUN_SL_TAG_RANGES + 1) * COMP_TAG_SPAN(P0);
}
