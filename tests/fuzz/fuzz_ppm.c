/* libFuzzer target for the P5/P6 decoder: any input must decode or fail with a MURAL_E* code,
 * never crash, leak or read out of bounds.  What decodes is re-encoded as P6 and decoded
 * again, and must come back pixel for pixel (alpha is always 255). */
#include "core/err.h"
#include "core/image.h"
#include "core/mem.h"
#include "core/ppm.h"

#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    image im;
    mural_error e = { 0 };
    int rc = ppm_decode(data, size, &im, &e);
    if (rc != 0) {
        if (rc >= 0 || im.rgba8 != NULL || e.msg[0] == '\0') abort();
        return 0;
    }
    uint8_t *buf;
    size_t n;
    image back;
    if (ppm_encode(&im, &buf, &n, NULL) != 0) abort();
    if (ppm_decode(buf, n, &back, NULL) != 0) abort();
    if (back.width != im.width || back.height != im.height ||
        memcmp(back.rgba8, im.rgba8, (size_t)im.width * (size_t)im.height * 4) != 0)
        abort();
    image_fini(&back);
    mem_free(buf);
    image_fini(&im);
    return 0;
}
