/* mural-mpi: `mural render` under MPI.  `mpirun -n N mural-mpi SCENE [options]` runs the
 * master (rank 0: it also writes the frames), the collector (rank 1), N - 2 - C render nodes
 * and C compositors (--compositors) as MPI ranks over net/mpi/comm_mpi.h, with the same run
 * layer, options and output as `mural render` (tools/lib/renderopts.h).  Thin: arguments and
 * wiring only.  Every rank parses the same argv, so a usage error ends every rank alike.
 * Exit status (rank 0's, which mpirun reports): tools/lib/exitcodes.h (0 all frames written,
 * 1 the run failed, 2 bad usage or input); the other ranks exit 0 after printing any error of
 * their own. */
#include <fcntl.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/mem.h"
#include "net/mpi/comm_mpi.h"
#include "render/run/run.h"
#include "tools/lib/exitcodes.h"
#include "tools/lib/opts.h"
#include "tools/lib/renderopts.h"

#define GOODBYE_LIMIT 30.0      /* s the master waits for the other ranks to leave */

static void usage(FILE *f)
{
    fprintf(f,
        "usage: mpirun -n N mural-mpi SCENE [options]   render frames on N MPI ranks\n"
        "       srun -n N mural-mpi SCENE [options]     the same under Slurm\n"
        "Rank 0 is the master and writes the frames, rank 1 the collector, ranks 2.. the\n"
        "N - 2 - C render nodes and then the C compositors (--compositors C).  SCENE is a scene\n"
        "file (readable at the same path on every host) or a built-in scene.  The options are\n"
        "mural render's, but the ranks come from the MPI launcher (no --hostfile, --secret,\n"
        "--nodes, --min-nodes):\n");
    render_options_help(f);
    fprintf(f,
        "  --test-fault RANK:NTH:MODE   for tests: the run layer's fault knob (run_params.fail_*):\n"
        "                          rank RANK at its NTH task stops (mode 0), sends a truncated\n"
        "                          piece (1), hangs for 3 x --timeout (3); 2 and 4 as in run.h\n"
        "  --version               print the version\n"
        EXIT_CODES_HELP);
}

/* --test-fault's value into p: 0, or -1 when bad. */
static int test_fault(const char *v, run_params *p)
{
    int used = 0;
    if (sscanf(v, "%d:%d:%d%n", &p->fail_rank, &p->fail_after, &p->fail_mode, &used) != 3 ||
        v[used] || p->fail_after < 1 || p->fail_mode < RUN_FAULT_STOP ||
        p->fail_mode > RUN_FAULT_TRUNC_ALL) return -1;
    return 0;
}

/* The arguments of every rank; -1 go on, else the exit status.  mural-mpi's own options are
 * taken out first, the rest goes to the shared parser. */
static int parse(int argc, char **argv, int size, render_opts *o)
{
    render_opts_init(o);
    char **av = mem_calloc((size_t)argc + 1, sizeof *av);
    if (!av) { fprintf(stderr, "mural-mpi: out of memory\n"); return 1; }
    int ac = 0, status = -1;
    for (int i = 0; i < argc && status < 0; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--hostfile") || !strcmp(a, "--secret") || !strcmp(a, "--nodes") ||
            !strcmp(a, "--min-nodes")) {
            fprintf(stderr, "mural-mpi: %s: the MPI launcher places the ranks (mpirun -n N, "
                            "mpirun's own --hostfile; see --help)\n", a);
            status = 2;
        } else if (!strcmp(a, "--test-fault")) {
            if (i + 1 >= argc || test_fault(argv[++i], &o->p) != 0) {
                fprintf(stderr, "mural-mpi: bad value for --test-fault (see --help)\n");
                status = 2;
            }
        } else {
            av[ac++] = argv[i];
        }
    }
    if (status < 0) status = render_parse(o, ac, av, 1, "mural-mpi", usage);
    mem_free(av);
    if (status >= 0) return status;
    o->nodes = size - 2 - o->p.compositors;
    mural_error e = { 0, "" };
    if (o->nodes < 1) {
        fprintf(stderr, "mural-mpi: %d ranks: need at least %d (master, collector, a render node%s)\n",
                size, 3 + o->p.compositors, o->p.compositors ? " and the compositors" : "");
        return 2;
    }
    if (run_check_layout(&o->p, (int)o->nodes, &e) != 0) {
        fprintf(stderr, "mural-mpi: %s\n", e.msg);
        return 2;
    }
    return -1;
}

/* The summary's load-balance line: the in-run figure, and for an on-demand sort-first
 * balancer the same tasks replayed on dedicated nodes (ranks may share cores: mpirun
 * --oversubscribe, several ranks a host). */
static void print_balance(void *ud, const run_params *p, const run_result *res, int nodes)
{
    (void)ud;
    (void)nodes;
    if (p->mode == RUN_SORT_FIRST && strcmp(p->balance, "static") != 0)
        fprintf(stderr, "mural: load balance mean %.3f min %.3f in-run (fastest node's CPU time "
                        "over the slowest's), %.3f replayed on dedicated nodes\n",
                res->lb_mean, res->lb_min, res->lb_dedicated);
    else
        fprintf(stderr, "mural: load balance mean %.3f min %.3f (in-run: fastest node's CPU time "
                        "over the slowest's)\n", res->lb_mean, res->lb_min);
}

