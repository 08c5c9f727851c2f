/* Whole runs in one process for the run-layer tests: the master, the collector and P render
 * nodes as threads over net/comm_local.  Included by tests/test_run.c and test_run_sl.c
 * (static helpers: each driver is one file). */
#ifndef MURAL_TESTS_RUN_HARNESS_H
#define MURAL_TESTS_RUN_HARNESS_H

#include "net/comm_local.h"
#include "render/run/run.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"

typedef struct harness_args {
    const run_params *p;
    const run_source *src;
    const run_sink   *sink;
    run_result       *res;
    mural_error       e;
} harness_args;

static int harness_body(comm *c, void *arg)
{
    harness_args *a = arg;
    if (comm_rank(c) == RUN_MASTER) return run_master(c, a->p, a->src, a->sink, a->res, &a->e);
    return run_worker(c, &a->e);
}

/* Runs `nodes` render nodes plus master and collector; returns the master's code.  OUT: err
 * gets the master's message; rcs_out (may be NULL, nodes + 2 entries) every rank's code.
 * SL_DEBUG in the environment prints each rank's result. */
static int harness_run(int nodes, const run_params *p, const run_source *src,
                       const run_sink *sink, run_result *res, char *err, size_t errlen,
                       int *rcs_out)
{
    int n = nodes + 2;
    comm_local_world *w;
    assert_int_equal(comm_local_create(n, 30.0, &w), 0);
    harness_args *args = calloc((size_t)n, sizeof *args);
    void **argv = calloc((size_t)n, sizeof *argv);
    int *rcs = calloc((size_t)n, sizeof *rcs);
    assert_true(args && argv && rcs);
    for (int i = 0; i < n; i++) {
        args[i].p = p; args[i].src = src; args[i].sink = sink; args[i].res = res;
        argv[i] = &args[i];
    }
    assert_int_equal(comm_local_run(w, harness_body, argv, rcs), 0);
    int rc = rcs[0];
    if (err) snprintf(err, errlen, "%s", args[0].e.msg);
    if (getenv("SL_DEBUG"))
        for (int i = 0; i < n; i++) fprintf(stderr, "rank %d rc %d: %s\n", i, rcs[i], args[i].e.msg);
    if (rcs_out) memcpy(rcs_out, rcs, (size_t)n * sizeof *rcs);
    comm_local_destroy(w);
    free(args); free(argv); free(rcs);
    return rc;
}

/* A run source holding scene text (named test.scene in messages). */
static void text_source(run_source *s, const char *text)
{
    memset(s, 0, sizeof *s);
    s->text = text;
    s->len = strlen(text);
    snprintf(s->name, sizeof s->name, "test.scene");
}

#endif
