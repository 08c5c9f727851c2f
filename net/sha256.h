/* SHA-256 (FIPS 180-4), written for Mural's handshake: incremental init/update/final plus a
 * one-shot helper.  No global state; a context is caller-allocated and may be reused after
 * sha256_init.  Thread-safe as long as each thread uses its own context. */
#ifndef MURAL_NET_SHA256_H
#define MURAL_NET_SHA256_H

#include <stddef.h>
#include <stdint.h>

#define SHA256_DIGEST 32   /* bytes in a digest */
#define SHA256_BLOCK  64   /* bytes in a compression block */

typedef struct sha256_ctx {
    uint32_t h[8];                 /* chaining state */
    uint64_t total;                /* bytes hashed so far */
    uint8_t  buf[SHA256_BLOCK];    /* partial block */
    size_t   nbuf;                 /* bytes in buf */
} sha256_ctx;

/* Starts a new hash in c (caller-owned). */
void sha256_init(sha256_ctx *c);
/* Hashes n more bytes from p (p may be NULL when n == 0). */
void sha256_update(sha256_ctx *c, const void *p, size_t n);
/* Finishes: writes the 32-byte digest to out.  c must be re-initialised before reuse. */
void sha256_final(sha256_ctx *c, uint8_t out[SHA256_DIGEST]);
/* One shot: digest of n bytes at p into out. */
void sha256(const void *p, size_t n, uint8_t out[SHA256_DIGEST]);

#endif
