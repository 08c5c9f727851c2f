/* Keys and sealed frames: HKDF-style key derivation over HMAC-SHA256 (net/hmac.h) and the MAC
 * with sequence number that every frame after a handshake carries (doc/protocol.md,
 * "Sealed frames").
 *
 * A connection key comes out of a handshake (both nonces and the cluster secret or session
 * key); from it each direction gets its own key, so a frame reflected back at its sender does
 * not verify.  The sequence number is implicit (counted by both ends, never sent), so a
 * replayed, dropped, reordered or spliced frame fails the next check and the connection is
 * closed.  Pure functions over caller memory; no I/O, no allocation. */
#ifndef MURAL_NET_SEAL_H
#define MURAL_NET_SEAL_H

#include <stddef.h>
#include <stdint.h>

#include "net/frame.h"
#include "net/hmac.h"

#define SEAL_KEY 32                /* derived key bytes */
#define SEAL_MAC 32                /* MAC trailer bytes after a sealed frame's payload */
/* MSG payloads above this are sealed over the header only (FRAME_F_HDRONLY): doc/murald.md,
 * "Threat model", has the measurement behind it. */
#define SEAL_FULL_MAX ((uint32_t)4 << 10)

/* out = HMAC(HMAC(salt, ikm), info || ctx || 0x01): RFC 5869 extract-and-expand for one
 * 32-byte block.  salt or ctx may be NULL with length 0. */
void seal_kdf(const void *ikm, size_t ikm_len, const void *salt, size_t salt_len,
              const char *info, const void *ctx, size_t ctx_len, uint8_t out[SEAL_KEY]);

typedef struct seal_dir {
    hmac_ctx keyed;                /* HMAC state after the key (copied for each frame) */
    uint64_t seq;                  /* frames sealed (or checked) so far in this direction */
} seal_dir;

typedef struct seal {
    seal_dir tx, rx;
    int on;                        /* 1 once the handshake keyed it */
} seal;

/* Keys both directions from a connection key; initiator is 1 on the side that connected. */
void seal_start(seal *s, const uint8_t conn_key[SEAL_KEY], int initiator);
/* Flags a frame of this type and payload length carries when sealed. */
uint16_t seal_flags(int type, size_t len);
/* The MAC of the next frame in d: over the sequence number, the encoded header (whose flags
 * say whether the payload p, n bytes then p2, n2 bytes, is covered).  Advances d->seq. */
void seal_mac(seal_dir *d, const uint8_t hdr[FRAME_HDR], const void *p, size_t n,
              const void *p2, size_t n2, uint8_t out[SEAL_MAC]);
/* 1 if mac is the next frame's MAC (constant-time compare), else 0.  Advances d->seq. */
int  seal_check(seal_dir *d, const uint8_t hdr[FRAME_HDR], const void *p, size_t n,
                const uint8_t mac[SEAL_MAC]);
/* 1 if a frame with header h is acceptable on a sealed connection (sealed, and covered in
 * full unless it is a MSG above SEAL_FULL_MAX), else 0. */
int  seal_flags_ok(const frame_hdr *h);

#endif
