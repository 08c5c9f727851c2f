/* mural down [HOSTFILE]: stop the daemons mural up started (tools/lib/remote.h). */
#include "tools/lib/cmds.h"
#include "tools/lib/remote.h"

int cmd_down(int argc, char **argv) { return remote_cli(REMOTE_DOWN, argc, argv); }
