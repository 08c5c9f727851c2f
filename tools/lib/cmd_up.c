/* mural up HOSTFILE: start murald on every host over ssh (tools/lib/remote.h). */
#include "tools/lib/cmds.h"
#include "tools/lib/remote.h"

int cmd_up(int argc, char **argv) { return remote_cli(REMOTE_UP, argc, argv); }
