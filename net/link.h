/* Blocking frame I/O on one socket, with an overall timeout: used by the handshakes and by the
 * daemon's tests.  The event-driven code paths (daemon session, task library) parse frames
 * incrementally instead.  Thread-safe on distinct descriptors. */
#ifndef MURAL_NET_LINK_H
#define MURAL_NET_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "net/frame.h"
#include "net/seal.h"

/* Sends one frame: header then n payload bytes (one writev).  Errors as sock_writev_full. */
int link_send(int fd, int type, int32_t tag, uint32_t src, uint32_t dst, const void *p,
              size_t n, double timeout, mural_error *e);
/* Receives one frame: validates the header (frame_decode; a sealed one is MURAL_EAUTH),
 * refuses a payload over cap with MURAL_ERANGE before reading it, then reads it into buf.
 * *h gets the header. */
int link_recv(int fd, frame_hdr *h, void *buf, size_t cap, double timeout, mural_error *e);
/* The same on a sealed connection (after a handshake): the frame is sealed with tx, resp.
 * must be sealed and verify with rx (MURAL_EAUTH otherwise). */
int link_send_sealed(int fd, seal_dir *tx, int type, int32_t tag, uint32_t src, uint32_t dst,
                     const void *p, size_t n, double timeout, mural_error *e);
int link_recv_sealed(int fd, seal_dir *rx, frame_hdr *h, void *buf, size_t cap, double timeout,
                     mural_error *e);

#endif
