/* The exit statuses of every Mural program (doc/exit-codes.md), and the lines every --help
 * ends with.  One table, so a script can tell "the cluster is down" (3) from "the scene is
 * wrong" (2) whichever program it ran. */
#ifndef MURAL_TOOLS_LIB_EXITCODES_H
#define MURAL_TOOLS_LIB_EXITCODES_H

enum {
    EXIT_DONE    = 0,   /* all done (mural-imgdiff: the images agree) */
    EXIT_FAILED  = 1,   /* the work failed: a data file, rendering, writing, a node lost
                           (mural-imgdiff: the images differ; murald: cannot start) */
    EXIT_USAGE   = 2,   /* bad usage or bad input, found before any work: options, values,
                           a scene, hostfile or secret that is missing or malformed, an
                           output path or pattern that cannot be used */
    EXIT_CLUSTER = 3    /* cannot reach the cluster: no daemon of the hostfile answers, or
                           the hosts that are up offer too few slots */
};

#define EXIT_CODES_HELP \
    "exit status (the same in every mural program, doc/exit-codes.md):\n" \
    "  0 done\n" \
    "  1 the work failed: loading data, rendering, writing, a node lost (mural-imgdiff:\n" \
    "    the images differ; murald: cannot start)\n" \
    "  2 bad usage or bad input, found before any work: an option or value, a scene,\n" \
    "    hostfile or secret missing or malformed, an output name that cannot be used\n" \
    "  3 cannot reach the cluster: no daemon of the hostfile answers, too few slots\n"

#endif
