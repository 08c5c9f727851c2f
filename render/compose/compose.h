/* Sort-last image compositing: every rank holds a sub-image covering only its screen
 * bounding rectangle; a strategy combines them, through net/comm.h only, into one full
 * frame at the root rank.  One strategy per file (direct.c, bswap.c, tree.c) behind the
 * table in select.c, IceT style.
 *
 * Operators (doc/sort-last.md):
 *  - COMP_DEPTH, opaque meshes: planes RGBA8 + DEPTH; per pixel the fragment with the
 *    smallest depth wins; a depth of 1.0 (or more, or NaN) is empty and never wins.  Ties
 *    go to the smaller colour (img_depth_wins, core/image.h), a rule that ignores the
 *    order, so the result is bit-identical to comp_reference whatever the strategy, the
 *    order and the message timing, and to one node rendering everything.
 *  - COMP_OVER, volumes: planes RGBAF premultiplied; pieces combined front to back in
 *    params.order with `over`: c = c_front + (1 - a_front) * c_back.  Strategies group the
 *    pieces differently, so results differ from comp_reference by float rounding only.
 *
 * Pieces travel as sub-images of their bounding rectangle, active-pixel RLE encoded
 * (core/rle.h) or as raw big-endian planes, optionally at reduced precision and optionally
 * behind the zlib stage (see piece.c); every received piece is checked (magic, operator,
 * codec, rectangle inside the region the receiver expects, the inflated size against the
 * most the rectangle can need, exact length, the whole RLE stream) and a bad one fails the
 * call with MURAL_EPROTO or MURAL_ETRUNC without touching the output.
 *
 * Threads: comp_run is called by every rank of the communicator at once (each on the
 * thread that owns its comm), with equal params; it is reentrant. */
#ifndef MURAL_RENDER_COMPOSE_COMPOSE_H
#define MURAL_RENDER_COMPOSE_COMPOSE_H

#include <stdint.h>

#include "core/err.h"
#include "core/image.h"
#include "net/comm.h"

enum { COMP_DEPTH = 1, COMP_OVER = 2 };                /* operators */
enum { COMP_DIRECT = 1, COMP_BSWAP = 2, COMP_TREE = 3 }; /* strategy ids */

/* Capability bits of a strategy. */
#define COMP_CAP_DEPTH       1u   /* handles COMP_DEPTH */
#define COMP_CAP_OVER        2u   /* handles COMP_OVER */
#define COMP_CAP_ANY_P       4u   /* any number of ranks, not only powers of two */
#define COMP_CAP_COMPOSITORS 8u   /* can use separate compositing ranks */

/* A call uses tags tag .. tag + COMP_TAG_SPAN(P) - 1; give consecutive frames disjoint
 * ranges so their messages cannot mix. */
#define COMP_TAG_SPAN(P) (2 * (P) + 8)

typedef struct comp_params {
    int        op;              /* COMP_DEPTH or COMP_OVER */
    int        width, height;   /* the full frame */
    int        root;            /* rank that receives the final frame */
    const int *order;           /* the render ranks front to back (a permutation of
                                 * 0..R-1); NULL: rank order */
    int        tag;             /* first tag of this call, 0..COMM_TAG_MAX - span */
    int        compositors;     /* tree: the last `compositors` ranks only composite (their
                                 * input is ignored); R = size - compositors render ranks.
                                 * 0 for the other strategies. */
    int        ops_per_task;    /* tree with compositors: K operations per compositing task
                                 * (0: spread the R-1 operations evenly over them) */
    int        wire;            /* how pieces travel: COMP_WIRE_RLE (0, the default) or
                                 * COMP_WIRE_RAW; receivers accept either */
    int        precision;       /* COMP_OVER pieces on the wire: 0 or PREC_FLOAT (the
                                 * default, exact), PREC_HALF or PREC_U8 (core/prec.h): each
                                 * piece's pixels are rounded to it, active pixels only, so
                                 * pieces shrink to 1/2 or 1/4; ignored for COMP_DEPTH */
    int        zlib;            /* 0 (the default): pieces travel as encoded above; 1..9:
                                 * each non-empty piece's encoded pixels also go through
                                 * the zlib stage (core/zstage.h) at that level, and are
                                 * sent so whenever that makes them smaller; receivers
                                 * accept either whatever their own setting */
} comp_params;

enum { COMP_WIRE_RLE = 0, COMP_WIRE_RAW = 1 };
/* On the wire only: a COMP_OVER piece at reduced precision has codec COMP_WIRE_PREC | prec. */
#define COMP_WIRE_PREC 0x100
/* On the wire only: a piece whose pixels went through the zlib stage has codec bit
 * COMP_WIRE_ZLIB set on top of the codec its inflated pixels are in. */
#define COMP_WIRE_ZLIB 0x10000

typedef struct comp_stats {
    uint64_t bytes_sent;        /* payload bytes this rank sent during the call */
    uint64_t msgs_sent;
    uint64_t pixels_blended;    /* pixels this rank combined */
    double   seconds;           /* wall time of the call on this rank */
} comp_stats;

/* A strategy's entry: composite `in` (this rank's sub-image; width 0 = nothing to add)
 * into `out` at params->root.  Called through comp_run, which has checked the arguments. */
typedef int (*comp_entry)(comm *c, const comp_params *p, const image *in, image *out,
                          comp_stats *st, mural_error *e);

