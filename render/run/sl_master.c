/* Sort-last on the master (being built; see doc/sort-last.md). */
#include "render/run/common.h"

int run_master_sl(run_master_ctx *m)
{
    return err_set(m->e, MURAL_EUNSUP, "sort-last runs are not wired up yet");
}

int run_node_sl(comm *c, const run_params *p, const scene *s, mural_error *e)
{
    (void)p; (void)s;
    int rc = err_set(e, MURAL_EUNSUP, "sort-last runs are not wired up yet");
    proto_send_error(c, RUN_MASTER, rc, e);
    return rc;
}
