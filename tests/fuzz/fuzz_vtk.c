/* libFuzzer target for VTK image data (core/vtk.h).  Every input is parsed as a legacy
 * header (when it starts with "# vtk") or as the XML part of a .vti: any byte string must
 * give 0 or a negative MURAL_E* code, never a crash, and on success the grid must be within
 * the documented limits.  An input whose grid is small is also written to a scratch file
 * and loaded whole and as a sub-box, so the raw, ASCII, base64 and zlib-block readers are
 * fuzzed too. */
#include "core/vtk.h"
#include "core/volume.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_code(int r)
{
    if (r > 0 || r < -MURAL_ECODES) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    vtk_info in;
    mural_error e = { 0 };
    int legacy = size >= 5 && !memcmp(data, "# vtk", 5);
    int r = legacy ? vtk_parse_legacy((const char *)data, size, "fuzz.vtk", &in, &e)
                   : vtk_parse_xml((const char *)data, size, "fuzz.vti", &in, &e);
    check_code(r);
    if (r != 0) return 0;
    long long bytes = (long long)volume_type_size(in.type);
    for (int a = 0; a < 3; a++) {
        if (in.dim[a] < 1 || in.dim[a] > VOLUME_MAX_DIM || !(in.spacing[a] > 0)) abort();
        bytes *= in.dim[a];
    }
    if (bytes <= 0 || bytes > VOLUME_MAX_BYTES || in.offset < 0) abort();
    if (bytes > (1 << 20)) return 0;
    char path[64];
    snprintf(path, sizeof path, "/tmp/mural_fuzz_vtk_%ld.%s", (long)getpid(),
             legacy ? "vtk" : "vti");
    FILE *f = fopen(path, "wb");
    if (!f) return 0;
    size_t put = fwrite(data, 1, size, f);
    fclose(f);
    if (put == size) {
        volume v;
        r = vtk_load(path, &v, &e);
        check_code(r);
        if (r == 0) {
            if ((long long)volume_bytes(&v) != bytes) abort();
            volume_fini(&v);
        } else if (v.data) {
            abort();   /* failure must leave the volume empty */
        }
        int lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = in.dim[a] / 3;
            hi[a] = in.dim[a] - in.dim[a] / 4;
        }
        r = vtk_load_box(path, lo, hi, &v, &e);
        check_code(r);
        if (r == 0) volume_fini(&v);
    }
    unlink(path);
    return 0;
}
