/* Sort-last image compositing: every rank holds a sub-image covering only its screen
 * bounding rectangle; a strategy combines them, through net/comm.h only, into one full
 * frame at the root rank.  One strategy per file (direct.c, bswap.c, tree.c) behind the
 * table in select.c, IceT style.
 *
 * Operators (doc/sort-last.md):
 *  - COMP_DEPTH, opaque meshes: planes RGBA8 + DEPTH; per pixel the fragment with the
 *    smallest depth wins; a depth of 1.0 (or more, or NaN) is empty and never wins.  Ties
 *    go to the piece that comes first in the visibility order (params.order; by default
 *    rank order, i.e. the lower rank), so the result is deterministic and bit-identical
 *    to comp_reference whatever the strategy and the message timing.
 *  - COMP_OVER, volumes: planes RGBAF premultiplied; pieces combined front to back in
 *    params.order with `over`: c = c_front + (1 - a_front) * c_back.  Strategies group the
 *    pieces differently, so results differ from comp_reference by float rounding only.
 *
 * Pieces travel as sub-images of their bounding rectangle (raw planes, big-endian; see
 * piece.c); every received piece is checked (magic, operator, planes, rectangle inside
 * the region the receiver expects, exact length) and a bad one fails the call with
 * MURAL_EPROTO or MURAL_ETRUNC without touching the output.
 *
 * Threads: comp_run is called by every rank of the communicator at once (each on the
 * thread that owns its comm), with equal params; it is reentrant. */
#ifndef MURAL_RENDER_COMPOSE_H
#define MURAL_RENDER_COMPOSE_H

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
} comp_params;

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

#endif
