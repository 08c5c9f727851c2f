/* Blocking frame send/receive over sock_* helpers. */
#include "net/link.h"

#include <stdint.h>

#include "core/clock.h"
#include "net/sock.h"

int link_send(int fd, int type, int32_t tag, uint32_t src, uint32_t dst, const void *p,
              size_t n, double timeout, mural_error *e)
{
    if (n > frame_max_len(type))
        return err_set(e, MURAL_ERANGE, "%s payload of %zu bytes too large",
                       frame_type_name(type), n);
    frame_hdr h;
    uint8_t b[FRAME_HDR];
    frame_make(&h, type, tag, src, dst, (uint32_t)n);
    frame_encode(&h, b);
    struct iovec v[2] = { { b, FRAME_HDR }, { (void *)(uintptr_t)p, n } };
    return sock_writev_full(fd, v, n ? 2 : 1, timeout, e);
}

int link_recv(int fd, frame_hdr *h, void *buf, size_t cap, double timeout, mural_error *e)
{
    double end = clock_now() + timeout;
    uint8_t b[FRAME_HDR];
    int rc = sock_read_full(fd, b, FRAME_HDR, timeout, e);
    if (rc) return rc;
    if ((rc = frame_decode(b, h, e)) != 0) return rc;
    if (h->len > cap)
        return err_set(e, MURAL_ERANGE, "%s payload of %u bytes exceeds %zu here",
                       frame_type_name(h->type), (unsigned)h->len, cap);
    double left = timeout < 0 ? -1 : end - clock_now();
    if (timeout >= 0 && left < 0) left = 0;
    return h->len ? sock_read_full(fd, buf, h->len, left, e) : 0;
}
