/* mural hosts, mural halt: the commands that only talk to the daemons. */
#include <stdio.h>

#include "net/task.h"
#include "tools/lib/cluster.h"
#include "tools/lib/cmds.h"

int cmd_hosts(int argc, char **argv)
{
    vm *ses;
    int rc = cluster_open("hosts", argc, argv, &ses);
    if (rc) return rc;
    const vm_host *h;
    int n;
    vm_config(ses, &h, &n);
    int slots = 0, up = 0;
    for (int i = 0; i < n; i++) {
        if (h[i].alive) printf("%s:%d slots=%d up\n", h[i].name, h[i].port, h[i].slots);
        else printf("%s:%d slots=%d down (%s)\n", h[i].name, h[i].port, h[i].slots, h[i].why);
        if (h[i].alive) { up++; slots += h[i].slots; }
    }
    printf("%d of %d host%s up, %d slot%s\n", up, n, n == 1 ? "" : "s", slots, slots == 1 ? "" : "s");
    vm_exit(ses);
    return 0;
}

int cmd_halt(int argc, char **argv)
{
    vm *ses;
    int rc = cluster_open("halt", argc, argv, &ses);
    if (rc) return rc;
    const vm_host *h;
    int n;
    vm_config(ses, &h, &n);
    int up = 0;
    for (int i = 0; i < n; i++) up += h[i].alive;
    if (vm_halt(ses) != 0) { fprintf(stderr, "mural halt: %s\n", vm_error(ses)); vm_exit(ses); return 1; }
    printf("asked %d daemon%s to stop (%d of %d host%s %s up)\n", up, up == 1 ? "" : "s", up, n,
           n == 1 ? "" : "s", up == 1 ? "was" : "were");
    return 0;
}

