/* libFuzzer target for the PNG decoder: any input must decode or fail with a MURAL_E* code,
 * never crash, leak or read out of bounds.  What decodes (if small) is re-encoded with
 * png_encode and decoded again, and must come back pixel for pixel. */
#include "core/err.h"
#include "core/image.h"
#include "core/mem.h"
#include "core/png.h"

#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    image im;
    mural_error e = { 0 };
    int rc = png_decode(data, size, &im, &e);
    if (rc != 0) {
        if (rc >= 0 || im.rgba8 != NULL || e.msg[0] == '\0') abort();
        return 0;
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
    return 0;
}
