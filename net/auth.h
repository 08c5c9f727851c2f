/* Authentication: the cluster secret file, random nonces, the mutual HMAC-SHA256
 * challenge-response between launcher and daemon, and the one-way proof a task gives when it
 * connects to another task (doc/protocol.md, "Handshake" and "Peer connections"). */
#ifndef MURAL_NET_AUTH_H
#define MURAL_NET_AUTH_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"

#define AUTH_NONCE      32     /* handshake nonce bytes */
#define AUTH_PEER_NONCE 16     /* peer-connection nonce bytes */
#define AUTH_SECRET_MIN 16     /* shortest accepted secret */
#define AUTH_SECRET_MAX 4096   /* longest accepted secret */

/* Reads the secret from path into buf (cap bytes), dropping one trailing newline; *len gets its
 * length.  Refuses (MURAL_EAUTH) a file with any group/other permission bit, one not owned
 * by the caller, a symbolic link, or not a regular file (a FIFO too, without blocking); MURAL_EFORMAT if shorter than AUTH_SECRET_MIN or
 * longer than cap; MURAL_EIO if it cannot be read. */
int auth_load_secret(const char *path, uint8_t *buf, size_t cap, size_t *len, mural_error *e);
/* Fills p with n bytes from /dev/urandom: 0 or MURAL_EIO. */
int auth_random(void *p, size_t n, mural_error *e);
/* Launcher side of the handshake on a connected fd (blocking, at most timeout seconds).
 * name identifies the client in logs.  On WELCOME returns 0 and copies the daemon's name into
 * server (cap bytes, may be NULL).  MURAL_EAUTH if the daemon's MAC is wrong or it refused. */
int auth_client(int fd, const uint8_t *key, size_t klen, const char *name, double timeout,
                char *server, size_t cap, mural_error *e);
/* Daemon side: 0 when the client proved it knows the key (WELCOME sent), MURAL_EAUTH (REFUSE
 * sent), MURAL_EPROTO for an unexpected frame, MURAL_ETIMEDOUT.  client (cap bytes, may be NULL)
 * gets the name the client gave. */
int auth_server(int fd, const uint8_t *key, size_t klen, const char *name, double timeout,
                char *client, size_t cap, mural_error *e);
/* The MAC a connecting task c sends to acceptor a for nonce (doc/protocol.md). */
void auth_peer_mac(const uint8_t *key, size_t klen, const uint8_t nonce[AUTH_PEER_NONCE],
                   uint32_t c, uint32_t a, uint8_t out[32]);

#endif
