/* mural up / mural down: start and stop murald on the hosts of a hostfile over ssh.
 *
 * One ssh per host name (all of a host's ports in one session), all hosts at once.  The remote
 * command is a POSIX sh script (tools/lib/remote_sh.c) given the install prefix, the run
 * directory, the bind address and the ports as arguments; for `up` the cluster secret goes to
 * its stdin (the ssh channel), never into an argument or the environment.  The script keeps
 * the secret, murald-HOST-PORT.pid and murald-HOST-PORT.log in a private run directory (the
 * rules of scripts/rundir.sh) and prints one "mural-remote: PORT STATE DETAIL" line a port.
 * doc/murald.md, "Starting daemons over ssh". */
#ifndef MURAL_TOOLS_LIB_REMOTE_H
#define MURAL_TOOLS_LIB_REMOTE_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "net/hostfile.h"

typedef enum { REMOTE_UP, REMOTE_DOWN } remote_action;

typedef struct remote_opts {
    const char *ssh;      /* the ssh command, split by /bin/sh (default "ssh -T -o BatchMode=yes") */
    const char *prefix;   /* the remote install prefix: PREFIX/bin/murald (default: ours) */
    const char *run_dir;  /* the remote run directory ("" = the rundir.sh rules there) */
    const char *bind;     /* murald --bind on every host ("" = murald's default) */
    double timeout;       /* seconds for all hosts together */
} remote_opts;

enum { REMOTE_STARTED, REMOTE_RUNNING, REMOTE_STOPPED, REMOTE_NOT_RUNNING, REMOTE_FAILED };

typedef struct remote_result {
    int state;        /* REMOTE_* */
    long pid;         /* the daemon's pid (started, running, stopped), else 0 */
    char why[320];    /* the reason (not running, failed); the daemon's log (started, running) */
} remote_result;

/* The text a state is reported with ("started", "already running", ...). */
const char *remote_state_name(int state);

/* The remote command line for one host: `sh -c 'SCRIPT' mural-remote ACTION PREFIX RUN BIND
 * PORT...`, every argument single-quoted for the remote shell.  mem_free it; NULL if out of
 * memory. */
char *remote_command(remote_action a, const remote_opts *o, const int *ports, int n);

/* Fills res[0..n-1] (the ports' results, in order) from one host's output and ssh's exit
 * status.  A port without a line of its own failed: with the script's "*" line, else the last
 * line of other output (ssh's error), else the exit status. */
void remote_parse(const char *out, int status, int timed_out, const int *ports, int n,
                  remote_result *res);

/* Runs action a on every host of hf (secret: the bytes for `up`, NULL for down) and fills
 * res[i] for hf->hosts[i].  0, or MURAL_E* when nothing could be run (detail in e); per-host
 * failures are in res. */
int remote_run(const hostfile *hf, remote_action a, const remote_opts *o, const uint8_t *secret,
               size_t slen, remote_result *res, mural_error *e);

/* mural up / mural down (argv[1] is the command): options, report, exit status
 * (tools/lib/remote_cli.c). */
int remote_cli(remote_action a, int argc, char **argv);

/* The remote script (tools/lib/remote_sh.c). */
extern const char remote_script[];

#endif
