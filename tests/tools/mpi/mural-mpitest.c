/* The communicator contract (net/comm.h) over MPI (net/mpi/comm_mpi.h), run by
 * tests/integration/mpi.sh as `mpirun -n 4 mural-mpitest`: per-pair FIFO within a tag and
 * selective receive by tag, byte and message counts, eager sends (two ranks send 8 MiB to
 * each other before either receives), any-source receives, receive timeouts, argument checks,
 * and the goodbye as a death notice (messages sent before it are still received; then
 * MURAL_EPEER naming the rank, reported once to an any-source receive; sends refused; the
 * peer not alive).  Every rank counts its failed checks; rank 0 prints them and the exit
 * status is 1 if any rank had one. */
#include <mpi.h>
#include <stdio.h>
#include <string.h>

#include "core/clock.h"
#include "core/err.h"
#include "core/mem.h"
#include "net/mpi/comm_mpi.h"

static int fails;

#define CHECK(cond) do { if (!(cond)) { fails++; \
    fprintf(stderr, "mpitest rank %d: check failed at line %d: %s\n", me, __LINE__, #cond); } } while (0)

/* 50 numbered messages to the next rank, tags alternating 1 and 2; the previous rank's are
 * received all tag 1 first, then tag 2, each in order. */
static void ring(comm *c, int me, int p)
{
    int next = (me + 1) % p, prev = (me + p - 1) % p;
    for (int i = 0; i < 50; i++) {
        int v = me * 1000 + i;
        CHECK(comm_send(c, next, i % 2 ? 2 : 1, &v, sizeof v) == 0);
    }
    for (int t = 1; t <= 2; t++)
        for (int i = t == 1 ? 0 : 1; i < 50; i += 2) {
            int v = -1, from = -1;
            CHECK(comm_recv_exact(c, prev, t, &v, sizeof v, &from) == 0);
            CHECK(from == prev && v == prev * 1000 + i);
        }
    CHECK(comm_bytes_sent(c) == 50 * sizeof(int) && comm_msgs_sent(c) == 50);
    CHECK(c->bytes_recv == 50 * sizeof(int) && c->msgs_recv == 50);
}

/* Ranks 0 and 1 both send 8 MiB and an empty message before receiving. */
static void exchange(comm *c, int me)
{
    if (me > 1) return;
    size_t n = 8u << 20;
    unsigned char *out = mem_alloc(n);
    CHECK(out != NULL);
    if (!out) return;
    for (size_t i = 0; i < n; i++) out[i] = (unsigned char)(i * 7 + (size_t)me);
    CHECK(comm_send(c, 1 - me, 3, out, n) == 0);
    CHECK(comm_send(c, 1 - me, 4, NULL, 0) == 0);
    memset(out, 0, n);                       /* eager: the bytes were copied */
    void *in;
    size_t len;
    int from = -1;
    CHECK(comm_recv(c, 1 - me, 3, &in, &len, &from) == 0);
    CHECK(len == n && from == 1 - me);
    int same = in != NULL;
    for (size_t i = 0; same && i < n; i++) same = ((unsigned char *)in)[i] == (unsigned char)(i * 7 + (size_t)(1 - me));
    CHECK(same);
    mem_free(in);
    CHECK(comm_recv(c, 1 - me, 4, &in, &len, &from) == 0);
    CHECK(in == NULL && len == 0);
    mem_free(out);
}

/* Rank 0 takes one message from every other rank with COMM_ANY. */
static void gather(comm *c, int me, int p)
{
    if (me != 0) {
        int v = me * me;
        CHECK(comm_send(c, 0, 7, &v, sizeof v) == 0);
        return;
    }
    int seen[64] = { 0 }, rc;
    for (int k = 1; k < p; k++) {
        int v = -1, from = -1;
        rc = comm_recv_exact(c, COMM_ANY, 7, &v, sizeof v, &from);
        if (rc) fprintf(stderr, "gather: %s from %d\n", err_str(rc), from);
        CHECK(rc == 0);
        CHECK(from > 0 && from < p && from < 64 && !seen[from] && v == from * from);
        if (from > 0 && from < 64) seen[from] = 1;
    }
}

/* Timeouts and argument checks, on rank 0. */
static void limits(comm *c, int me, int p)
{
    if (me != 0) return;
    void *b;
    size_t len;
    comm_set_timeout(c, 0.3);
    double t0 = clock_now();
    CHECK(comm_recv(c, 1, 9, &b, &len, NULL) == MURAL_ETIMEDOUT);
    double dt = clock_now() - t0;
    CHECK(dt >= 0.29 && dt < 5);
    comm_set_timeout(c, 0);
    t0 = clock_now();
    CHECK(comm_recv(c, COMM_ANY, 9, &b, &len, NULL) == MURAL_ETIMEDOUT);
    CHECK(clock_now() - t0 < 1);
    comm_set_timeout(c, 10);
    int v = 1;
    CHECK(comm_send(c, 0, 1, &v, sizeof v) == MURAL_EINVAL);
    CHECK(comm_send(c, p, 1, &v, sizeof v) == MURAL_EINVAL);
    CHECK(comm_send(c, 1, COMM_TAG_MAX + 1, &v, sizeof v) == MURAL_EINVAL);
    CHECK(comm_recv(c, 0, 1, &b, &len, NULL) == MURAL_EINVAL);
    CHECK(comm_recv(c, 1, -2, &b, &len, NULL) == MURAL_EINVAL);
}

/* The last rank sends a final message and leaves; rank 0 sees the message, then the death;
 * the others wait for rank 0's word before they leave (so its any-source receive sees only
 * the last rank's goodbye). */
static void leave(comm *c, int me, int p)
{
    int last = p - 1;
    if (me == last) {                /* only once rank 0 is ready: else its any-source
                                      * receives above could (rightly) report our goodbye */
        char go = 0;
        CHECK(comm_recv_exact(c, 0, 15, &go, 1, NULL) == 0);
        CHECK(comm_send(c, 0, 11, "last", 4) == 0);
        return;
    }
    if (me != 0) {
        char ok = 0;
        CHECK(comm_recv_exact(c, 0, 14, &ok, 1, NULL) == 0);
        return;
    }
    CHECK(comm_send(c, last, 15, "g", 1) == 0);
    char word[4];
    int from = -1;
    CHECK(comm_recv_exact(c, last, 11, word, 4, &from) == 0 && !memcmp(word, "last", 4));
    void *b;
    size_t len;
    CHECK(comm_recv(c, last, 12, &b, &len, &from) == MURAL_EPEER && from == last);
    CHECK(!comm_peer_alive(c, last) && comm_peer_alive(c, 1));
    CHECK(comm_send(c, last, 1, "x", 1) == MURAL_EPEER);
    comm_set_timeout(c, 1.0);
    from = -1;
    CHECK(comm_recv(c, COMM_ANY, 13, &b, &len, &from) == MURAL_EPEER && from == last);
    CHECK(comm_recv(c, COMM_ANY, 13, &b, &len, &from) == MURAL_ETIMEDOUT);   /* told once */
    for (int r = 1; r < last; r++) CHECK(comm_send(c, r, 14, "k", 1) == 0);
}

int main(int argc, char **argv)
{
    int provided, me = 0, p = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &me);
    MPI_Comm_size(MPI_COMM_WORLD, &p);
    comm *c = NULL;
    int rc = comm_mpi_create(MPI_COMM_WORLD, 10.0, &c);
    CHECK(rc == 0);
    if (rc == 0 && p >= 3) {
        CHECK(comm_rank(c) == me && comm_size(c) == p);
        ring(c, me, p);
        exchange(c, me);
        gather(c, me, p);
        limits(c, me, p);
        leave(c, me, p);
        CHECK(comm_mpi_goodbye(c, 30) == 0);
        CHECK(comm_mpi_gone(c) == p - 1);
    } else if (p < 3) {
        CHECK(!"needs at least 3 ranks");
    }
    comm_destroy(c);
    int total = 0;
    MPI_Allreduce(&fails, &total, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    if (me == 0) printf("mpitest: %d ranks, %d failed checks\n", p, total);
    MPI_Finalize();
    return total ? 1 : 0;
}
