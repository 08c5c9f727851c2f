/* mural-node: the task murald starts for every collector and render node of a run.  It joins
 * the session (net/task.h), receives its rank table from the launcher, and runs the run
 * layer's worker (render/run/run.h) until the launcher says stop.  Errors go to stderr, which
 * murald forwards to the launcher line by line. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "core/log.h"
#include "net/comm_vm.h"
#include "net/task.h"
#include "render/run/run.h"
#include "tools/lib/exitcodes.h"
#include "render/session/node.h"
#include "tools/lib/opts.h"


int main(int argc, char **argv)
{
    opt_keep_heap();   /* freed frame and message buffers stay in the heap */
    int verbose = 0, session = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            printf("usage: mural-node [-v] [--session]\n"
                   "Started by murald for `mural render`; not meant to be run by hand.\n"
                   "It joins the session named by its MURAL_* environment, takes its rank, and\n"
                   "works as collector or render node until the launcher says stop.\n"
                   "  -v          say which rank and pid this task is (mural render --verbose)\n"
                   "  --session   stay up between renders, keeping the data, and take the\n"
                   "              commands of `mural session` (doc/session.md)\n"
                   "  --version   print the version\n"
                   EXIT_CODES_HELP);
            return 0;
        }
        if (!strcmp(argv[i], "--version")) { opt_version("mural-node"); return 0; }
        if (!strcmp(argv[i], "-v")) { verbose = 1; continue; }
        if (!strcmp(argv[i], "--session")) { session = 1; continue; }
        fprintf(stderr, "mural-node: unknown option %s (see --help)\n", argv[i]);
        return 2;
    }
    vm *ses;
    mural_error ae = { 0, "" };
    int rc = vm_attach(&ses, &ae);
    if (rc) {
        fprintf(stderr, "mural-node: cannot join a session: %s\n", err_text(&ae, rc));
        return 1;
    }
    char prefix[64];
    snprintf(prefix, sizeof prefix, "mural-node t%d", vm_mytid(ses));
    log_set_prefix(prefix);
    mural_error e = { 0, "" };
    if (session) {                 /* the action loop of a session (render/session/node.h) */
        rc = sess_node_main(ses, &e);
        if (rc) fprintf(stderr, "mural-node: %s\n", err_text(&e, rc));
        vm_exit(ses);
        return rc ? 1 : 0;
    }
    comm *c = NULL;
    rc = comm_vm_accept(ses, MURAL_RANKS_TAG, 60.0, &c);
    if (rc) {
        fprintf(stderr, "mural-node: no rank table from the launcher: %s\n", err_str(rc));
    } else {
        if (verbose)
            fprintf(stderr, "mural-node: rank %d pid %ld %s\n", comm_rank(c), (long)getpid(),
                    comm_rank(c) == RUN_COLLECTOR ? "collector" : "render");
        rc = run_worker(c, &e);
        if (rc) fprintf(stderr, "mural-node rank %d: %s\n", comm_rank(c), err_text(&e, rc));
        comm_destroy(c);
    }
    vm_exit(ses);
    return rc ? 1 : 0;
}
