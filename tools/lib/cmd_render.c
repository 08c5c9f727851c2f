/* mural render: opens a session on the hosts of a hostfile, spawns a collector and render
 * nodes (mural-node), drives the frame loop as the run's master (render/run/run.h) and
 * writes the frames. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "core/mem.h"
#include "net/comm_vm.h"
#include "net/task.h"
#include "tools/lib/cluster.h"
#include "tools/lib/cmds.h"
#include "tools/lib/opts.h"
#include "tools/lib/renderopts.h"
#include "render/run/run.h"

/* The summary's load-balance figure.  For an on-demand sort-first balancer on nodes that
 * share cores, the in-run figure (fastest node's CPU over the slowest's) measures the OS
 * scheduler: a node that is not running asks for no work, so it gets little.  The honest
 * figure is then the replay of the same tasks on dedicated nodes (lb_dedicated). */
static void print_balance(void *ud, const run_params *p, const run_result *res, int nodes)
{
    vm *ses = ud;
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    int local = 1;
    const vm_host *h;
    int nh = 0, slots = 0;
    vm_config(ses, &h, &nh);
    for (int i = 0; i < nh; i++) {
        slots += h[i].slots;
        if (strncmp(h[i].name, "127.", 4) && strcmp(h[i].name, "localhost")) local = 0;
    }
    long have = local ? cores : slots;
    int shared = have > 0 && nodes > have;
    int on_demand = p->mode == RUN_SORT_FIRST && strcmp(p->balance, "static") != 0;
    if (shared && on_demand)
        fprintf(stderr, "mural: load balance %.3f (lb_dedicated: the same tasks replayed on "
                        "dedicated nodes; %d nodes share %ld %s, so the in-run figure, mean %.3f "
                        "min %.3f, measures the OS scheduler, not the balancer)\n",
                res->lb_dedicated, nodes, have, local ? "cores" : "slots", res->lb_mean, res->lb_min);
    else
        fprintf(stderr, "mural: load balance mean %.3f min %.3f (in-run: fastest node's CPU time "
                        "over the slowest's)\n", res->lb_mean, res->lb_min);
}

/* Parses `mural render`'s arguments into *o and checks them.  -1: go on; else the exit
 * status to end with (0 after --help). */
static int render_args(int argc, char **argv, render_opts *o)
{
    render_opts_init(o);
    o->hostfile = cluster_default_path("MURAL_HOSTS", "hosts", o->hb, sizeof o->hb);
    o->secret = cluster_default_path("MURAL_SECRET", "secret", o->sb, sizeof o->sb);
    return render_parse(o, argc, argv, 2, "mural render", mural_usage);
}

/* mural render: arguments, the scene, the session, the tasks, the run. */
int cmd_render(int argc, char **argv)
{
    render_opts o;
    int status = render_args(argc, argv, &o);
    if (status >= 0) return status;
    run_source src;
    char *text;
    mural_error e = { 0, "" };
    if (opt_scene_source(o.scene, &src, &text, &e) != 0) {
        if (access(o.scene, F_OK) != 0)
            fprintf(stderr, "mural render: no built-in scene or scene file '%s' (try "
                            "mural-render --list-scenes)\n", o.scene);
        else
            fprintf(stderr, "mural render: %s\n", e.msg);
        return 2;
    }
    if (render_scene_knobs(&o, &src, &text, "mural render") != 0) {
        mem_free(text);
        return 2;
    }
    vm *ses;
    if ((status = cluster_launch("mural render", o.hostfile, o.secret, 10.0, 1, &ses)) != 0) {
        mem_free(text);
        return status;
    }
    vm_set_output(ses, cluster_show_output, NULL);
    long up_slots = cluster_live_slots(ses, o.quiet);
    if (o.min_nodes > up_slots) {
        fprintf(stderr, "mural: the hosts that are up offer %ld slot%s, --min-nodes asks for %ld\n",
                up_slots, up_slots == 1 ? "" : "s", o.min_nodes);
        vm_exit(ses);
        mem_free(text);
        return 3;
    }
    if (o.nodes == 0) o.nodes = up_slots > 0 ? up_slots : 1;
    int n = (int)o.nodes + o.p.compositors + 2;    /* master, collector, nodes, compositors */
    int *tids = NULL;
    comm *c = NULL;
    status = 1;
    if (run_check_layout(&o.p, (int)o.nodes, &e) != 0) {
        fprintf(stderr, "mural render: %s\n", e.msg);
        status = 2;
    } else if (!(tids = mem_calloc((size_t)n, sizeof *tids))) {
        fprintf(stderr, "mural: out of memory\n");
    } else if (cluster_start_tasks(ses, &o, n, tids, &c) == 0) {
        o.program = "mural";
        cluster_hosts_json(ses, o.hosts_json, sizeof o.hosts_json);
        status = render_drive(&o, c, &src, print_balance, ses);
    }
    comm_destroy(c);
    mem_free(tids);
    vm_exit(ses);
    mem_free(text);
    return status;
}

