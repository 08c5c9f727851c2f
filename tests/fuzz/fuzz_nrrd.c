/* libFuzzer target for NRRD header parsing: any byte string must give 0 or a negative
 * MURAL_E* code, never a crash, and on success the info must be within the documented
 * limits.  The data after the header (attached samples) is not decoded here. */
#include "core/nrrd.h"
#include "core/volume.h"

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    nrrd_info in;
    mural_error e = { 0 };
    int r = nrrd_parse_header((const char *)data, size, "fuzz.nrrd", &in, &e);
    if (r > 0 || r < -MURAL_ECODES) abort();
    if (r == 0) {
        long long bytes = (long long)volume_type_size(in.type);
        for (int a = 0; a < 3; a++) {
            if (in.dim[a] < 1 || in.dim[a] > VOLUME_MAX_DIM || !(in.spacing[a] > 0))
                abort();
            bytes *= in.dim[a];
        }
        if (bytes <= 0 || bytes > VOLUME_MAX_BYTES || in.data_offset > size) abort();
    }
    return 0;
}
