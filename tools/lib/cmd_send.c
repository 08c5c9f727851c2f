/* mural send NAME COMMAND...: one command to the session NAME through its control socket
 * (tools/lib/cmd_session.c); prints the reply line.  Exit 0 on "ok ...", 1 on "error: ...", 3
 * when no such session answers. */
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "tools/lib/cmds.h"

int session_socket_path(const char *name, char *buf, size_t n);

int cmd_send(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: mural send NAME COMMAND [ARGS...]\n");
        return 2;
    }
    struct sockaddr_un a;
    memset(&a, 0, sizeof a);
    a.sun_family = AF_UNIX;
    if (session_socket_path(argv[2], a.sun_path, sizeof a.sun_path) != 0) {
        fprintf(stderr, "mural send: no private run directory ($MURAL_RUN)\n");
        return 3;
    }
    char line[8192];
    size_t k = 0;
    for (int i = 3; i < argc; i++) {
        size_t n = strlen(argv[i]);
        int quote = strchr(argv[i], ' ') != NULL;
        if (k + n + 4 >= sizeof line) { fprintf(stderr, "mural send: command too long\n"); return 2; }
        if (i > 3) line[k++] = ' ';
        if (quote) line[k++] = '"';
        memcpy(line + k, argv[i], n);
        k += n;
        if (quote) line[k++] = '"';
    }
    line[k++] = '\n';
    int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    if (fd < 0 || connect(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        fprintf(stderr, "mural send: no session '%s' answers at %s\n", argv[2], a.sun_path);
        if (fd >= 0) close(fd);
        return 3;
    }
    if (write(fd, line, k) != (ssize_t)k) { close(fd); return 3; }
    char r[4096];
    size_t n = 0;
    ssize_t got;
    while (n + 1 < sizeof r && (got = read(fd, r + n, sizeof r - 1 - n)) > 0) n += (size_t)got;
    close(fd);
    r[n] = 0;
    if (!n) { fprintf(stderr, "mural send: the session closed without a reply\n"); return 3; }
    fputs(r, stdout);
    if (r[n - 1] != '\n') putchar('\n');
    return strncmp(r, "ok", 2) == 0 ? 0 : 1;
}
