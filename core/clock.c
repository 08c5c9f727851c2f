/* Thin wrappers over clock_gettime; stage timers are a small array, looked up by name. */
#include "core/clock.h"

#include <errno.h>
#include <string.h>
#include <time.h>

static double ts_sec(clockid_t id)
{
    struct timespec ts;
    if (clock_gettime(id, &ts) != 0) return 0.0;
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

double clock_now(void) { return ts_sec(CLOCK_MONOTONIC); }
double clock_thread_cpu(void) { return ts_sec(CLOCK_THREAD_CPUTIME_ID); }
double clock_process_cpu(void) { return ts_sec(CLOCK_PROCESS_CPUTIME_ID); }

void clock_sleep(double seconds)
{
    if (seconds <= 0) return;
    struct timespec ts;
    ts.tv_sec = (time_t)seconds;
    ts.tv_nsec = (long)((seconds - (double)ts.tv_sec) * 1e9);
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {}
}

void phase_init(phase_timers *st)
{
    memset(st, 0, sizeof *st);
    st->running = -1;
}

static int stage_find(const phase_timers *st, const char *name)
{
    for (int i = 0; i < st->n; i++)
        if (strcmp(st->name[i], name) == 0) return i;
    return -1;
}

int phase_begin(phase_timers *st, const char *name)
{
    phase_end(st);
    int i = stage_find(st, name);
    if (i < 0) {
        if (st->n >= STAGE_MAX) return -1;
        i = st->n++;
        st->name[i] = name;
    }
    st->running = i;
    st->t0_wall = clock_now();
    st->t0_cpu = clock_thread_cpu();
    return i;
}

void phase_end(phase_timers *st)
{
    if (st->running < 0) return;
    st->wall[st->running] += clock_now() - st->t0_wall;
    st->cpu[st->running] += clock_thread_cpu() - st->t0_cpu;
    st->running = -1;
}

double phase_wall(const phase_timers *st, const char *name)
{
    int i = stage_find(st, name);
    return i < 0 ? 0.0 : st->wall[i];
}

double phase_cpu(const phase_timers *st, const char *name)
{
    int i = stage_find(st, name);
    return i < 0 ? 0.0 : st->cpu[i];
}
