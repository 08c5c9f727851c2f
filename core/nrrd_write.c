/* Writing a volume as NRRD (raw or gzip-encoded data in the same file): what the tests and
 * benchmarks use to make data sets, and the inverse of core/nrrd_load.c. */
#include "core/nrrd.h"
#include "core/err.h"
#include "core/mem.h"
#include "core/nrrd_int.h"
#include "core/volume.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <zlib.h>

static int write_all(FILE *f, const void *p, size_t n, const char *path, mural_error *e)
{
    if (n && fwrite(p, 1, n, f) != n)
        return err_set(e, MURAL_EIO, "%s: write failed: %s", path, strerror(errno));
    return 0;
}

int nrrd_write(const char *path, const volume *v, int gzip, mural_error *e)
{
    static const char *const tname[] = { "", "uint8", "uint16", "float" };
    size_t es = v ? volume_type_size(v->type) : 0;
    if (!v || !v->data || !es || !volume_bytes(v))
        return err_set(e, MURAL_EINVAL, "%s: expected a volume holding samples", path);
    FILE *f = fopen(path, "wb");
    if (!f) return err_set(e, MURAL_EIO, "%s: cannot create: %s", path, strerror(errno));
    int n[3], zero = 1;
    double o[3];
    for (int a = 0; a < 3; a++) {
        n[a] = v->hi[a] - v->lo[a];
        o[a] = v->origin[a] + v->lo[a] * v->spacing[a];
        if (o[a] != 0.0) zero = 0;
    }
    fprintf(f, "NRRD0004\n# written by Mural\ntype: %s\ndimension: 3\nsizes: %d %d %d\n",
            tname[v->type], n[0], n[1], n[2]);
    if (zero)
        fprintf(f, "spacings: %.17g %.17g %.17g\n", v->spacing[0], v->spacing[1], v->spacing[2]);
    else
        fprintf(f, "space dimension: 3\nspace directions: (%.17g,0,0) (0,%.17g,0) (0,0,%.17g)\n"
                "space origin: (%.17g,%.17g,%.17g)\n", v->spacing[0], v->spacing[1],
                v->spacing[2], o[0], o[1], o[2]);
    fprintf(f, "endian: little\nencoding: %s\n\n", gzip ? "gzip" : "raw");

    int r = 0, swap = es > 1 && nrrd_host_big_endian();
    unsigned char *tmp = mem_alloc(2 * NRRD_CHUNK), *zout = tmp + NRRD_CHUNK;
    z_stream z;
    memset(&z, 0, sizeof z);
    z.zalloc = mem_zalloc;
    z.zfree = mem_zfree;
    if (!tmp) { r = err_set(e, MURAL_ENOMEM, "%s: out of memory", path); goto done; }
    if (gzip && deflateInit2(&z, 6, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
        mem_free(tmp);
        tmp = NULL;
        r = err_set(e, MURAL_ENOMEM, "%s: deflateInit2 failed", path);
        goto done;
    }
    const unsigned char *src = v->data;
    size_t left = volume_bytes(v);
    while (r == 0) {
        size_t k = left > NRRD_CHUNK ? NRRD_CHUNK : left;   /* NRRD_CHUNK is a multiple of es */
        memcpy(tmp, src, k);
        if (swap) nrrd_swap_bytes(tmp, k / es, es);
        src += k;
        left -= k;
        if (!gzip) {
            r = write_all(f, tmp, k, path, e);
            if (left == 0) break;
            continue;
        }
        z.next_in = tmp;
        z.avail_in = (uInt)k;
        int flush = left == 0 ? Z_FINISH : Z_NO_FLUSH, zr;
        do {
            z.next_out = zout;
            z.avail_out = NRRD_CHUNK;
            zr = deflate(&z, flush);
            r = write_all(f, zout, NRRD_CHUNK - z.avail_out, path, e);
        } while (r == 0 && (z.avail_out == 0 || (flush == Z_FINISH && zr != Z_STREAM_END)));
        if (left == 0) break;
    }
    if (gzip) deflateEnd(&z);
    mem_free(tmp);
done:
    if (fclose(f) != 0 && r == 0)
        r = err_set(e, MURAL_EIO, "%s: close failed: %s", path, strerror(errno));
    return r;
}
