/* The worker side of a run: every rank but the master starts in run_worker, takes the
 * setup (M_SETUP), checks it again, loads the scene it names and becomes the collector
 * (rank 1), a sort-last render node or compositor, or a sort-first render node. */
#include "render/run/common.h"
#include "core/mem.h"

#include <string.h>

int run_worker(comm *c, mural_error *e)
{
    return run_worker_ex(c, NULL, e);
}

int run_worker_ex(comm *c, run_cache *k, mural_error *e)
{
    if (comm_rank(c) == RUN_MASTER) return err_set(e, MURAL_EINVAL, "rank 0 is the master");
    void *buf;
    size_t len;
    int rc;
    for (;;) {                                         /* wait for the setup */
        rc = run_recv(c, RUN_MASTER, &buf, &len, NULL);
        if (rc != MURAL_ETIMEDOUT) break;
    }
    if (rc) return err_set(e, rc, "no setup from the master: %s", err_str(rc));
    wire_reader r;
    int type = 0;
    run_params p;
    run_source src;
    scene s;
    rc = proto_open(buf, len, &r, &type);
    if (!rc && type != M_SETUP) rc = MURAL_EPROTO;
    if (!rc) rc = proto_unpack_setup(&r, &p, &src, e);
    if (!rc) rc = run_check_params(&p, e);      /* what the master checked, checked again */
    if (!rc) rc = run_load_scene(&src, &p, &s, e);
    if (rc) {
        if (!e || !e->msg[0]) err_set(e, rc, "bad setup from the master");
        proto_send_error(c, RUN_MASTER, rc, e);
        mem_free(buf);
        return rc;
    }
    mem_free(buf);               /* src.text pointed into it: the scene is parsed already */
    if (comm_rank(c) == RUN_COLLECTOR) return run_collector_main(c, &p, &s, e);
    if (p.mode == RUN_SORT_LAST) return run_node_sl(c, &p, &s, k, e);
    return run_node_sf(c, &p, &s, k, e);
}
