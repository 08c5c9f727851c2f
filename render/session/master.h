/* A session's master side (doc/session.md): the tasks of a session, spawned once as
 * `mural-node --session` (render/session/node.h) and kept between renders, and one render on
 * them: the run layer's master (render/run/run.h) over a new communicator of the next epoch
 * (net/comm_vm.h), the nodes' answers after it, and the tasks found dead on the way.
 *
 * Task slots: 0 is the collector, 1..P the render nodes, then the compositors.  A slot whose
 * task died stays dead: later renders go on with the living nodes (sort-first nodes keep
 * their data whatever their rank; sort-last is partitioned anew for the living nodes, whose
 * shares then load anew); sort-last with compositors and a dead collector refuse to render
 * (MURAL_EPEER) until the session is opened again. */
#ifndef MURAL_RENDER_SESSION_MASTER_H
#define MURAL_RENDER_SESSION_MASTER_H

#include "core/err.h"
#include "net/task.h"
#include "render/run/run.h"
#include "render/session/node.h"

#define SESS_NOTIFY_TAG 211            /* launcher: a session task exited */

typedef struct sess_master sess_master;

/* Spawns 1 + nodes + compositors tasks of `program` (argv as vm_spawn's, NULL-terminated;
 * it must hold "--session") on ses.  OUT: *out.  Errors: MURAL_EINVAL, MURAL_ENOMEM, the
 * spawn's (the tasks that did start are stopped). */
int  sess_master_open(vm *ses, const char *program, char *const argv[], int nodes,
                      int compositors, sess_master **out, mural_error *e);
/* Tells every living task to quit and frees m (NULL is fine); the tasks end with the
 * session's vm_exit at the latest. */
void sess_master_close(sess_master *m);

/* Render nodes and compositors the session was opened with, and how many tasks live. */
int  sess_master_nodes(const sess_master *m);
int  sess_master_compositors(const sess_master *m);
int  sess_master_living_nodes(sess_master *m);
/* Tid of slot i (0 collector, 1.. nodes) and whether it lives (after reading death notices). */
int  sess_master_slot(sess_master *m, int i, int *tid);
/* 0 if the session can run p; MURAL_EPEER (a dead collector, a dead task in sort-last with
 * compositors) or MURAL_EINVAL (compositors other than at open), with e. */
int  sess_master_can_render(sess_master *m, const run_params *p, mural_error *e);

/* One render: run_master_ex (p, src, sink, h, res as there) on the living tasks, then each
 * task's answer.  figs (may be NULL): one per slot, filled for the tasks that answered
 * (code -1 for the others).  Errors: as run_master_ex; MURAL_EPEER from can_render. */
int  sess_master_render(sess_master *m, const run_params *p, const run_source *src,
                        const run_sink *sink, const run_hooks *h, run_result *res,
                        sess_figures *figs, mural_error *e);
/* Each living task's figures (SESS_A_STATS; drop 1: SESS_A_DROP).  figs: one per slot (code
 * -1 where no answer came).  Returns how many answered. */
int  sess_master_figures(sess_master *m, int drop, sess_figures *figs);
/* Slots (collector + nodes + compositors). */
int  sess_master_slots(const sess_master *m);

#endif
