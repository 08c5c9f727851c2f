/* The sort-last master's frame-loop state (sl_master.c), shared with its recovery from a
 * lost render node (sl_recover.c).  Internal to render/run/. */
#ifndef MURAL_RENDER_RUN_SL_MASTER_H
#define MURAL_RENDER_RUN_SL_MASTER_H

#include "render/run/common.h"

typedef struct sl_done {             /* one node's report of one frame */
    int    have;
    double t[7];                     /* its stamps (sl_node.c frame()), the node's clock */
    double render_cpu, compose_cpu;
    long long bytes, data_bytes, pixels;
} sl_done;

typedef struct sl {
    run_master_ctx *m;
    int             P, W;        /* render nodes; workers reporting frames (P + compositors) */
    sl_done       **rec;         /* per frame of the range: W reports (slot = rank - 2), NULL
                                  * until one comes */
    int            *ndone;       /* per frame: reports in */
    int            *expect;      /* per frame: reports to wait for (W, fewer after a loss) */
    unsigned char  *written;     /* per frame */
    run_frame_times *ft;         /* per frame, once written */
    int            *last_done;   /* per rank: last frame reported done, -1 none */
    unsigned char  *complained;  /* per rank: reported a MURAL_EPEER of its own */
    int             declared, nwritten, emitted;
    int             fail_frame;  /* >= 0: a node died during this frame */
    double          fail_until;  /* then: frames before it may still come until this time */
    char            fail_text[200];
    double          grace_until; /* > 0: a peer error is pending */
    int             grace_code;
    char            grace_text[400];
    wire_buf        b;
    /* recovery (sl_recover.c): epoch 0 is the start; each lost render node begins the next,
     * over the survivors, redoing frames from `resume` (an index into the range) */
    int             epoch, resume;
    int             nready;      /* survivors still to report M_READY for this epoch */
    int            *ready_epoch; /* per rank: the last epoch it reported ready for */
    unsigned char  *member;      /* per rank: renders in this epoch */
    /* hung nodes (sl_recover.c): the intervals between written frames, and a ping out */
    double         *intervals;   /* per written frame */
    int             nint;
    double          last_written; /* clock_now() of the last frame written (or loss) */
    double          ping_until;  /* > 0: the M_SLPING's answers are due by then */
    int             ping_id;
    unsigned char  *ponged;      /* per rank: answered the ping out */
    /* the collector lost (sl_collect.c): the master assembles the frames itself */
    struct collector *own;       /* non-NULL from then on */
} sl;

/* Emits the stats lines of every frame, in order, that is written and fully reported. */
void run_sl_try_emit(sl *x);

/* Recovery from a lost render node (sl_recover.c). */
/* 1 if the run can go on without render node `dead`: no compositing tasks, some render node
 * left. */
int  run_sl_can_recover(const sl *x, int dead);
/* Begins the next epoch after render node `dead` (already marked dead) was lost: a new
 * partition over the survivors, sent to each as M_SLREPART with the frame to redo from (the
 * first frame not written); their reports from then on count only once they are ready again.
 * Errors: the partition's; a survivor that cannot be reached shows up as lost later. */
int  run_sl_recover_begin(sl *x, int dead);
/* An M_READY of the current epoch from `from` (reader after the type); once every survivor
 * is ready: M_SLGO to each, and the frames before the redone ones stop waiting for the lost
 * nodes' reports.  Stale ones are ignored.  0 or an error. */
int  run_sl_recover_ready(sl *x, wire_reader *r, int from);
/* 1 if rank `from`'s report of range index i counts: before the redone frames always (it is
 * true), from there on only once `from` is ready in the current epoch. */
int  run_sl_report_counts(const sl *x, int from, int i);
/* The collector died: without compositing tasks the master takes its place (the nodes are
 * told in a new epoch, with the same nodes, to send it their frames) and the frames it had
 * not delivered are redone; with them the run stops ("the collector (rank 1) died"). */
int  run_sl_collector_lost(sl *x);
/* An M_PIECE sent to the master after it took the collector's place; the frame is assembled
 * and finished as the collector would (render/run/assemble.h, job_finish_move) and written. */
int  run_sl_own_piece(sl *x, wire_reader *r, int from);
void run_sl_own_fini(sl *x);
/* A frame was written `interval` s after the one before. */
void run_sl_frame_written(sl *x, double interval);
/* The deadline for a stalled run, from measured frame times: max(SL_HANG_FACTOR x the median
 * interval between written frames, SL_HANG_FLOOR) seconds; < 0 before SL_HANG_SAMPLES. */
#define SL_HANG_FACTOR  10.0
#define SL_HANG_FLOOR   2.0
#define SL_HANG_SAMPLES 3
double run_sl_hang_deadline(const sl *x);
/* Called every turn of the frame loop: when no frame was written for the deadline, pings
 * every render node of the epoch (M_SLPING); those that have not answered one deadline
 * later (stopped, hung) are taken for lost and recovered from as if dead.  0 or an error. */
int  run_sl_hang_check(sl *x);
/* An M_SLPONG from `from`. */
void run_sl_pong(sl *x, wire_reader *r, int from);

#endif
