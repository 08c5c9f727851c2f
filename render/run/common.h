/* Internal pieces shared by the run layer's roles (render/run/). */
#ifndef MURAL_RENDER_RUN_COMMON_H
#define MURAL_RENDER_RUN_COMMON_H

#include <stddef.h>

#include "core/scene.h"
#include "core/volume.h"
#include "render/scene/meshshare.h"
#include "render/partition/partition.h"
#include "render/run/cache.h"
#include "render/run/proto.h"
#include "render/run/trace.h"

/* The scene a source names (built-in or parsed text), with the params' camera path
 * override applied, the camera fitted when the scene has no eye (render/scene/fit.h), and
 * the params' supersampling: sort-first sets scene.aa (the nodes' jobs filter each tile);
 * sort-last multiplies the image size by aa (the whole run works at n x and the collector
 * filters).  Errors: MURAL_ENOENT, the parser's, MURAL_EINVAL (bad orbit), MURAL_ERANGE
 * (supersampled frame too large), those of fit_scene_camera. */
int  run_load_scene(const run_source *src, const run_params *p, scene *s, mural_error *e);
/* The size of the frames the master receives: the scene's, divided by aa in sort-last. */
void run_out_size(const run_params *p, const scene *s, int *width, int *height);
/* A complete frame in renderer planes into output pixels, the one way the collector and a
 * master standing in for it finish frames: in sort-last with aa > 1 the composited N x frame
 * is box-filtered first (core/aa.h), then job_finish_move.  *full is finalised either way. */
int  run_finish_frame(const run_params *p, const scene *s, image *full, image *out,
                      mural_error *e);
/* Frames [first, first + count) the params select from the scene's path, clamped; OUT. */
void run_frame_range(const run_params *p, const scene *s, int *first, int *count);
/* 1 if the test knob (run_params.fail_rank, fail_after) injects a failure into the nth
 * task or frame (counting from 1) of rank `rank`. */
int  run_fail_here(const run_params *p, int rank, int nth);
/* The slow and hang knobs (RUN_FAULT_SLOW, RUN_FAULT_HANG): sleeps as they say before the
 * nth task or frame of rank `rank`; returns at once otherwise. */
void run_straggle(const run_params *p, int rank, int nth);
/* Image planes of the pieces nodes send for params/scene: IMG_RGBA8 or IMG_RGBAF. */
unsigned run_piece_planes(const run_params *p, const scene *s);
/* 1 if the nodes draw meshes inside a volume (the mixed renderer, render/volume/mixed.c). */
int  run_is_mixed(const run_params *p, const scene *s);
/* Receives one run message from src (or COMM_ANY) into *buf; like comm_recv. */
int  run_recv(comm *c, int src, void **buf, size_t *len, int *from);
/* The CPU seconds a node charges its work to: with one render thread the calling thread's
 * clock (exact, and unaffected by other nodes sharing the process in in-process runs); with
 * more, the process clock. */
double run_cpu_now(const run_params *p);

/* Roles. */
int  run_collector_main(comm *c, const run_params *p, const scene *s, mural_error *e);
/* k: the data kept between runs (render/run/cache.h), or NULL. */
int  run_node_sf(comm *c, const run_params *p, const scene *s, run_cache *k, mural_error *e);
int  run_node_sl(comm *c, const run_params *p, const scene *s, run_cache *k, mural_error *e);
/* A sort-last compositing task (ranks P+2 .. P+1+C with run_params.compositors = C). */
int  run_comp_sl(comm *c, const run_params *p, const scene *s, mural_error *e);

/* Sort-last helpers shared by render nodes and compositing tasks (sl_common.c). */
struct comp_params;
/* Waits up to `timeout` s for a message of `want` from the master.  0 with *buf (mem_free
 * it); 1: M_QUIT came instead; else an error. */
int  run_sl_wait_master(comm *c, double timeout, int want, void **buf, size_t *len,
                        mural_error *e);
/* 1 if the master said stop or is gone (checked without waiting). */
int  run_sl_master_quit(comm *c);
/* The visibility order of the kd tree's leaves for frame f of s (volume grid info; NULL:
 * the tree is in world coordinates, a tetrahedral scene's). */
void run_sl_frame_order(const part_tree *t, const volume *info, const scene *s, int f,
                        int *order);
/* Checks run_params.compositors against P render nodes: 0, or sort-last tree with
 * 1 <= C <= P - 1 and every compositor getting operations.  Errors: MURAL_EINVAL. */
int  run_sl_compositors_check(const run_params *p, int P, mural_error *e);
/* The pipeline's parameters for P render nodes (root: the rank of the top operation). */
void run_sl_pipe_params(const run_params *p, const scene *s, int P, int is_volume,
                        struct comp_params *cp);
