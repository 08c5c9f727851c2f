/* A whole run in one process (render/run/run.h run_local): every rank a thread over
 * net/comm_local, rank 0 the master, the others run_worker. */
#include "render/run/run.h"
#include "core/mem.h"
#include "net/comm_local.h"

#include <string.h>

typedef struct local_rank {
    const run_params *p;
    const run_source *src;
    const run_sink   *sink;
    run_result       *res;
    mural_error       e;
} local_rank;

static int body(comm *c, void *arg)
{
    local_rank *a = arg;
    if (comm_rank(c) == RUN_MASTER) return run_master(c, a->p, a->src, a->sink, a->res, &a->e);
    return run_worker(c, &a->e);
}

int run_local(int nranks, double timeout, const run_params *p, const run_source *src,
              const run_sink *sink, run_result *res, mural_error *e, int *rcs)
{
    if (nranks < 3 || nranks > COMM_LOCAL_MAX_RANKS)
        return err_set(e, MURAL_EINVAL, "a run needs 3..%d ranks, not %d", COMM_LOCAL_MAX_RANKS, nranks);
    local_rank *a = mem_calloc((size_t)nranks, sizeof *a);
    void **argv = mem_calloc((size_t)nranks, sizeof *argv);
    int *codes = mem_calloc((size_t)nranks, sizeof *codes);
    comm_local_world *w = NULL;
    int rc = !a || !argv || !codes ? MURAL_ENOMEM : comm_local_create(nranks, timeout, &w);
    if (rc) {
        err_set(e, rc, "cannot set up an in-process run: %s", err_str(rc));
        goto done;
    }
    for (int i = 0; i < nranks; i++) {
        a[i].p = p; a[i].src = src; a[i].sink = sink; a[i].res = res;
        argv[i] = &a[i];
    }
    rc = comm_local_run(w, body, argv, codes);
    if (rc) {
        err_set(e, rc, "cannot start the run's threads");
    } else {
        rc = codes[0];
        if (e) *e = a[0].e;
        if (rcs) memcpy(rcs, codes, (size_t)nranks * sizeof *codes);
    }
done:
    comm_local_destroy(w);
    mem_free(a);
    mem_free(argv);
    mem_free(codes);
    return rc;
}
