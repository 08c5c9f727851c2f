/* libFuzzer target for the PNG decoder: any input must decode or fail with a MURAL_E* code,
 * never crash, leak or read out of bounds.  What decodes (if small) is re-encoded with
 * png_encode and decoded again, and must come back pixel for pixel.  Each input is tried
 * twice: as given, and with every chunk CRC recomputed, so that mutations get past the CRC
 * check and reach IHDR, PLTE/tRNS, inflate and unfiltering. */
#include "core/err.h"
#include "core/image.h"
#include "core/mem.h"
#include "core/png.h"

#include <stdlib.h>
#include <string.h>
#include <zlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void one(const uint8_t *data, size_t size)
{
    image im;
    mural_error e = { 0 };
    int rc = png_decode(data, size, &im, &e);
    if (rc != 0) {
        if (rc >= 0 || im.rgba8 != NULL || e.msg[0] == '\0') abort();
        return;
    }
    if ((long)im.width * im.height <= 65536) {
        uint8_t *buf;
        size_t n;
        image back;
        if (png_encode(&im, 1, 1, &buf, &n, NULL) != 0) abort();
        if (png_decode(buf, n, &back, NULL) != 0) abort();
        if (back.width != im.width || back.height != im.height ||
            memcmp(back.rgba8, im.rgba8, (size_t)im.width * (size_t)im.height * 4) != 0)
            abort();
        image_fini(&back);
        mem_free(buf);
    }
    image_fini(&im);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    one(data, size);
    if (size < 8) return 0;
    uint8_t *copy = malloc(size);
    if (!copy) return 0;
    memcpy(copy, data, size);
    for (size_t off = 8; size - off >= 12;) {
        size_t n = (size_t)copy[off] << 24 | (size_t)copy[off + 1] << 16 |
                   (size_t)copy[off + 2] << 8 | copy[off + 3];
        if (n > size - off - 12) break;
        uLong c = crc32(0L, copy + off + 4, (uInt)(4 + n));
        uint8_t *p = copy + off + 8 + n;
        p[0] = (uint8_t)(c >> 24); p[1] = (uint8_t)(c >> 16); p[2] = (uint8_t)(c >> 8);
        p[3] = (uint8_t)c;
        off += 12 + n;
    }
    one(copy, size);
    free(copy);
    return 0;
}
