/* A parallel run: the frame loop of sort-first and sort-last rendering, written against the
 * communicator (net/comm.h) only, so it runs the same over TCP between hosts and over
 * net/comm_local between threads (which is how the unit tests run whole clusters).
 *
 * Ranks: RUN_MASTER (0) is the launcher: it sends the setup, plans the frames, receives the
 * finished frames and writes them through a sink.  RUN_COLLECTOR (1) assembles frames from
 * the pieces the render nodes stream to it (render/run/assemble.h) and hands each finished
 * frame, RLE encoded (plus zlib with run_params.zlib), to the master.  Ranks 2.. are render
 * nodes.  Every non-master rank calls run_worker(); the master calls run_master().  See
 * doc/architecture.md; doc/tracing.md for the stage times every stats line carries.
 *
 * Sort-first: the master cuts each frame into tasks with a load balancer (render/balance/),
 * sends each node its tasks (or, for on-demand strategies, hands tasks to whichever node
 * reports it is idle), and keeps several frames in flight.  Nodes render, RLE-encode and
 * stream each task to the collector as soon as it is done.  If a node dies, the tasks the
 * collector has not received from it are handed to the survivors, so every frame is still
 * written, bit-identical.
 *
 * Sort-last: each node holds only its kd-tree share of the data and renders the sub-image
 * of its screen bounding rectangle; the nodes composite (render/compose/) in visibility
 * order; the result goes to the collector.  A render node lost mid-run (dead, or silent past
 * a deadline from the measured frame times) has its share re-partitioned over the survivors
 * and the frame redone; a lost collector is replaced by the master; with compositing tasks a
 * death stops the run with an error naming it.  No frame is written wrong
 * (doc/sort-last.md, "Losing a node"). */
#ifndef MURAL_RENDER_RUN_RUN_H
#define MURAL_RENDER_RUN_RUN_H

#include <stddef.h>

#include "core/err.h"
#include "core/camera.h"
#include "core/image.h"
#include "net/comm.h"

#define RUN_MASTER     0
#define RUN_COLLECTOR  1
#define RUN_FIRST_NODE 2
#define RUN_TAG        1          /* every run-layer message; its first byte says which */
#define RUN_NAME_MAX   32
#define RUN_EMPTY_LIST 16         /* empty frames a run_result names */

enum { RUN_SORT_FIRST = 1, RUN_SORT_LAST = 2 };
enum { RUN_FAULT_STOP = 0, RUN_FAULT_TRUNC = 1, RUN_FAULT_SLOW = 2, RUN_FAULT_HANG = 3,
       RUN_FAULT_TRUNC_ALL = 4 };

typedef struct run_params {
    int    mode;                   /* RUN_SORT_FIRST or RUN_SORT_LAST */
    char   renderer[RUN_NAME_MAX]; /* "" = the scene's default (render/scene/job.h) */
    char   balance[RUN_NAME_MAX];  /* sort-first: static|dynamic|adaptive|reactive */
    char   compose[RUN_NAME_MAX];  /* sort-last: direct|bswap|tree */
    int    tile_w, tile_h;         /* sort-first tile size; 0 = from granularity */
    double granularity;            /* tiles per node; 0 = the strategy's default */
    int    in_flight;              /* frames in flight (sort-first; sort-last with
                                    * compositors), >= 1 */
    int    zlib;                   /* zlib level on pieces and frames, -1 = none */
    int    precision;              /* sort-last RGBAF wire precision: a PREC_* (core/prec.h), 0 = float */
    int    threads;                /* render threads per node, 0 = one per core */
    int    first, count;           /* frames [first, first + count); count 0 = whole path */
    int    compositors;            /* sort-last tree: C extra compositing ranks after the P
                                    * render nodes (ranks P+2 .. P+1+C), PVR's pipelined tree
                                    * with in_flight frames in flight; 0 = none */
    double timeout;                /* seconds without any progress before the run fails */
    int    orbit_set;              /* 1: use `orbit` instead of the scene's camera path */
    int    aa;                     /* supersampling n x n per pixel (core/aa.h), 0 or 1 = off.
                                    * Sort-first: each node renders its tiles at n x and
                                    * box-filters them before sending (render/scene/job.h).
                                    * Sort-last: the whole run works at n x (nodes render,
                                    * compositing, collecting) and the collector box-filters
                                    * the composited frame (doc/antialiasing.md) */
    camera_path orbit;
    /* Fault injection for tests: node rank `fail_rank`, at its `fail_after`-th task
     * (0 = never), stops dead (fail_mode 0) or sends that piece truncated (fail_mode 1).
     * Sort-last (a task is a frame): mode 0 stops dead, silently; mode 1 sends the frame's
     * piece to the collector truncated if the rank streams it (the compositing root), else
     * reports an injected error (M_ERROR) and stops.  Mode 2 (RUN_FAULT_SLOW), a straggler:
     * the rank sleeps fail_after milliseconds before every task (tile or frame) and works
     * correctly otherwise.  Mode 3 (RUN_FAULT_HANG): at its fail_after-th task the rank
     * goes silent while staying alive, for 3 x timeout (at most 60 s), then carries on.
     * Mode 4 (RUN_FAULT_TRUNC_ALL, sort-first only): every piece from the fail_after-th
     * task on is sent truncated, retries included. */
    int    fail_rank, fail_after, fail_mode;
    /* For measurements in one process (tests): render nodes take turns, one task at a time,
     * so per-task CPU times are not disturbed by nodes sharing cores.  Meaningless across
     * processes (each has its own lock). */
    int    exclusive;
    /* Measurement mode for shared machines: a node renders each task this many times and
     * reports the least CPU time (the output is the first render's).  0 or 1 = once. */
    int    measure_reps;
} run_params;

