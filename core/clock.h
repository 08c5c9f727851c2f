/* Clocks and stage timers.
 *
 * clock_now(): monotonic seconds (CLOCK_MONOTONIC), for intervals and timeouts.
 * clock_thread_cpu(): CPU seconds used by the calling thread (CLOCK_THREAD_CPUTIME_ID), and
 * clock_process_cpu() for the whole process: the load-balance figures use CPU time, because
 * parallel runs on one machine share its cores and wall time says little.
 * A phase_timers block accumulates wall and CPU time per named stage (render, encode, send...)
 * for the per-frame statistics; one block per thread, no locking. */
#ifndef MURAL_CORE_CLOCK_H
#define MURAL_CORE_CLOCK_H

double clock_now(void);
double clock_thread_cpu(void);
double clock_process_cpu(void);
void   clock_sleep(double seconds);

#define STAGE_MAX 12

typedef struct phase_timers {
    int         n;                    /* stages in use */
    const char *name[STAGE_MAX];      /* static strings */
    double      wall[STAGE_MAX];      /* accumulated seconds */
    double      cpu[STAGE_MAX];
    double      t0_wall, t0_cpu;      /* start of the running stage */
    int         running;              /* index of the running stage, -1 if none */
} phase_timers;

void phase_init(phase_timers *st);
/* Starts stage `name` (ends the running one first); returns its index or -1 if full. */
int  phase_begin(phase_timers *st, const char *name);
void phase_end(phase_timers *st);
/* Seconds accumulated in stage `name` (0 if unknown). */
double phase_wall(const phase_timers *st, const char *name);
double phase_cpu(const phase_timers *st, const char *name);

#endif
