/* Runs several commands at once (mural up/down: one ssh per host), each in its own process
 * group, feeding each a few bytes on its stdin (the cluster secret: through a pipe, never in
 * an argument or the environment) and collecting its stdout and stderr together. */
#ifndef MURAL_TOOLS_LIB_SSHRUN_H
#define MURAL_TOOLS_LIB_SSHRUN_H

#include <stddef.h>

#include "core/err.h"

#define SSHRUN_OUT_MAX 8192   /* output kept per job (the first bytes; the rest is read and dropped) */

typedef struct sshrun_job {
    char *const *argv;   /* argv[0] is looked up in PATH */
    const void *in;      /* written to the job's stdin, which is then closed; may be NULL */
    size_t inlen;
    char out[SSHRUN_OUT_MAX + 1];   /* stdout and stderr interleaved, NUL-terminated */
    size_t outlen;
    int status;          /* exit status; 128 + N if killed by signal N; -1 could not start */
    int timed_out;       /* 1 if it was killed (its whole group, SIGKILL) at the deadline */
} sshrun_job;

/* Starts every job, waits until all have exited or `timeout` seconds have passed (the late
 * ones are killed and marked timed_out), and fills out/outlen/status.  SIGPIPE must be ignored
 * by the caller (a job that exits before reading its stdin).  0, or MURAL_ESYS (pipe, fork or
 * poll failed: jobs already started are killed and reaped) with the reason in e. */
int sshrun_all(sshrun_job *jobs, int n, double timeout, mural_error *e);

#endif
