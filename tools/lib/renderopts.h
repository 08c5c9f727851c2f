/* The options of a render run, shared by the launchers that drive one as its master: `mural
 * render` (over the virtual machine) and `mural-mpi` (under mpirun, doc/mpi.md).  One parser
 * for the run's options, the help lines that describe them, and the master's side of the run
 * (frames to writer threads, stats lines once their frame is written, the trace, progress,
 * the closing summary), so both launchers take the same options and write the same files. */
#ifndef MURAL_TOOLS_LIB_RENDEROPTS_H
#define MURAL_TOOLS_LIB_RENDEROPTS_H

#include <stdio.h>

#include "net/comm.h"
#include "render/run/run.h"
#include "tools/lib/sceneopts.h"

/* What a render launcher was asked for. */
typedef struct render_opts {
    run_params  p;
    const char *hostfile, *secret, *scene, *out, *stats, *trace;
    const char *program;            /* "mural" or "mural-mpi", for the stats lines */
    long        nodes;              /* 0: the slots of the hosts that are up */
    long        min_nodes;          /* mural: 0, any one host up is enough */
    int         quiet, verbose, discard, png_level;
    double      t_launch;           /* clock_now() at start, for the start-up time */
    char        started[40];        /* UTC time at start (stats lines) */
    char        hosts_json[2048];   /* the run's hosts as a JSON array for the stats lines,
                                       set by the launcher ("" : unknown) */
    char        hb[1024], sb[1024];
    scene_opts  so;                 /* scene lines: --size, --eye, ..., --set, volume knobs */
    char        why[160];           /* render_option: what a bad value should have been */
} render_opts;

/* Fills *o with the defaults (run_params_default, PNG level 1, t_launch now). */
void render_opts_init(render_opts *o);

/* One option with its value; 0, or 1 when the value is bad (what was expected in o->why, or
 * ""), 2 when the option is unknown. */
int  render_option(render_opts *o, const char *a, const char *val);

/* Parses argv[first..] into *o (filled by render_opts_init and the launcher's own defaults)
 * and checks them; `prog` starts every message, `usage` prints the help for --help.
 * -1: go on; else the exit status to end with (0 after --help, 2 bad usage). */
int  render_parse(render_opts *o, int argc, char **argv, int first, const char *prog,
                  void (*usage)(FILE *));

/* The help lines of the options render_parse takes but --hostfile, --secret and --nodes
 * (each launcher says how it places its tasks). */
void render_options_help(FILE *f);

/* The progress line on stderr ("\rframe 3/36  4.2 fps  ETA 8 s", a newline after the last
 * frame); t0 is clock_now() when the frames started.  Callers print it only when stderr is
 * a terminal and --quiet was not given. */
void render_progress(int done, int total, double t0);

/* The summary's load-balance line, which depends on where the tasks run (the launcher's). */
typedef void (*render_balance_fn)(void *ud, const run_params *p, const run_result *res, int nodes);

/* Drives the run as its master (rank 0 of c), writes the frames, stats and trace as asked
 * and prints the summary (then balance(), if not NULL).  0 all frames written, else 1. */
int  render_drive(const render_opts *o, comm *c, const run_source *src, render_balance_fn balance,
                  void *balance_ud);

/* "frames 3, 4, 7" (at most RUN_EMPTY_LIST numbers, then ", ...") into buf, for the warning
 * about empty frames every render program prints. */
void render_empty_list(const int *frames, int n, char *buf, size_t cap);

/* Applies the scene lines of the options (--size, --eye, --center, --up, --fov, --set and the
 * volume knobs --step/--ert/--skip/--brick/--reference/--preint, in the order given) to the
 * scene of *src: appended to a scene file's text (the knobs then apply to its last volume),
 * or carried with a built-in's name (tools/lib/sceneopts.h; *text, what to mem_free, is
 * replaced) and checks the result parses.  0; else the exit status (2), the reason printed
 * after prog. */
int  render_scene_knobs(const render_opts *o, run_source *src, char **text, const char *prog);

#endif
