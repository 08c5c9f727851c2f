/* Fuzz target: frame header validation followed by checked unpacking of the payload.  The
 * first 24 bytes are a header; if it validates, the payload (what follows, cut to the header's
 * length) is unpacked as a sequence of values whose types are chosen by the payload's own
 * bytes.  Nothing may read out of bounds, and every accepted value must leave the reader
 * inside the payload. */
#include <stdint.h>
#include <stdlib.h>

#include "net/frame.h"
#include "net/wire.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < FRAME_HDR) return 0;
    frame_hdr h;
    mural_error e = { 0 };
    if (frame_decode(data, &h, &e) != 0) return 0;
    if (h.len > frame_max_len(h.type)) abort();
    size_t n = size - FRAME_HDR;
    if (n > h.len) n = h.len;
    wire_reader r;
    wire_reader_init(&r, data + FRAME_HDR, n);
    uint8_t sel;
    while (wire_get_u8(&r, &sel, NULL) == 0) {
        int32_t i; uint32_t u; int64_t l; float f; double d; char s[64]; uint8_t b[64];
        const void *p; size_t len;
        int rc;
        switch (sel % 8) {
        case 0: rc = wire_get_i32(&r, &i, &e); break;
        case 1: rc = wire_get_u32(&r, &u, &e); break;
        case 2: rc = wire_get_i64(&r, &l, &e); break;
        case 3: rc = wire_get_float(&r, &f, &e); break;
        case 4: rc = wire_get_double(&r, &d, &e); break;
        case 5: rc = wire_get_str(&r, s, sizeof s, &e); break;
        case 6: rc = wire_get_bytes(&r, b, sizeof b, &len, &e); break;
        default:
            rc = wire_get_bytes_ref(&r, &p, &len, &e);
            if (rc == 0 && ((const uint8_t *)p + len > data + FRAME_HDR + n)) abort();
            break;
        }
        if (r.pos > r.len) abort();
        if (rc != 0 && rc != MURAL_ETRUNC && rc != MURAL_EFORMAT) abort();
    }
    return 0;
}
