/* The collector's frame assembler: pieces of frames arrive in any order, from any node, for
 * several frames in flight; a frame is handed out only when every one of its expected pieces
 * has arrived, so a frame is either complete and correct or reported missing.
 *
 * For each frame the caller first declares its layout: a list of piece rectangles, numbered
 * 0..n-1, that tile the frame exactly (no gap, no overlap: checked).  Pieces then arrive as
 * sub-images (core/image.h: x,y give the frame position) with their number.  A piece whose
 * rectangle differs from the declared one, or whose planes are missing, is rejected and the
 * frame is left untouched; a second copy of a piece already received (a tile redone after a
 * node died may arrive twice) is ignored and counted.  Single-threaded. */
#ifndef MURAL_RENDER_RUN_ASSEMBLE_H
#define MURAL_RENDER_RUN_ASSEMBLE_H

#include "core/err.h"
#include "core/image.h"

typedef struct collector collector;

/* A collector for width x height frames with the given planes, holding at most max_frames
 * frames in flight.  Errors: MURAL_ERANGE, MURAL_EINVAL, MURAL_ENOMEM. */
int  collect_create(int width, int height, unsigned planes, int max_frames, collector **out);
void collect_destroy(collector *c);    /* accepts NULL */

/* Declares frame `frame` (any int >= 0, not yet declared or already taken) with n pieces.
 * Errors: MURAL_ELIMIT (max_frames in flight), MURAL_EINVAL (rects do not tile the frame
 * exactly: the message names the first bad piece), MURAL_ENOMEM. */
int  collect_begin(collector *c, int frame, const img_rect *rects, int n, mural_error *e);

/* Adds piece `piece` of `frame`.  Returns 0 when stored, 1 when it was a duplicate (ignored).
 * Errors: MURAL_ENOENT (frame not declared), MURAL_EINVAL (bad piece number, rectangle or
 * planes: frame untouched). */
int  collect_add(collector *c, int frame, int piece, const image *im, mural_error *e);

/* 1 if every piece of frame has arrived, 0 if not, MURAL_ENOENT if not declared. */
int  collect_complete(const collector *c, int frame);
/* Pieces still missing for frame (their numbers into missing[], at most cap); returns the
 * count, or MURAL_ENOENT. */
int  collect_missing(const collector *c, int frame, int *missing, int cap);

/* Moves a complete frame into *out (caller finalises it) and forgets the frame.  Errors:
 * MURAL_ENOENT, MURAL_EAGAIN (not complete yet). */
int  collect_take(collector *c, int frame, image *out);
/* Forgets a frame without taking it (e.g. the run is aborted).  0 or MURAL_ENOENT. */
int  collect_drop(collector *c, int frame);

/* Counters since creation. */
typedef struct collect_stats { long pieces, duplicates, rejected, frames; } collect_stats;
collect_stats collect_get_stats(const collector *c);

/* Checks that rects[0..n) tile a width x height frame exactly.  0, or MURAL_EINVAL with the
 * first offending piece named in e.  Used by collect_begin and by the tile planners. */
int  collect_check_tiling(int width, int height, const img_rect *rects, int n, mural_error *e);

#endif
