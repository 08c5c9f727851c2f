/* libFuzzer target for NRRD files.  Every input is parsed as a header (nrrd_parse_header):
 * any byte string must give 0 or a negative MURAL_E* code, never a crash, and on success the
 * info must be within the documented limits.  An input that parses as an attached header
 * with a small grid is also written to a scratch file and loaded whole and as a sub-box, so
 * the raw and gzip decoders (byte/line skip, truncation, corrupt streams) are fuzzed too. */
#include "core/nrrd.h"
#include "core/volume.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_code(int r)
{
    if (r > 0 || r < -MURAL_ECODES) abort();
}

static void load_file(const uint8_t *data, size_t size, const nrrd_info *in, long long bytes)
{
    char path[64];
    snprintf(path, sizeof path, "/tmp/mural_fuzz_nrrd_%ld.nrrd", (long)getpid());
    FILE *f = fopen(path, "wb");
    if (!f) return;
    size_t put = fwrite(data, 1, size, f);
    fclose(f);
    if (put != size) { unlink(path); return; }
    volume v;
    mural_error e = { 0 };
    int r = nrrd_load(path, &v, &e);
    check_code(r);
    if (r == 0) {
        if ((long long)volume_bytes(&v) != bytes) abort();
        volume_fini(&v);
    } else if (v.data) {
        abort();   /* failure must leave the volume empty */
    }
    int lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        lo[a] = in->dim[a] / 3;
        hi[a] = in->dim[a] - in->dim[a] / 4;
    }
    r = nrrd_load_box(path, lo, hi, &v, &e);
    check_code(r);
    if (r == 0) volume_fini(&v);
    unlink(path);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    nrrd_info in;
    mural_error e = { 0 };
    int r = nrrd_parse_header((const char *)data, size, "fuzz.nrrd", &in, &e);
    check_code(r);
    if (r != 0) return 0;
    long long bytes = (long long)volume_type_size(in.type);
    for (int a = 0; a < 3; a++) {
        if (in.dim[a] < 1 || in.dim[a] > VOLUME_MAX_DIM || !(in.spacing[a] > 0)) abort();
        bytes *= in.dim[a];
    }
    if (bytes <= 0 || bytes > VOLUME_MAX_BYTES || in.data_offset > size) abort();
    if (!in.data_file[0] && bytes <= (1 << 20) && in.data_offset < size)
        load_file(data, size, &in, bytes);
    return 0;
}
