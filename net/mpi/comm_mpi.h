/* The communicator over MPI point-to-point (built only with `make MPI=1`, doc/mpi.md): rank r
 * of the communicator is rank r of an MPI communicator, a comm tag is the MPI tag, and a
 * COMM_ANY receive is an MPI_ANY_SOURCE probe.
 *
 * How the contract of net/comm.h is kept over MPI, which has neither receive timeouts nor
 * death notices:
 *  - Eager sends: the bytes are copied and posted with MPI_Isend; pending sends are tested
 *    (progressed) on every later call, so two ranks may both send before either receives.
 *  - Receives poll (MPI_Iprobe on any source and any tag, then MPI_Recv of that message),
 *    park messages of other tags in arrival order, and give up after the timeout
 *    (MURAL_ETIMEDOUT).  A waiting receive spins for 50 us, then yields the core between
 *    polls until 2 ms have passed without traffic, then sleeps in steps growing to 1 ms
 *    (50 us while its own sends are in flight), so an idle rank leaves the cores to the
 *    renderers.
 *  - Deaths: a rank that stops using its communicator says goodbye (an empty message with a
 *    reserved tag) to every other rank.  Its goodbye arrives after everything it sent (MPI
 *    does not let messages between a pair overtake), so a receive that would have to wait for
 *    a rank that said goodbye returns MURAL_EPEER, an any-source receive reports each such
 *    rank once, sends to it return MURAL_EPEER, and comm_peer_alive is 0.  A rank that
 *    crashes says nothing; under Open MPI its death ends the whole job (mpirun kills every
 *    rank), which is how an MPI job fails (doc/mpi.md, "When a rank fails").
 *  - Leaving: comm_mpi_goodbye says goodbye, then keeps receiving (and dropping) what others
 *    send and completing its own sends until every other rank has said goodbye too, so no
 *    send is left unmatched when the ranks reach MPI_Finalize.
 *
 * The caller initialises MPI (MPI_THREAD_FUNNELED is enough: only the thread that owns the
 * communicator calls MPI).  One communicator per MPI communicator at a time. */
#ifndef MURAL_NET_MPI_COMM_MPI_H
#define MURAL_NET_MPI_COMM_MPI_H

#include <mpi.h>

#include "net/comm.h"

#define COMM_MPI_BYE_TAG (COMM_TAG_MAX + 1)   /* reserved: the goodbye */

/* A communicator over a duplicate of `world` (collective over world: every rank calls it),
 * receive timeout `timeout` seconds (< 0 forever).  OUT: *out (comm_destroy).  Errors:
 * MURAL_EUNSUP (the MPI's MPI_TAG_UB is below COMM_MPI_BYE_TAG), MURAL_ENOMEM, MURAL_EIO
 * (an MPI call failed). */
int comm_mpi_create(MPI_Comm world, double timeout, comm **out);

/* Says goodbye (once) and waits, at most `limit` seconds (< 0 forever), until every other
 * rank has said goodbye and every send is complete; messages that arrive meanwhile are
 * dropped.  After it only comm_destroy may be called.  0, MURAL_ETIMEDOUT (some rank did not
 * say goodbye in time, or a send did not complete: the caller should MPI_Abort rather than
 * MPI_Finalize), MURAL_EIO.  comm_destroy calls it with a limit of 10 s if it was not called. */
int comm_mpi_goodbye(comm *c, double limit);

/* How many other ranks have said goodbye so far. */
int comm_mpi_gone(const comm *c);

#endif
