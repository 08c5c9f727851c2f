/* The launcher's side of a cluster, shared by mural's commands: default paths of the hostfile
 * and secret, opening a session on a hostfile, spawning a run's tasks. */
#ifndef MURAL_TOOLS_LIB_CLUSTER_H
#define MURAL_TOOLS_LIB_CLUSTER_H

#include <stddef.h>

#include "net/comm.h"
#include "net/task.h"
#include "tools/lib/renderopts.h"

/* Prints a task's output line as "[tID] line" on stderr (a vm_set_output callback). */
void cluster_show_output(int tid, int stream, const char *line, size_t len, void *ud);
/* $HOME, else the password database's home directory. */
const char *cluster_home_dir(void);
/* The run directory of scripts/rundir.sh (the same rules): $MURAL_RUN, else
 * $XDG_RUNTIME_DIR/mural, else the directory named in ~/.mural/rundir.  0 if there is one and
 * it is private (a directory of ours, no group or other bits, not a symlink). */
int cluster_run_dir(char *buf, size_t n);
/* $env, else RUN/name, else ~/.mural/name (the secret also falls back to ~/.mural/secret). */
const char *cluster_default_path(const char *env, const char *name, char *buf, size_t n);
/* vm_launch_some after reading the hostfile and the secret, so that their errors are told
 * apart from the cluster's: 0 with *ses; EXIT_USAGE (2) when the hostfile or the secret is
 * missing, unreadable or malformed; EXIT_CLUSTER (3) when too few daemons answer.  The
 * reason is printed after "prog: ". */
int cluster_launch(const char *prog, const char *hosts_path, const char *secret, double timeout,
                   int min_up, vm **ses);
/* Parses --hostfile/--secret from argv[2..] and opens a session on the hosts that are up.
 * 0, or the exit status to end with (2 usage, 3 no cluster), the reason printed. */
int cluster_open(const char *cmd, int argc, char **argv, vm **ses);
/* Spawns the run's n - 1 tasks (collector, nodes, compositors) and makes the communicator;
 * tids[0] is this launcher.  0, or 1 with the reason printed. */
int cluster_start_tasks(vm *ses, const render_opts *o, int n, int *tids, comm **c);
/* The hosts of the session as a JSON array for the stats lines:
 * [{"host": NAME, "port": P, "slots": N, "up": true|false}, ...] (cut short to fit n). */
void cluster_hosts_json(vm *ses, char *buf, size_t n);
/* The slots of the hosts that are up; names each host that is down (unless quiet). */
long cluster_live_slots(vm *ses, int quiet);

#endif
