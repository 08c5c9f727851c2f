/* The frame: every byte Mural sends over TCP is a fixed 24-byte header followed by a payload.
 *
 *   offset size field
 *        0    4 magic    0x4D55524C ("MURL")
 *        4    1 version  FRAME_VERSION
 *        5    1 type     FRAME_* below
 *        6    2 flags    FRAME_F_* below (others must be 0)
 *        8    4 tag      signed message tag (messages) or request id (control)
 *       12    4 src      sender task id (0 = daemon / not a task)
 *       16    4 dst      receiver task id
 *       20    4 len      payload bytes that follow
 * All fields big-endian.  frame_decode checks magic, version, type, flags and the per-type
 * payload limit before anyone allocates for the payload: a header that fails is never trusted.
 * doc/protocol.md describes each type's payload. */
#ifndef MURAL_NET_FRAME_H
#define MURAL_NET_FRAME_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"

#define FRAME_MAGIC       0x4D55524Cu
#define FRAME_VERSION     2   /* 2: sealed frames, mutual peer authentication */
#define FRAME_HDR         24                      /* header bytes */
#define FRAME_MAX_MSG     ((uint32_t)256 << 20)   /* largest message payload: 256 MiB */
#define FRAME_MAX_CTL     ((uint32_t)64 << 10)    /* largest control payload: 64 KiB */
#define FRAME_MAX_AUTH    ((uint32_t)512)         /* largest handshake payload */
#define FRAME_F_SEALED    0x0001  /* a SEAL_MAC-byte MAC follows the payload (net/seal.h) */
#define FRAME_F_HDRONLY   0x0002  /* with SEALED: the MAC covers the header, not the payload */

enum {
    /* handshake between launcher and daemon (doc/protocol.md, "Handshake") */
    FRAME_HELLO = 1, FRAME_CHALLENGE = 2, FRAME_AUTH = 3, FRAME_WELCOME = 4, FRAME_REFUSE = 5,
    /* session control, launcher <-> daemon */
    FRAME_SPAWN = 16, FRAME_SPAWNED = 17, FRAME_KILL = 18, FRAME_EXIT = 19, FRAME_OUTPUT = 20,
    FRAME_BYE = 21, FRAME_HALT = 22,
    /* task <-> task and task <-> launcher */
    FRAME_PCHAL = 32, FRAME_PAUTH = 33, FRAME_MSG = 34, FRAME_LOOKUP = 35, FRAME_ADDR = 36,
    FRAME_DEAD = 37, FRAME_NOTIFY = 38, FRAME_GROUP = 39, FRAME_GREPLY = 40, FRAME_PACK = 41
};

typedef struct frame_hdr {
    uint8_t  type;
    uint8_t  version;
    uint16_t flags;
    int32_t  tag;
    uint32_t src, dst;
    uint32_t len;
} frame_hdr;

/* Largest payload allowed for a frame type; 0 for an unknown type. */
uint32_t frame_max_len(int type);
/* Short static name of a type ("MSG"), "?" if unknown. */
const char *frame_type_name(int type);
/* Fills h with version FRAME_VERSION and the given fields. */
void frame_make(frame_hdr *h, int type, int32_t tag, uint32_t src, uint32_t dst, uint32_t len);
/* Writes h as FRAME_HDR bytes into out. */
void frame_encode(const frame_hdr *h, uint8_t out[FRAME_HDR]);
/* Parses and validates FRAME_HDR bytes: MURAL_EPROTO for a wrong magic or version,
 * MURAL_EFORMAT for an unknown type or unknown flags (HDRONLY without SEALED included), MURAL_ERANGE when len exceeds
 * frame_max_len(type).  On error *h is unspecified; detail in e (may be NULL). */
int frame_decode(const uint8_t in[FRAME_HDR], frame_hdr *h, mural_error *e);

#endif
