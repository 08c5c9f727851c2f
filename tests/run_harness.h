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

/* One rank's arguments, for drivers that run their own rank bodies over comm_local. */
typedef struct harness_args {
    const run_params *p;
    const run_source *src;
    const run_sink   *sink;
    run_result       *res;
    mural_error       e;
} harness_args;

/* Runs `nodes` render nodes plus master and collector (render/run/run.h run_local); returns
 * the master's code.  OUT: err gets the master's message; rcs_out (may be NULL, nodes + 2
 * entries) every rank's code.  SL_DEBUG in the environment prints each rank's code. */
static int harness_run(int nodes, const run_params *p, const run_source *src,
                       const run_sink *sink, run_result *res, char *err, size_t errlen,
                       int *rcs_out)
{
    int n = nodes + 2;
    int *rcs = calloc((size_t)n, sizeof *rcs);
    assert_true(rcs != NULL);
    mural_error e = { 0, "" };
    int rc = run_local(n, 30.0, p, src, sink, res, &e, rcs);
    if (err) snprintf(err, errlen, "%s", e.msg);
    if (getenv("SL_DEBUG"))
        for (int i = 0; i < n; i++) fprintf(stderr, "rank %d rc %d\n", i, rcs[i]);
    if (rcs_out) memcpy(rcs_out, rcs, (size_t)n * sizeof *rcs);
    free(rcs);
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
