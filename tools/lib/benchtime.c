/* Round-robin best-of timing for the benchmarks (tools/lib/benchtime.h). */
#include "tools/lib/benchtime.h"
#include "core/clock.h"

void bench_best_times(bench_job *jobs, int njobs, int rounds)
{
    for (int j = 0; j < njobs; j++) jobs[j].best = 1e30;
    for (int r = 0; r < rounds; r++)
        for (int j = 0; j < njobs; j++) {
            int calls = 0;
            double t0 = clock_now(), t;
            do { jobs[j].fn(jobs[j].ctx); calls++; t = clock_now() - t0; } while (t < 0.03);
            if (t / calls < jobs[j].best) jobs[j].best = t / calls;
        }
}

unsigned bench_rand(void)
{
    static unsigned long x = 2463534242u;
    x ^= (x << 13) & 0xffffffffu;
    x ^= x >> 17;
    x ^= (x << 5) & 0xffffffffu;
    return (unsigned)x;
}
