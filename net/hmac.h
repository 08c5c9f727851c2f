/* HMAC-SHA256 (RFC 2104 with SHA-256, test vectors of RFC 4231) and a constant-time compare,
 * used by the daemon handshake and the task-to-task connection proof. */
#ifndef MURAL_NET_HMAC_H
#define MURAL_NET_HMAC_H

#include "net/sha256.h"

typedef struct hmac_ctx {
    sha256_ctx inner, outer;       /* keyed states */
} hmac_ctx;

/* Starts a MAC with key (any length; longer than a block is hashed first). */
void hmac_init(hmac_ctx *c, const void *key, size_t keylen);
/* Adds n bytes of message. */
void hmac_update(hmac_ctx *c, const void *p, size_t n);
/* Writes the 32-byte tag; c must be re-initialised before reuse. */
void hmac_final(hmac_ctx *c, uint8_t out[SHA256_DIGEST]);
/* One shot HMAC-SHA256(key, msg). */
void hmac_sha256(const void *key, size_t keylen, const void *msg, size_t n,
                 uint8_t out[SHA256_DIGEST]);
/* Compares n bytes in time independent of where they differ; returns 1 if equal, else 0. */
int  hmac_equal(const void *a, const void *b, size_t n);

#endif
