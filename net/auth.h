/* Authentication: the cluster secret file, random nonces, the mutual HMAC-SHA256
 * challenge-response between launcher and daemon, the mutual proofs of a peer connection, and
 * the keys all of them derive on both ends (doc/protocol.md, "Handshake", "Session keys",
 * "Peer connections"; no key is ever sent). */
#ifndef MURAL_NET_AUTH_H
#define MURAL_NET_AUTH_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "net/seal.h"

#define AUTH_NONCE      32     /* handshake nonce bytes */
#define AUTH_PEER_NONCE 16     /* peer-connection nonce bytes */
#define AUTH_SECRET_MIN 16     /* shortest accepted secret */
#define AUTH_SECRET_MAX 4096   /* longest accepted secret */
#define AUTH_SESSION_NONCE 32  /* the launcher's session nonce (sent in SPAWN; not secret) */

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
                char *server, size_t cap, uint8_t conn_key[SEAL_KEY], mural_error *e);
/* Daemon side: 0 when the client proved it knows the key (WELCOME sent), MURAL_EAUTH (REFUSE
 * sent), MURAL_EPROTO for an unexpected frame, MURAL_ETIMEDOUT.  client (cap bytes, may be NULL)
 * gets the name the client gave. */
int auth_server(int fd, const uint8_t *key, size_t klen, const char *name, double timeout,
                char *client, size_t cap, uint8_t conn_key[SEAL_KEY], mural_error *e);
/* Both handshakes (auth_client, auth_server) put the connection's control key in conn_key
 * (may be NULL), derived from the secret and both nonces: the frames that follow are sealed
 * with it (net/seal.h). */

/* A session's keys.  root = KDF(secret, the launcher's session nonce): known to the launcher
 * and, for each SPAWN (which carries the nonce), to the daemon, never to a task.  From it,
 * peer = the key every task of the session holds for task-to-task connections, and own = the
 * key of task tid alone, which it shares only with the launcher (and its daemon).  Either
 * output may be NULL. */
void auth_session_root(const uint8_t *secret, size_t slen, const uint8_t nonce[AUTH_SESSION_NONCE],
                       uint8_t root[SEAL_KEY]);
void auth_task_keys(const uint8_t root[SEAL_KEY], uint32_t tid, uint8_t peer[SEAL_KEY],
                    uint8_t own[SEAL_KEY]);
/* The proof of a peer connection from connector c to acceptor a: the connector's in PAUTH
 * (acceptor 0), the acceptor's in PACK (acceptor 1).  It binds both nonces (na sent by the
 * acceptor in PCHAL, nc by the connector in PAUTH), both tids and the connector's listen
 * address (ip, port) it registers. */
void auth_peer_proof(const uint8_t *key, size_t klen, int acceptor,
                     const uint8_t na[AUTH_PEER_NONCE], const uint8_t nc[AUTH_PEER_NONCE],
                     uint32_t c, uint32_t a, const char *ip, uint32_t port, uint8_t out[32]);
/* The connection key of that peer connection (seal_start's input). */
void auth_peer_key(const uint8_t *key, size_t klen, const uint8_t na[AUTH_PEER_NONCE],
                   const uint8_t nc[AUTH_PEER_NONCE], uint32_t c, uint32_t a,
                   uint8_t out[SEAL_KEY]);

#endif