/* A sort-last worker's start: M_READY (scene bytes it holds, triangles) to the master, then
 * waits for M_SLGO.  0: go; 1: the master said stop; else an error (told to the master when
 * the master could not be reached; the text in e).  b is scratch. */
int  run_sl_ready_go(comm *c, const run_params *p, wire_buf *b, int64_t bytes, int64_t tris,
                     mural_error *e);
/* After the nth frame of the range failed with rc: tells the master (M_ERROR), unless the
 * test knob injected a silent death there. */
void run_sl_frame_failed(comm *c, const run_params *p, int nth, int rc, mural_error *e);
/* The communicator of parent ranks 2 .. 2 + ranks - 1 (sub rank i = parent rank 2 + i),
 * with the run's timeout, stoppable: a receive that waits also watches for the master's
 * M_QUIT on c; when it comes the receive fails with MURAL_ECLOSED and *stopped is set to 1
 * (the run is over: stop cleanly).  Errors: as comm_sub_create, MURAL_ENOMEM. */
int  run_sl_sub_create(comm *c, int ranks, const run_params *p, int *stopped, comm **sub,
                       mural_error *e);
/* run_sl_sub_create over the parent ranks map[0..ranks) with tags shifted by tag_offset;
 * with a stash (may be NULL) a receive that waits also keeps the master's M_SLREPART there
 * and then fails with MURAL_ECLOSED, *stopped left alone (this epoch is over). */
struct run_sl_stash;
int  run_sl_sub_create_map(comm *c, const int *map, int ranks, int tag_offset,
                           const run_params *p, int *stopped, struct run_sl_stash *stash,
                           comm **sub, mural_error *e);

/* Sort-last recovery on a render node (sl_epoch.c, doc/sort-last.md "Losing a node").  A
 * lost render node makes the master re-partition over the survivors: M_SLREPART (int32
 * epoch, int32 frame to redo from, int32 collector rank, int32 n, n x int32 rank: leaf i is
 * rank[i]; then the partition as in M_SLPART); each survivor loads its new share, reports
 * M_READY with the epoch appended, and on M_SLGO renders again from that frame. */
typedef struct run_sl_stash { void *buf; size_t len; } run_sl_stash;
typedef struct run_sl_repart {
    int epoch, resume, collector, n;   /* collector: where the frames go (1, or 0 the master) */
    int rank[PART_MAX_PARTS];
} run_sl_repart;
/* Reads the master's messages without waiting: QUIT (or the master gone) returns 1; an
 * M_SLREPART is kept in *st (the newest; it replaces an older one) and 2 returned while one is
 * held; others are dropped; 0 otherwise. */
int  run_sl_poll_master(comm *c, run_sl_stash *st);
/* Waits up to timeout s for the master: 0 with *buf of type `want` (mem_free it; want 0:
 * none wanted), 1 QUIT or the master gone, 2 an M_SLREPART (in *st); or an error. */
int  run_sl_await_master(comm *c, double timeout, int want, void **buf, size_t *len,
                         run_sl_stash *st, mural_error *e);
/* M_READY of epoch `epoch`, then waits for M_SLGO: 0 go, 1 stop, 2 re-partitioned again. */
int  run_sl_ready_epoch(comm *c, const run_params *p, wire_buf *b, int epoch, int64_t bytes,
                        int64_t tris, run_sl_stash *st, mural_error *e);
/* Reads the header of the M_SLREPART held in *st into *h; *r is left at its partition (it
 * points into st->buf).  Errors: MURAL_EPROTO. */
int  run_sl_repart_open(const run_sl_stash *st, run_sl_repart *h, wire_reader *r,
                        mural_error *e);
void run_sl_stash_clear(run_sl_stash *st);
/* The tag offset of epoch `epoch`'s nodes' communicator for a run that began with P0 render
 * nodes: each epoch its own tags, so nothing left over from the last one is taken. */
int  run_sl_epoch_tag(int P0, int epoch);

/* The master's shared state for one run. */
typedef struct run_master_ctx {
    comm             *c;
    const run_params *p;
    const run_sink   *sink;
    const run_hooks  *hooks;          /* may be NULL */
    run_result       *res;
    scene             s;
    int               first, count;   /* frame range */
    int               nranks;
    int               P, C;           /* render nodes (ranks 2..P+1), compositing tasks */
    unsigned char    *alive;          /* per rank */
    double            last_progress;  /* clock_now() of the last useful message */
    run_trace         tr;             /* clock offsets; events when tracing */
    double            last_delivered; /* clock_now() the last frame reached the sink */
    int               collector_lost_ok; /* the mode goes on without the collector: its
                                        * death is passed to the mode's died() */
    mural_error      *e;
} run_master_ctx;

