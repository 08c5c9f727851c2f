/* The communicator over the task library (net/task.h): rank r is task tids[r], messages go
 * by direct task-to-task TCP.  This is what runs render/ strategies across hosts.
 *
 * Deaths come from the task library's notify (VM_NOTIFY_EXIT on every rank, registered at
 * creation), so a receive waiting for a rank that died returns MURAL_EPEER instead of
 * hanging, and an any-source receive reports each death once (net/comm.h).  Messages that
 * arrive for other tags while a receive waits are kept, in order, for later receives.
 *
 * One communicator per session (the task library is single-threaded); every call from the
 * thread that uses the session. */
#ifndef MURAL_NET_COMM_VM_H
#define MURAL_NET_COMM_VM_H

#include "net/comm.h"
#include "net/task.h"

#define COMM_VM_NOTIFY_TAG 0x3ffffff0   /* reserved tag for death notices */

/* A communicator of n ranks over session ses (which must outlive it), this process being
 * rank `rank` (tids[rank] must be vm_mytid(ses)).  timeout: seconds a recv may wait (< 0 forever).  OUT: *out (comm_destroy).
 * Errors: MURAL_EINVAL, MURAL_ENOMEM, the task library's (notify registration). */
int comm_vm_create(vm *ses, const int *tids, int n, int rank, double timeout, comm **out);

/* As comm_vm_create, for one of several communicators made one after another over the same
 * tasks (a session's renders, render/session/): every tag travels as tag + epoch *
 * COMM_VM_EPOCH_SPAN, and a message of any other epoch (a late one of an earlier
 * communicator) is dropped on arrival instead of being taken for this one's.  Tags must
 * then stay below COMM_VM_EPOCH_SPAN.  epoch 1..COMM_VM_EPOCH_MAX (0: comm_vm_create). */
#define COMM_VM_EPOCH_SPAN (1 << 20)
#define COMM_VM_EPOCH_MAX  1000
int comm_vm_create_epoch(vm *ses, const int *tids, int n, int rank, double timeout, int epoch,
                         comm **out);

/* Launcher side of setting one up: sends the rank table (tag `tag`) to every tids[r], r >= 1;
 * each of them calls comm_vm_accept with the same tag.  rank 0 is the caller. */
int comm_vm_share(vm *ses, const int *tids, int n, int tag);
/* Task side: waits up to timeout for the table from the launcher, finds its own rank and
 * creates the communicator.  Errors: MURAL_ETIMEDOUT, MURAL_EPROTO, as comm_vm_create. */
int comm_vm_accept(vm *ses, int tag, double timeout, comm **out);

#endif