/* Rank 0: the scene, the run, the goodbye.  The exit status. */
static int master(const render_opts *o, comm *c)
{
    run_source src;
    char *text = NULL;
    mural_error e = { 0, "" };
    int status = 2;
    if (opt_scene_source(o->scene, &src, &text, &e) != 0)
        fprintf(stderr, "mural-mpi: %s\n", e.msg);        /* the workers see our goodbye */
    else if ((status = render_scene_knobs(o, &src, &text, "mural-mpi")) == 0)
        status = render_drive(o, c, &src, print_balance, NULL);
    mem_free(text);
    int rc = comm_mpi_goodbye(c, GOODBYE_LIMIT);
    if (rc) {
        fprintf(stderr, "mural-mpi: %d of %d ranks did not finish within %.0f s (%s); aborting "
                        "the job\n", comm_size(c) - 1 - comm_mpi_gone(c), comm_size(c) - 1,
                GOODBYE_LIMIT, err_str(rc));
        MPI_Abort(MPI_COMM_WORLD, status ? status : 1);
    }
    return status;
}

/* Ranks 1..: the run layer's worker until the master says stop (or leaves). */
static int worker(const render_opts *o, comm *c)
{
    int me = comm_rank(c);
    if (o->verbose) {
        char host[256] = "?";
        gethostname(host, sizeof host - 1);
        fprintf(stderr, "mural-mpi: rank %d pid %ld on %s %s\n", me, (long)getpid(), host,
                me == RUN_COLLECTOR ? "collector" : "render");
    }
    mural_error e = { 0, "" };
    int rc = run_worker(c, &e);
    if (rc) fprintf(stderr, "mural-mpi rank %d: %s\n", me, err_text(&e, rc));
    comm_mpi_goodbye(c, -1);      /* bounded by the master, which aborts the job if need be */
    return 0;
}

/* parse(), with stdout and stderr sent to /dev/null when `quiet` (ranks but 0: one copy of
 * --help or of a usage error is enough). */
static int quietly(int quiet, int argc, char **argv, int size, render_opts *o)
{
    int saved[2] = { -1, -1 }, null = quiet ? open("/dev/null", O_WRONLY) : -1;
    if (null >= 0) {
        fflush(stdout);
        fflush(stderr);
        saved[0] = dup(1);
        saved[1] = dup(2);
        dup2(null, 1);
        dup2(null, 2);
        close(null);
    }
    int status = parse(argc, argv, size, o);
    for (int fd = 1; fd <= 2; fd++)
        if (saved[fd - 1] >= 0) {
            fflush(fd == 1 ? stdout : stderr);
            dup2(saved[fd - 1], fd);
            close(saved[fd - 1]);
        }
    return status;
}

/* Every rank's processor name to rank 0, which lists the distinct ones with their rank
 * counts in o->hosts_json for the stats lines (doc/stats.md).  Collective. */
static void gather_hosts(int rank, int size, render_opts *o)
{
    char me[MPI_MAX_PROCESSOR_NAME] = "";
    int len = 0;
    MPI_Get_processor_name(me, &len);
    char *all = rank == 0 ? mem_calloc((size_t)size, MPI_MAX_PROCESSOR_NAME) : NULL;
    int *count = rank == 0 ? mem_calloc((size_t)size, sizeof *count) : NULL;
    if (rank == 0 && (!all || !count)) {   /* out of memory (a few KiB): MPI then fails the job */
        mem_free(all);
        mem_free(count);
        all = NULL;
    }
    MPI_Gather(me, MPI_MAX_PROCESSOR_NAME, MPI_CHAR, all, all ? MPI_MAX_PROCESSOR_NAME : 0,
               MPI_CHAR, 0, MPI_COMM_WORLD);
    if (rank != 0 || !all) return;
    for (int i = 0; i < size; i++) {
        char *n = all + (size_t)i * MPI_MAX_PROCESSOR_NAME;
        n[MPI_MAX_PROCESSOR_NAME - 1] = '\0';
        for (char *c = n; *c; c++)
            if (*c == '"' || *c == '\\' || (unsigned char)*c < 0x20) *c = '_';
        int j = 0;
        while (j < i && strcmp(all + (size_t)j * MPI_MAX_PROCESSOR_NAME, n)) j++;
        count[j]++;
    }
    size_t k = (size_t)snprintf(o->hosts_json, sizeof o->hosts_json, "[");
    for (int i = 0, first = 1; i < size && k + 300 < sizeof o->hosts_json; i++) {
        if (!count[i]) continue;
        k += (size_t)snprintf(o->hosts_json + k, sizeof o->hosts_json - k,
                              "%s{\"host\": \"%.200s\", \"ranks\": %d}", first ? "" : ", ",
                              all + (size_t)i * MPI_MAX_PROCESSOR_NAME, count[i]);
        first = 0;
    }
    snprintf(o->hosts_json + k, sizeof o->hosts_json - k, "]");
    o->program = "mural-mpi";
    mem_free(all);
    mem_free(count);
}

int main(int argc, char **argv)
{
    opt_keep_heap();   /* freed frame and message buffers stay in the heap */
    int provided = 0, rank = 0, size = 0;
    if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
        fprintf(stderr, "mural-mpi: MPI_Init_thread failed\n");
        return 1;
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    render_opts o;
    int status = quietly(rank != 0, argc, argv, size, &o);
    if (status >= 0) {
        MPI_Finalize();
        return rank == 0 ? status : 0;
    }
    gather_hosts(rank, size, &o);
    comm *c = NULL;
    int rc = comm_mpi_create(MPI_COMM_WORLD, 1.0, &c);
    if (rc) {
        fprintf(stderr, "mural-mpi rank %d: cannot make the communicator: %s\n", rank, err_str(rc));
        MPI_Abort(MPI_COMM_WORLD, 1);
        return 1;
    }
    status = rank == 0 ? master(&o, c) : worker(&o, c);
    comm_destroy(c);
    MPI_Finalize();
    return status;
}
