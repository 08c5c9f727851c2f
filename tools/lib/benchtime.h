/* Timing for the benchmarks (tools/bench/): jobs timed round-robin, so a baseline and the
 * code compared with it see the same machine load. */
#ifndef MURAL_TOOLS_LIB_BENCHTIME_H
#define MURAL_TOOLS_LIB_BENCHTIME_H

typedef void (*bench_fn)(void *ctx);
typedef struct bench_job {
    bench_fn fn;
    void    *ctx;
    double   best;       /* OUT: best seconds per call */
} bench_job;

/* Times every job round-robin for `rounds` rounds, each measurement at least 30 ms long
 * (the job called as often as that takes), and keeps each job's best seconds per call. */
void bench_best_times(bench_job *jobs, int njobs, int rounds);

/* A xorshift32 stream (one per process, fixed seed) for repeatable benchmark inputs. */
unsigned bench_rand(void);

#endif
