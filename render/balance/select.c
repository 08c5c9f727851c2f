/* The table of sort-first balancing strategies and lb_run, which checks the input once
 * for all of them. */
#include "render/balance/balance_int.h"

#include <string.h>

static const lb_strategy strategies[] = {
    { LB_STATIC, "static", 0u, lb_static_plan },
    { LB_DYNAMIC, "dynamic", LB_CAP_ON_DEMAND | LB_CAP_COST, lb_dynamic_plan },
    { LB_ADAPTIVE, "adaptive", LB_CAP_COST, lb_adaptive_plan },
    { LB_REACTIVE, "reactive", LB_CAP_FEEDBACK, lb_reactive_plan },
};
#define NSTRAT ((int)(sizeof strategies / sizeof strategies[0]))

int lb_strategy_count(void) { return NSTRAT; }
const lb_strategy *lb_strategy_at(int i) { return i >= 0 && i < NSTRAT ? &strategies[i] : NULL; }

const lb_strategy *lb_strategy_get(int id)
{
    for (int i = 0; i < NSTRAT; i++)
        if (strategies[i].id == id) return &strategies[i];
    return NULL;
}

const lb_strategy *lb_strategy_find(const char *name)
{
    for (int i = 0; name && i < NSTRAT; i++)
        if (strcmp(strategies[i].name, name) == 0) return &strategies[i];
    return NULL;
}

int lb_run(const lb_strategy *s, const lb_input *in, lb_state *st, lb_plan *plan,
           mural_error *e)
{
    memset(plan, 0, sizeof *plan);
    if (!s || !in) return err_set(e, MURAL_EINVAL, "balance: NULL argument");
    if (image_check_size(in->width, in->height))
        return err_set(e, MURAL_EINVAL, "balance: frame %dx%d", in->width, in->height);
    if (in->nodes < 1 || in->nodes > LB_MAX_NODES)
        return err_set(e, MURAL_EINVAL, "balance: %d nodes", in->nodes);
    if (in->granularity < 0 || in->granularity > LB_MAX_TASKS)
        return err_set(e, MURAL_EINVAL, "balance: granularity %g", in->granularity);
    if (in->cost && (in->cost->width != in->width || in->cost->height != in->height ||
                     !in->cost->finished))
        return err_set(e, MURAL_EINVAL, "balance: cost map is not a finished map of the frame");
    if ((s->caps & LB_CAP_COST) && !in->cost)
        return err_set(e, MURAL_EINVAL, "balance %s: needs a cost map", s->name);
    if ((s->caps & LB_CAP_FEEDBACK) && !st)
        return err_set(e, MURAL_EINVAL, "balance %s: needs a state", s->name);
    int rc = s->plan(in, st, plan, e);
    if (rc) lb_plan_fini(plan);
    return rc;
}