/* The master's side of one finished frame (run_master_frame): the collector's stamps on its
 * clock (finish start, finish end, encode end, sent) and the master's times. */
typedef struct run_frame_times {
    double coll[4];
    double recvd, decoded, delivered;  /* master clock: received, decoded, sink returned */
    double interval;                   /* since the previous frame was delivered */
} run_frame_times;

int  run_master_sf(run_master_ctx *m);
/* Sort-last before the workers are ready: the kd tree sent to every node as M_SLPART; for a
 * volume scene from the brick grid (read slab by slab), for a mesh scene from the vertex
 * histogram on a cell grid (render/scene/meshshare.h, streamed). */
int  run_master_sl_setup(run_master_ctx *m);
/* Appends the sort-last partition for P render nodes (M_SLPART's payload) to w. */
int  run_master_sl_part(run_master_ctx *m, int P, wire_buf *w);
int  run_master_sl(run_master_ctx *m);

/* Sort-last kd trees on the wire (sl_part.c): packs t after the type byte already in b;
 * unpacks and checks a tree of exactly `parts` leaves with volume boxes inside dim (dim
 * NULL: a world-space tree of a tetrahedral scene, boxes and needs all zero) (a
 * well-formed binary tree whose children follow their parent, leaves 0..parts-1 once
 * each).  OUT: *t (part_tree_fini).  Errors: MURAL_EPROTO, MURAL_ENOMEM. */
int  run_sl_pack_tree(wire_buf *b, const part_tree *t);
int  run_sl_unpack_tree(wire_reader *r, int parts, const int dim[3], part_tree *t,
                        mural_error *e);
/* Mesh partitions (M_SLPART of a mesh scene): the cell grid (f64 lo[3], hi[3], i32 n[3])
 * then the tree over its cells, as above with dim = the grid's cells.  Unpacking checks the
 * grid (ms_grid_check) and the tree.  Errors: as for trees. */
int  run_sl_pack_mesh_part(wire_buf *b, const ms_grid *g, const part_tree *t);
int  run_sl_unpack_mesh_part(wire_reader *r, int parts, ms_grid *g, part_tree *t,
                             mural_error *e);
/* Tags of sort-last compositing on the run's communicator start here (net/comm_sub.h). */
#define RUN_SL_TAG_BASE 64
/* Frames cycle through this many disjoint compositing tag ranges. */
#define RUN_SL_TAG_RANGES 4
/* One step of a master's receive loop.  Returns 1 with a run message: *buf (mem_free it),
 * a reader *r after its type byte, *type and *from.  Returns 0 when nothing came within the
 * poll interval, or when a rank died: then *dead is that node's rank (-1 otherwise).
 * Returns a negative error, with the text in m->e, when there has been no progress for
 * p->timeout seconds (`written` frames so far, for the message), the collector died, or a
 * receive failed. */
int  run_master_poll(run_master_ctx *m, int written, void **buf, wire_reader *r, int *type,
                     int *from, int *dead);
/* What a mode's frame loop does with one turn's outcome: a living peer found dead, or a
 * message (the payload reader after the type byte).  x is the mode's state. */
typedef struct run_mode_ops {
    int (*died)(void *x, int rank);
    int (*handle)(void *x, int type, wire_reader *r, int from);
    /* 1 if the living rank holds work the run is waiting for: named in the no-progress
     * timeout's message ("waiting for node 3"). */
    int (*owes)(void *x, int rank);
} run_mode_ops;
/* One turn of a mode's frame loop: run_master_poll, then ops->died for a living peer found
 * dead or ops->handle for a message (freed after).  0, or the poll's or the callback's
 * error. */
int  run_master_turn(run_master_ctx *m, int written, const run_mode_ops *ops, void *x);
/* Notes frame f in m's result (run_result.empty_frames, empty_first) when every pixel of the
 * finished RGBA8 frame is the background (job_frame_empty). */
void run_master_note_empty(run_master_ctx *m, int f, const image *rgba8);
/* Decodes an M_FRAME payload (after the type) and hands it to the sink.  OUT: *frame, *ft
 * (may be NULL). */
int  run_master_frame(run_master_ctx *m, wire_reader *r, int *frame, run_frame_times *ft);
/* Appends the frame-level stage fields of ft to a stats line being built in js (at *k, room
 * cap): "collector": {...}, "master": {...}. */
void run_stats_frame_times(const run_master_ctx *m, const run_frame_times *ft, char *js,
                           size_t *k, size_t cap);
/* Turns an M_ERROR from rank `from` into the run's error. */
int  run_master_node_error(run_master_ctx *m, wire_reader *r, int from);
/* Tells the sink about something. */
void run_event(run_master_ctx *m, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#endif
