/* Clocks and stage timers.
 *
 * clock_now(): monotonic seconds (CLOCK_MONOTONIC), for intervals and timeouts.
 * clock_thread_cpu(): CPU seconds used by the calling thread (CLOCK_THREAD_CPUTIME_ID), and
 * clock_process_cpu() for the whole process: the load-balance figures use CPU time, because
 * parallel runs on one machine share its cores and wall time says little.
 * A stage_timers block accumulates wall and CPU time per named stage (render, encode, send...)
 * for the per-frame statistics; one block per thread, no locking. */
#ifndef MURAL_CORE_CLOCK_H
#define MURAL_CORE_CLOCK_H

double clock_now(void);
double clock_thread_cpu(void);
double clock_process_cpu(void);
void   clock_sleep(double seconds);

#define STAGE_MAX 12

typedef struct stage_timers {
    int         n;                    /* stages in use */
    const char *name[STAGE_MAX];      /* static strings */
    double      wall[STAGE_MAX];      /* accumulated seconds */
    double      cpu[STAGE_MAX];
    double      t0_wall, t0_cpu;      /* start of the running stage */
    int         running;              /* index of the running stage, -1 if none */
} stage_timers;

void stage_init(stage_timers *st);
/* Starts stage `name` (ends the running one first); returns its index or -1 if full. */
int  stage_begin(stage_timers *st, const char *name);
void stage_end(stage_timers *st);
/* Seconds accumulated in stage `name` (0 if unknown). */
double stage_wall(const stage_timers *st, const char *name);
double stage_cpu(const stage_timers *st, const char *name);

#endif
