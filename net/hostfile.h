/* The hostfile: one host per line, `name[:port] [slots=N]`; '#' starts a comment; blank lines
 * are ignored.  The port defaults to DAEMON_PORT (7421), slots to 1.  The launcher and the
 * scripts read the same file. */
#ifndef MURAL_NET_HOSTFILE_H
#define MURAL_NET_HOSTFILE_H

#include <stddef.h>

#include "core/err.h"

#define HOSTFILE_MAX_HOSTS 255   /* host numbers must fit the tid's 8-bit host field */
#define HOSTFILE_MAX_SLOTS 1024

typedef struct hostfile_entry {
    char name[256];   /* host name or address */
    int  port;        /* daemon port */
    int  slots;       /* how many tasks to place there when spreading */
} hostfile_entry;

typedef struct hostfile {
    hostfile_entry *hosts;   /* owned */
    int n;
} hostfile;

/* Parses n bytes of text; `what` names the source in messages ("hosts:3: bad port 'x'").
 * MURAL_EFORMAT with the line number for a bad line, MURAL_ERANGE for too many hosts or
 * slots, MURAL_ENOENT when no host is listed, MURAL_ENOMEM.  *hf is filled on success only. */
int hostfile_parse(const char *text, size_t n, const char *what, hostfile *hf, mural_error *e);
/* Reads and parses a file (MURAL_EIO if it cannot be read; at most 1 MiB). */
int hostfile_load(const char *path, hostfile *hf, mural_error *e);
/* Frees hf's storage; a zeroed hostfile is fine. */
void hostfile_free(hostfile *hf);

#endif
