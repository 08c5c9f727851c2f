/* Blocking frame send/receive over sock_* helpers, plain or sealed (net/seal.h). */
#include "net/link.h"

#include <stdint.h>

#include "core/clock.h"
#include "net/sock.h"

static int send_frame(int fd, seal_dir *tx, int type, int32_t tag, uint32_t src, uint32_t dst,
                      const void *p, size_t n, double timeout, mural_error *e)
{
    if (n > frame_max_len(type))
        return err_set(e, MURAL_ERANGE, "%s payload of %zu bytes too large",
                       frame_type_name(type), n);
    frame_hdr h;
    uint8_t b[FRAME_HDR], mac[SEAL_MAC];
    frame_make(&h, type, tag, src, dst, (uint32_t)n);
    if (tx) h.flags = seal_flags(type, n);
    frame_encode(&h, b);
    struct iovec v[3] = { { b, FRAME_HDR }, { (void *)(uintptr_t)p, n }, { mac, SEAL_MAC } };
    if (tx) seal_mac(tx, b, p, n, NULL, 0, mac);
    if (!n) v[1] = v[2];
    return sock_writev_full(fd, v, (n ? 2 : 1) + (tx != NULL), timeout, e);
}

int link_send(int fd, int type, int32_t tag, uint32_t src, uint32_t dst, const void *p,
              size_t n, double timeout, mural_error *e)
{
    return send_frame(fd, NULL, type, tag, src, dst, p, n, timeout, e);
}

int link_send_sealed(int fd, seal_dir *tx, int type, int32_t tag, uint32_t src, uint32_t dst,
                     const void *p, size_t n, double timeout, mural_error *e)
{
    return send_frame(fd, tx, type, tag, src, dst, p, n, timeout, e);
}

static int recv_frame(int fd, seal_dir *rx, frame_hdr *h, void *buf, size_t cap, double timeout,
                      mural_error *e)
{
    double end = clock_now() + timeout;
    uint8_t b[FRAME_HDR], mac[SEAL_MAC];
    int rc = sock_read_full(fd, b, FRAME_HDR, timeout, e);
    if (rc) return rc;
    if ((rc = frame_decode(b, h, e)) != 0) return rc;
    if (rx ? !seal_flags_ok(h) : h->flags != 0)
        return err_set(e, MURAL_EAUTH, "%s frame %s", frame_type_name(h->type),
                       rx ? "not sealed" : "sealed where none was expected");
    if (h->len > cap)
        return err_set(e, MURAL_ERANGE, "%s payload of %u bytes exceeds %zu here",
                       frame_type_name(h->type), (unsigned)h->len, cap);
    double left = timeout < 0 ? -1 : end - clock_now();
    if (timeout >= 0 && left < 0) left = 0;
    if (h->len && (rc = sock_read_full(fd, buf, h->len, left, e)) != 0) return rc;
    if (!rx) return 0;
    if ((rc = sock_read_full(fd, mac, SEAL_MAC, left, e)) != 0) return rc;
    return seal_check(rx, b, buf, h->len, mac)
               ? 0 : err_set(e, MURAL_EAUTH, "%s frame with a wrong MAC", frame_type_name(h->type));
}

int link_recv(int fd, frame_hdr *h, void *buf, size_t cap, double timeout, mural_error *e)
{
    return recv_frame(fd, NULL, h, buf, cap, timeout, e);
}

int link_recv_sealed(int fd, seal_dir *rx, frame_hdr *h, void *buf, size_t cap, double timeout,
                     mural_error *e)
{
    return recv_frame(fd, rx, h, buf, cap, timeout, e);
}
