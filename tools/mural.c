/* mural: the launcher.  `mural render` opens a session on the hosts of a hostfile, spawns a
 * collector and render nodes (mural-node), drives the frame loop as the run's master
 * (render/run/run.h) and writes the frames; `mural hosts` says who is up.  Thin: the table of
 * commands; each command is a file of tools/lib (cmds.h).  Exit codes: tools/lib/exitcodes.h. */
#include <stdio.h>
#include <string.h>

#include "tools/lib/cmds.h"
#include "tools/lib/exitcodes.h"
#include "tools/lib/opts.h"
#include "tools/lib/renderopts.h"

void mural_usage(FILE *f)
{
    fprintf(f,
        "usage: mural render SCENE [options]    render frames across the cluster\n"
        "       mural hosts [--hostfile F] [--secret F]   list the hosts and whether they are up\n"
        "       mural halt [--hostfile F] [--secret F]    stop the daemons of the hostfile\n"
        "       mural up HOSTFILE [up options]    start murald on every host over ssh\n"
        "       mural down [HOSTFILE] [up options]    stop the daemons mural up started\n"
        "       mural session [SCRIPT] [--name N] [--nodes N] [--no-input] [--view PORT]\n"
        "                     [--hostfile F] [--secret F]\n"
        "                               a session that keeps its tasks and data (doc/session.md)\n"
        "       mural send NAME COMMAND...    one command to the running session NAME\n"
        "       mural info SCENE|FILE              what a scene or data file holds, where it sits\n"
        "                                          in world space, and the camera a render uses\n"
        "       mural --version\n"
        "SCENE is a scene file or a built-in scene (mural-render --list-scenes); a scene file\n"
        "with no eye line gets a camera fitted to its data (doc/scene-format.md).\n"
        "render options:\n"
        "  --hostfile FILE         hosts, one 'name[:port] [slots=N]' a line\n"
        "                          (default $MURAL_HOSTS, else RUN/hosts, else ~/.mural/hosts; RUN is\n"
        "                          $MURAL_RUN, $XDG_RUNTIME_DIR/mural or the directory named in\n"
        "                          ~/.mural/rundir, as scripts/local-cluster.sh makes it)\n"
        "  --secret FILE           cluster secret (default RUN/secret, else ~/.mural/secret)\n"
        "  --nodes N               render nodes (default: the slots of the hosts that are\n"
        "                          up); the collector and any --compositors are tasks on top\n"
        "  --min-nodes N           run only if the hosts that are up offer N slots (default:\n"
        "                          one live host is enough; hosts that are down are named)\n");
    render_options_help(f);
    fprintf(f,
        "up and down options (doc/murald.md, \"Starting daemons over ssh\"):\n"
        "  --ssh CMD               the ssh command, split as by sh (default\n"
        "                          'ssh -T -o BatchMode=yes'), e.g. 'ssh -p 2222 -i KEY'\n"
        "  --prefix DIR            install prefix on the hosts: DIR/bin/murald (default:\n"
        "                          this mural's own prefix)\n"
        "  --run-dir DIR           private run directory on the hosts for the secret,\n"
        "                          pidfiles and logs (default: $MURAL_RUN there, else the\n"
        "                          directory named in ~/.mural/rundir, made on first use)\n"
        "  --bind ADDR             up: murald --bind on every host (default 0.0.0.0)\n"
        "  --timeout S             give up on hosts that have not answered (default 60)\n"
        "  up also takes --secret (copied to each host over the ssh channel, never on a\n"
        "  command line) and --hostfile; up and down exit 1 if any host failed\n");
    fputs(EXIT_CODES_HELP, f);
}

static const struct {
    const char *name;
    int (*run)(int argc, char **argv);
} commands[] = {
    { "render", cmd_render },
    { "hosts", cmd_hosts },
    { "halt", cmd_halt },
    { "up", cmd_up },
    { "down", cmd_down },
    { "info", cmd_info },
    { "session", cmd_session },
    { "send", cmd_send },
};

int main(int argc, char **argv)
{
    opt_keep_heap();   /* freed frame and message buffers stay in the heap */
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { mural_usage(stdout); return 0; }
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--version")) { opt_version("mural"); return 0; }
    if (argc < 2) {
        mural_usage(stderr);
        return 2;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name)) return commands[i].run(argc, argv);
    if (argv[1][0] == '-')
        fprintf(stderr, "mural: unknown option %s (commands: render, hosts, halt, up, down, info, session, send; see --help)\n", argv[1]);
    else
        fprintf(stderr, "mural: unknown command '%s' (render, hosts, halt, up, down, info, session, send; see --help)\n", argv[1]);
    return 2;
}