/* Where the nodes get the scene: a built-in name, or the text of a scene file (relative
 * data paths resolve against `dir`; data files must be readable at the same paths on every
 * host). */
typedef struct run_source {
    char        builtin[64];       /* "" when text is the scene file's */
    const char *text;              /* with a built-in: NULL, or scene lines applied to it
                                      (core/scene.h scene_apply) */
    size_t      len;
    char        name[256];         /* for messages (the file name) */
    char        dir[512];
} run_source;

/* What the master does with results.  Called on the master's thread. */
typedef struct run_sink {
    void *ud;
    /* A finished frame (RGBA8, flattened over the background).  Non-zero stops the run. */
    int  (*frame)(void *ud, int frame, const image *rgba8, mural_error *e);
    /* One JSON object per frame (no newline), for --stats: it starts {"frame": N, and has
     * "wall_s" (time since the previous frame reached the sink), "latency_s" (first task of
     * the frame out to the frame handed to the sink) and each task's stage seconds. */
    void (*stats)(void *ud, const char *json);
    /* Something the user should hear about (a node died and its work moved, ...). */
    void (*event)(void *ud, const char *text);
} run_sink;

/* Where the time went, for a timeline (--trace): one event per stage of a task, every rank's
 * times converted to the master's clock_now() (the offsets estimated from the stamps on the
 * workers' messages).  Stages: "render", "encode", "send", "wait", "composite", "collect"
 * (the collector taking in a piece), "finish" (the collector making the output frame),
 * "decode" and "deliver" (the master taking the frame and handing it to the sink), "plan"
 * (the master cutting a sort-first frame into tasks), "partition" (the sort-last kd tree at
 * start-up) and the master's "wait" for every worker to be ready. */
typedef struct run_trace_event {
    int         rank;             /* RUN_MASTER, RUN_COLLECTOR, a node or compositor */
    int         frame;            /* -1: none */
    const char *stage;            /* static string */
    double      t0, t1;           /* seconds, master clock */
} run_trace_event;

/* What the launcher adds to a sink (run_master_ex); any member may be NULL. */
typedef struct run_hooks {
    void *ud;
    /* Called on the master's thread at the end of the run, once per event, in any order;
     * when set, the run records every task's stage times. */
    void (*event)(void *ud, const run_trace_event *ev);
    /* Called instead of the sink's frame: like it, but it may take over the pixels (move
     * *im elsewhere and zero it; what is left in *im is freed after). */
    int  (*take_frame)(void *ud, int frame, image *im, mural_error *e);
} run_hooks;

typedef struct run_result {
    int    frames;        /* frames written */
    int    nodes_lost;
    double lb_mean;       /* mean per-frame load balance (CPU time, fastest / slowest) */
    double lb_min;
    double lb_dedicated;  /* mean LB the plans would have on dedicated nodes (sort-first) */
    double seconds;       /* wall time of the frame loop */
    double partition_s;   /* start-up: the sort-last partition (0 in sort-first) */
    double load_s;        /* start-up: the setup sent to every worker ready (scene loaded);
                             both are set before the first frame reaches the sink */
    unsigned long long bytes; /* bytes of pieces sent by the nodes */
    int    empty_frames;  /* frames whose every pixel is the background (job_frame_empty) */
    int    empty_first[RUN_EMPTY_LIST];  /* the lowest of their numbers, ascending */
} run_result;

void run_params_default(run_params *p);

/* Runs the whole job as the master (rank 0 of c; c must have at least 3 ranks).  Returns 0
 * when every frame was written.  Errors: MURAL_EINVAL (params), MURAL_EPEER (the collector
 * or, in sort-last, a node died that could not be recovered from; e names it),
 * MURAL_ETIMEDOUT, the nodes' errors (e has their text), the sink's.  On error the workers
 * are told to stop. */
int  run_master(comm *c, const run_params *p, const run_source *src, const run_sink *sink,
                run_result *res, mural_error *e);

/* run_master with the hooks h (NULL: as run_master). */
int  run_master_ex(comm *c, const run_params *p, const run_source *src, const run_sink *sink,
                   const run_hooks *h, run_result *res, mural_error *e);

/* The body of every other rank: waits for the setup, then works as collector (rank 1) or
 * render node until the master says stop.  0 on a clean stop. */
int  run_worker(comm *c, mural_error *e);

/* A whole run in one process: the master, the collector and nranks - 2 workers as threads
 * over net/comm_local (receive timeout `timeout` s), for the run tests, benchmarks and any
 * program that wants no daemons.  Returns the master's code (e gets its message), or
 * MURAL_ENOMEM / MURAL_ESYS / MURAL_EINVAL (nranks < 3) when the run could not start.
 * OUT: rcs (may be NULL; nranks entries) every rank's code. */
int  run_local(int nranks, double timeout, const run_params *p, const run_source *src,
               const run_sink *sink, run_result *res, mural_error *e, int *rcs);

/* Names accepted by the params (for --help and checks). */
int  run_check_params(const run_params *p, mural_error *e);
/* Checks that p fits a run with `render_nodes` render nodes (the communicator then needs
 * render_nodes + p->compositors + 2 ranks): compositors only with sort-last tree, 1..P-1 of
 * them, each getting K = ceil((P-1)/C) operations of the tree.  Errors: MURAL_EINVAL. */
int  run_check_layout(const run_params *p, int render_nodes, mural_error *e);

#endif