typedef struct comp_strategy {
    int         id;
    const char *name;           /* "direct", "bswap", "tree" */
    unsigned    caps;           /* COMP_CAP_* */
    comp_entry  entry;
} comp_strategy;

/* The strategies: count, by index (NULL past the end), by id or name (NULL if unknown). */
int                  comp_strategy_count(void);
const comp_strategy *comp_strategy_at(int i);
const comp_strategy *comp_strategy_get(int id);
const comp_strategy *comp_strategy_find(const char *name);

/* Composites across every rank of c with strategy s.  in: this rank's sub-image placed by
 * its x,y inside the frame, with the operator's planes (RGBA8|DEPTH or RGBAF); a zeroed
 * image (width 0) contributes nothing.  OUT: at the root, *out is a new full frame
 * (width x height at 0,0, the operator's planes; image_fini it); at other ranks and on
 * any error *out is zeroed.  OUT: *st (may be NULL).  Errors: MURAL_EINVAL (bad params,
 * operator or planes not supported, sub-image outside the frame), MURAL_EPROTO /
 * MURAL_ETRUNC (a malformed piece arrived; e names the sender), MURAL_EPEER /
 * MURAL_ETIMEDOUT (from comm), MURAL_ENOMEM. */
int  comp_run(const comp_strategy *s, comm *c, const comp_params *p, const image *in,
              image *out, comp_stats *st, mural_error *e);

/* The serial reference: composites n pieces (pieces[r] from rank r; zeroed ones are
 * empty) with the operator and order of p into a new full frame *out, in one pass front to
 * back.  Used by tests and by single-process runs.  Errors: MURAL_EINVAL, MURAL_ENOMEM. */
int  comp_reference(const comp_params *p, const image *pieces, int n, image *out);

/* ---- the pipelined tree: several frames in flight (PVR) ----
 *
 * The tree of comp_run's "tree" strategy with separate compositing ranks (compositors >= 1),
 * run as a pipeline: render ranks hand in frame after frame, compositors composite frame
 * after frame, the root collects frame after frame, each at its own pace.  Flow is
 * token-driven: an image of frame f goes from producer to consumer only after the consumer
 * has sent a token for f; a consumer starts with `depth` tokens and sends the next one each
 * time it takes an image, so at most `depth` frames are in flight on every edge and a fast
 * renderer runs at most depth frames ahead of a slow compositor.  Every rank calls its
 * role's functions for frames 0, 1, 2, ... in order (comp_pipe_roles says which); one call
 * handles one frame.  The pipeline uses tags p->tag .. p->tag + COMP_PIPE_TAG_SPAN(P) - 1
 * for its whole life. */
typedef struct comp_pipe comp_pipe;

#define COMP_PIPE_TAG_SPAN(P) (4 * (P) + 4)
#define COMP_PIPE_MAX_DEPTH   64
#define COMP_ROLE_RENDER  1u    /* call comp_pipe_submit for every frame */
#define COMP_ROLE_COMPOSE 2u    /* call comp_pipe_compose for every frame */
#define COMP_ROLE_ROOT    4u    /* call comp_pipe_collect for every frame */

/* Collective: every rank of c creates its end with the same p (compositors >= 1; p->order
 * is copied) and depth (1..COMP_PIPE_MAX_DEPTH), which sends the first tokens.  OUT: *out.
 * Errors: MURAL_EINVAL, MURAL_ENOMEM, comm errors. */
int  comp_pipe_create(comm *c, const comp_params *p, int depth, comp_pipe **out,
                      mural_error *e);
/* COMP_ROLE_* bits of this rank. */
unsigned comp_pipe_roles(const comp_pipe *pp);
/* Render rank: hands in its sub-image of `frame` (the next frame number in order; in as
 * for comp_run).  Waits for the consumer's token.  Errors: MURAL_EINVAL (wrong role or
 * frame), MURAL_ETIMEDOUT (no token: the consumer is depth frames behind), comm errors. */
int  comp_pipe_submit(comp_pipe *pp, int frame, const image *in, mural_error *e);
/* Compositing rank: runs its operations of `frame`, with `order` the frame's visibility
 * order of the render ranks front to back (a permutation of 0..R-1), or NULL for the order
 * given at creation.  The tree keeps its creation shape; at each operation the child whose
 * leaves come first in `order` is the front, so `order` must keep every subtree's leaves
 * consecutive: with the identity order at creation the tree is the kd tree of
 * render/partition over P = R leaves (floor(k/2) leaves on the low side), and part_order's
 * orders qualify.  Errors: MURAL_EINVAL (order not a permutation or splitting a subtree),
 * else as comp_run's. */
int  comp_pipe_compose(comp_pipe *pp, int frame, const int *order, mural_error *e);
/* The rank of c's size `size` that executes the top operation of the tree comp_pipe_create
 * builds for p (p->compositors >= 1; -1 if p does not make a valid tree): make it p->root
 * to have the frame collected where it is finished, with no extra hop. */
int  comp_pipe_top_rank(const comp_params *p, int size);
/* Root: the finished `frame` into a new full frame *out (image_fini it).  Errors: as
 * comp_run's; *out is zeroed on error. */
int  comp_pipe_collect(comp_pipe *pp, int frame, image *out, mural_error *e);
/* Frees this rank's end (tokens still queued are the communicator's).  Accepts NULL. */
void comp_pipe_destroy(comp_pipe *pp);

#endif
