/* A communicator over a subset of another communicator's ranks: sub rank i is parent rank
 * map[i], and every tag is shifted by a fixed offset on the parent, so a group of ranks
 * (the render nodes of a sort-last run, parent ranks 2..) can run a render/ strategy among
 * themselves (comp_run) while other traffic (the run layer's RUN_TAG messages) flows on the
 * same parent without the two mixing.
 *
 * Semantics are the parent's (net/comm.h): eager sends, per-pair FIFO per tag, MURAL_EPEER
 * for a dead source.  An any-source receive waits only for members: a message with the
 * shifted tag from a non-member is dropped, and the death of a non-member is passed over
 * (on the parent that notice counts as reported, so a parent any-source receive will not
 * see it again; receives naming that rank still get MURAL_EPEER).  The sub communicator
 * has its own timeout (initially the parent's) and byte counts; what it sends is added to
 * the parent's counts as well, so the parent's totals stay "everything sent".
 *
 * The sub communicator is used by the thread that owns the parent, and must be destroyed
 * before the parent. */
#ifndef MURAL_NET_COMM_SUB_H
#define MURAL_NET_COMM_SUB_H

#include "net/comm.h"

/* Makes the sub communicator of the n parent ranks map[0..n) (distinct, in range; the
 * caller's own parent rank must be one of them) with tags shifted by tag_offset >= 0: sub
 * tag t is parent tag t + tag_offset, so sub tags run 0..COMM_TAG_MAX - tag_offset.
 * OUT: *out (comm_destroy it).  Errors: MURAL_EINVAL (bad map, caller not a member, bad
 * offset), MURAL_ENOMEM. */
int comm_sub_create(comm *parent, const int *map, int n, int tag_offset, comm **out);

/* The parent rank of sub rank r, or -1 if r is out of range (or c is not a sub comm). */
int comm_sub_parent_rank(const comm *c, int r);

#endif
