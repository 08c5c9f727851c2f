/* mural's commands, one file each (tools/lib/cmd_NAME.c), dispatched by tools/mural.c.  Each
 * takes mural's whole argv (argv[1] is the command's name) and returns the exit status. */
#ifndef MURAL_TOOLS_LIB_CMDS_H
#define MURAL_TOOLS_LIB_CMDS_H

#include <stdio.h>

int cmd_render(int argc, char **argv);
int cmd_hosts(int argc, char **argv);
int cmd_halt(int argc, char **argv);
int cmd_up(int argc, char **argv);
int cmd_down(int argc, char **argv);
int cmd_info(int argc, char **argv);
int cmd_session(int argc, char **argv);
int cmd_send(int argc, char **argv);
/* mural's whole help text (tools/mural.c); cmd_render prints it for --help. */
void mural_usage(FILE *f);

#endif
