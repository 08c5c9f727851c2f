/* Internal to render/compose/: the piece wire format, the blend operators and the helpers
 * every strategy shares (accumulator reshaping, sending and receiving pieces, gathering
 * the final frame at the root). */
#ifndef MURAL_RENDER_COMPOSE_COMPOSE_INT_H
#define MURAL_RENDER_COMPOSE_COMPOSE_INT_H

#include "render/compose/compose.h"

#include <stddef.h>

/* Planes an operator works on: RGBA8|DEPTH or RGBAF; 0 for an unknown operator. */
unsigned comp_planes(int op);

img_rect comp_rect_union(img_rect a, img_rect b);
int      comp_rect_inside(img_rect inner, img_rect outer);  /* empty inner: 1 */

/* Reallocates acc to cover exactly r (keeping the pixels inside r, clearing the rest);
 * an empty r leaves acc zeroed.  Errors: MURAL_ENOMEM (acc unchanged). */
int  comp_acc_reshape(image *acc, img_rect r, unsigned planes);

/* Blends piece into acc where they overlap (acc must cover the piece for a full blend):
 * piece_in_front says which one is nearer in visibility order (used by COMP_OVER; depth
 * ties follow img_depth_wins, which ignores it).  Returns pixels touched. */
long comp_blend(image *acc, const image *piece, int op, int piece_in_front);

/* acc := (acc restricted to keep) grown to hold piece, then piece blended in.  Errors:
 * MURAL_ENOMEM. */
int  comp_merge(image *acc, const image *piece, img_rect keep, int op, int piece_in_front,
                comp_stats *st);

/* Wire form of the part of acc inside r (empty if they do not meet), for operator op, with
 * codec COMP_WIRE_RLE or COMP_WIRE_RAW.  OUT: *buf (mem_alloc'd), *len.  Errors:
 * MURAL_ENOMEM. */
int  comp_piece_encode(const image *acc, img_rect r, int op, int codec, void **buf,
                       size_t *len);
/* comp_piece_encode at wire precision prec (comp_params.precision): COMP_OVER pieces at
 * PREC_HALF or PREC_U8 travel as runs of reduced-precision pixels (piece.c); anything else
 * as comp_piece_encode.  Errors: MURAL_ENOMEM, MURAL_EINVAL (unknown prec). */
int  comp_piece_encode_prec(const image *acc, img_rect r, int op, int codec, int prec,
                            void **buf, size_t *len);
/* Puts an encoded piece (*buf, *len from the two above) through the zlib stage at `level`
 * (1..9; 0 or an empty piece: unchanged) and marks its codec COMP_WIRE_ZLIB, replacing
 * *buf (the old one is freed), but only if that makes it smaller; else *buf is unchanged.
 * Errors: MURAL_ENOMEM (*buf unchanged, still the caller's). */
int  comp_piece_compress(void **buf, size_t *len, int level);
/* Parses a piece sent by rank `from`, plain or compressed: checks magic, operator, planes,
 * that its rectangle lies inside `allowed`, that compressed pixels inflate to no more than
 * the rectangle can need, and that the length is exact.  OUT: *out (zeroed for an empty
 * piece).  Errors: MURAL_EPROTO, MURAL_ETRUNC, MURAL_ERANGE, MURAL_ENOMEM. */
int  comp_piece_decode(const void *buf, size_t len, int op, img_rect allowed, int from,
                       image *out, mural_error *e);

/* Encodes the part of acc inside r with p's operator, codec, precision and zlib level and
 * sends it. */
int  comp_send_piece(comm *c, int dest, int tag, const image *acc, img_rect r,
                     const comp_params *p);
/* Receives one piece from src (COMM_ANY allowed) and decodes it.  OUT: *out, *from (on
 * MURAL_EPEER the dead rank, -1 on other receive errors). */
int  comp_recv_piece(comm *c, int src, int tag, int op, img_rect allowed, image *out,
                     int *from, mural_error *e);

/* Final step of every strategy: rank r holds the finished pixels of regions[r] (disjoint
 * rectangles, possibly empty) in acc; each sends them to p->root, which assembles *out.
 * Uses tag `tag`. */
int  comp_gather(comm *c, const comp_params *p, const image *acc, const img_rect *regions,
                 int tag, image *out, comp_stats *st, mural_error *e);

/* The compositing tree of tree.c and pipe.c.  Leaves 0..R-1 are visibility positions,
 * inner nodes R..2R-2 are operations (front child `left` over back child `right`);
 * exec[n] is the rank that produces node n's image: the render rank for a leaf; for an
 * operation, the rank of its leftmost leaf (no compositors) or compositor R + i/K for the
 * i-th operation in post-order (K operations per compositing task). */
typedef struct comp_tplan {
    int  R, nodes, npost, root_node;
    int *left, *right, *lo, *parent, *post, *exec;
} comp_tplan;

/* Builds the tree for p over P ranks.  Errors: MURAL_EINVAL (too few compositors for
 * ops_per_task), MURAL_ENOMEM. */
int  comp_tplan_init(comp_tplan *t, const comp_params *p, int P, mural_error *e);
void comp_tplan_fini(comp_tplan *t);
/* The leaf (visibility position) of a render rank, -1 for a compositor. */
int  comp_tplan_leaf_of(const comp_tplan *t, int rank);

/* The visibility position of each render rank: pos[order[i]] = i.  pos has n entries. */
void comp_positions(const comp_params *p, int n, int *pos);

#endif
