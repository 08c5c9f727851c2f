/* mural-bench-mpi: message-layer figures under MPI, run as `mpirun -n 2 mural-bench-mpi`:
 * round trip of 8 B and 1 KiB messages and bandwidth for 64 KiB .. 64 MiB messages (the sizes
 * of mural-bench-net, which measures the task library), for plain MPI_Send/MPI_Recv and for
 * Mural's communicator over MPI (net/mpi/comm_mpi.h: a copy per send, polled receives) in
 * alternating rounds, best of each kept.  Not a test: it prints figures and the ratio.
 * Usage: mpirun -n 2 mural-bench-mpi [--quick] [--kv]   (--kv: "KEY VALUE" lines for scripts) */
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tools/lib/opts.h"
#include "core/clock.h"
#include "core/mem.h"
#include "net/mpi/comm_mpi.h"

static const size_t bw_sizes[] = { 64u << 10, 1u << 20, 16u << 20, 64u << 20 };
#define NBW 4
#define NM (2 + NBW)
static int quick;

static int reps_for(size_t size)
{
    size_t budget = quick ? (64u << 20) : (512u << 20);
    int r = (int)(budget / size);
    return r < 4 ? 4 : r > 2000 ? 2000 : r;
}

/* One round over plain MPI; rank 0 gets the figures in res (seconds, bytes/s). */
static void raw_round(int me, char *buf, double *res)
{
    size_t sizes[2] = { 8, 1024 };
    int peer = 1 - me, n = quick ? 500 : 2000;
    for (int s = 0; s < 2; s++) {
        MPI_Barrier(MPI_COMM_WORLD);
        double t0 = clock_now();
        for (int i = 0; i < n; i++) {
            if (me == 0) {
                MPI_Send(buf, (int)sizes[s], MPI_BYTE, peer, 1, MPI_COMM_WORLD);
                MPI_Recv(buf, (int)sizes[s], MPI_BYTE, peer, 1, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            } else {
                MPI_Recv(buf, (int)sizes[s], MPI_BYTE, peer, 1, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
                MPI_Send(buf, (int)sizes[s], MPI_BYTE, peer, 1, MPI_COMM_WORLD);
            }
        }
        res[s] = (clock_now() - t0) / n;
    }
    for (int s = 0; s < NBW; s++) {
        int r = reps_for(bw_sizes[s]);
        MPI_Barrier(MPI_COMM_WORLD);
        double t0 = clock_now();
        char k = 0;
        for (int i = 0; i < r; i++) {
            if (me == 0) MPI_Send(buf, (int)bw_sizes[s], MPI_BYTE, peer, 2, MPI_COMM_WORLD);
            else MPI_Recv(buf, (int)bw_sizes[s], MPI_BYTE, peer, 2, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        }
        if (me == 0) MPI_Recv(&k, 1, MPI_BYTE, peer, 3, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        else MPI_Send(&k, 1, MPI_BYTE, peer, 3, MPI_COMM_WORLD);
        res[2 + s] = (double)bw_sizes[s] * r / (clock_now() - t0);
    }
}

/* The same round through comm_mpi (a received message is a new buffer, freed at once, as the
 * run layer does). -1 on a communicator error. */
static int comm_round(comm *c, int me, char *buf, double *res)
{
    size_t sizes[2] = { 8, 1024 };
    int peer = 1 - me, n = quick ? 500 : 2000;
    void *m;
    size_t len;
    for (int s = 0; s < 2; s++) {
        MPI_Barrier(MPI_COMM_WORLD);
        double t0 = clock_now();
        for (int i = 0; i < n; i++) {
            if (me == 0 && comm_send(c, peer, 1, buf, sizes[s])) return -1;
            if (comm_recv(c, peer, 1, &m, &len, NULL)) return -1;
            mem_free(m);
            if (me == 1 && comm_send(c, peer, 1, buf, sizes[s])) return -1;
        }
        res[s] = (clock_now() - t0) / n;
    }
    for (int s = 0; s < NBW; s++) {
        int r = reps_for(bw_sizes[s]);
        MPI_Barrier(MPI_COMM_WORLD);
        double t0 = clock_now();
        for (int i = 0; i < r; i++) {
            if (me == 0) {
                if (comm_send(c, peer, 2, buf, bw_sizes[s])) return -1;
            } else {
                if (comm_recv(c, peer, 2, &m, &len, NULL)) return -1;
                mem_free(m);
            }
        }
        if (me == 0) {
            if (comm_recv(c, peer, 3, &m, &len, NULL)) return -1;
            mem_free(m);
        } else if (comm_send(c, peer, 3, "k", 1)) {
            return -1;
        }
        res[2 + s] = (double)bw_sizes[s] * r / (clock_now() - t0);
    }
    return 0;
}

int main(int argc, char **argv)
{
    opt_keep_heap();   /* freed frame and message buffers stay in the heap */
    int provided, me = 0, p = 0, kv = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &me);
    MPI_Comm_size(MPI_COMM_WORLD, &p);
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--quick")) quick = 1;
        else if (!strcmp(argv[i], "--kv")) kv = 1;
    }
    if (p != 2) {       /* e.g. started by scripts/bench.sh without mpirun: nothing to do */
        if (me == 0) printf("mural-bench-mpi: runs on 2 ranks (mpirun -n 2; scripts/bench-mpi.sh)\n");
        MPI_Finalize();
        return p == 1 ? 0 : 2;
    }
    char *buf = calloc(1, 64u << 20);
    comm *c = NULL;
    if (!buf || comm_mpi_create(MPI_COMM_WORLD, 120.0, &c) != 0) MPI_Abort(MPI_COMM_WORLD, 1);
    memset(buf, 1, 64u << 20);           /* pre-fault */
    double raw[NM], com[NM], braw[NM], bcom[NM];
    for (int i = 0; i < NM; i++) braw[i] = bcom[i] = i < 2 ? 1e9 : 0;
    int rounds = quick ? 2 : 5, ok = 1;
    for (int k = 0; k < rounds && ok; k++) {
        raw_round(me, buf, raw);
        ok = comm_round(c, me, buf, com) == 0;
        for (int i = 0; i < NM && ok; i++) {
            if (i < 2) { if (raw[i] < braw[i]) braw[i] = raw[i]; if (com[i] < bcom[i]) bcom[i] = com[i]; }
            else { if (raw[i] > braw[i]) braw[i] = raw[i]; if (com[i] > bcom[i]) bcom[i] = com[i]; }
        }
    }
    if (!ok) {
        fprintf(stderr, "mural-bench-mpi rank %d: communicator failed\n", me);
        MPI_Abort(MPI_COMM_WORLD, 1);
    }
    comm_mpi_goodbye(c, 30);
    comm_destroy(c);
    if (me == 0) {
        printf("mural-bench-mpi%s: rank to rank, plain MPI_Send/MPI_Recv against comm_mpi\n"
               "  (best of %d alternating rounds each)\n", quick ? " --quick" : "", rounds);
        printf("  %-22s %12s %12s %8s\n", "measure", "MPI", "comm_mpi", "ratio");
        const char *rn[2] = { "round trip 8 B", "round trip 1 KiB" };
        for (int s = 0; s < 2; s++)
            printf("  %-22s %9.1f us %9.1f us %7.2fx\n", rn[s], braw[s] * 1e6, bcom[s] * 1e6,
                   bcom[s] / braw[s]);
        for (int s = 0; s < NBW; s++) {
            char name[40];
            snprintf(name, sizeof name, "bandwidth %zu KiB", bw_sizes[s] >> 10);
            printf("  %-22s %7.0f MB/s %7.0f MB/s %7.2fx\n", name, braw[2 + s] / 1e6,
                   bcom[2 + s] / 1e6, bcom[2 + s] / braw[2 + s]);
        }
        if (kv) {
            const char *who[2] = { "mpi", "comm_mpi" };
            for (int w = 0; w < 2; w++) {
                double *r = w ? bcom : braw;
                printf("%s rtt8 %.2f\n%s rtt1k %.2f\n", who[w], r[0] * 1e6, who[w], r[1] * 1e6);
                for (int s = 0; s < NBW; s++) printf("%s bw%zu %.0f\n", who[w], bw_sizes[s] >> 10, r[2 + s] / 1e6);
            }
        }
    }
    free(buf);
    MPI_Finalize();
    return 0;
}
