/* NRRD sample loading (whole grid or a sub-box) and writing.
 *
 * Raw data is read with pread(2) in the largest contiguous runs the box allows: one read
 * when the box spans whole slabs, one per slab when it spans whole rows, else groups of rows
 * through a bounce buffer (or one read per row when rows lie far apart).
 * Gzip data cannot be seeked into, so it is inflated front to back; samples outside the box
 * go through a fixed 64 KiB scratch buffer and samples inside are inflated straight into the
 * volume, so memory use is the box plus two 64 KiB buffers whatever the file size.  zlib
 * allocates through core/mem.h so allocation-failure tests reach it too. */
#include "core/nrrd.h"
#include "core/err.h"
#include "core/fileio.h"
#include "core/mem.h"
#include "core/volume.h"
#include "core/nrrd_int.h"
#include "core/sample.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#define GAP_MAX (16 * 1024)     /* raw: read through gaps between rows up to this */
#define RUN_MAX (1024 * 1024)   /* raw: bounce buffer for grouped rows */

/* pread exactly n bytes at off; MURAL_ETRUNC if the file ends first. */
static int pread_full(int fd, void *buf, size_t n, off_t off, const char *name, mural_error *e)
{
    unsigned char *p = buf;
    while (n > 0) {
        ssize_t got = pread(fd, p, n, off);
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) return err_set(e, MURAL_EIO, "%s: read at byte %lld failed: %s", name,
                                    (long long)off, strerror(errno));
        if (got == 0) return err_set(e, MURAL_ETRUNC, "%s: expected %zu more bytes at byte "
                                     "%lld, got end of file", name, n, (long long)off);
        file_count_read((size_t)got);
        p += got;
        n -= (size_t)got;
        off += got;
    }
    return 0;
}

/* Advances *off past `lines` newline characters (the "line skip"). */
static int skip_lines(int fd, off_t *off, long long lines, const char *name, mural_error *e)
{
    unsigned char buf[4096];
    while (lines > 0) {
        ssize_t got = pread(fd, buf, sizeof buf, *off);
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) return err_set(e, MURAL_EIO, "%s: read failed: %s", name, strerror(errno));
        if (got == 0) return err_set(e, MURAL_ETRUNC, "%s: expected %lld more lines to skip "
                                     "(line skip), got end of file", name, lines);
        file_count_read((size_t)got);
        ssize_t i = 0;
        for (; i < got && lines > 0; i++)
            if (buf[i] == '\n') lines--;
        *off += i;
    }
    return 0;
}

/* ---- gzip input stream ---- */

typedef struct zin {
    z_stream      z;
    int           fd;
    off_t         off;          /* next compressed byte to read */
    int           eof, ended;   /* input exhausted; inflate reached a member's end */
    unsigned long long out;     /* decompressed bytes produced so far */
    const char   *name;
    mural_error  *e;
    unsigned char in[NRRD_CHUNK];
    unsigned char scratch[NRRD_CHUNK];
} zin;

static int zin_refill(zin *s)
{
    for (;;) {
        ssize_t got = pread(s->fd, s->in, sizeof s->in, s->off);
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) return err_set(s->e, MURAL_EIO, "%s: read failed: %s", s->name,
                                    strerror(errno));
        if (got == 0) s->eof = 1;
        file_count_read((size_t)got);
        s->off += got;
        s->z.next_in = s->in;
        s->z.avail_in = (uInt)got;
        return 0;
    }
}

static int zin_trunc(zin *s)
{
    return err_set(s->e, MURAL_ETRUNC, "%s: expected more gzip data after %llu decompressed "
                   "bytes, got end of file", s->name, s->out);
}

/* Inflates exactly n bytes into dst. */
static int zin_read(zin *s, unsigned char *dst, size_t n)
{
    while (n > 0) {
        int r;
        if (s->z.avail_in == 0 && !s->eof && (r = zin_refill(s)) != 0) return r;
        if (s->ended) {   /* concatenated gzip members are one stream */
            if (s->z.avail_in == 0) return zin_trunc(s);
            if (inflateReset(&s->z) != Z_OK)
                return err_set(s->e, MURAL_EFORMAT, "%s: inflateReset failed", s->name);
            s->ended = 0;
        }
        uInt want = n > (1u << 30) ? (1u << 30) : (uInt)n;
        s->z.next_out = dst;
        s->z.avail_out = want;
        int zr = inflate(&s->z, Z_NO_FLUSH);
        size_t made = want - s->z.avail_out;
        dst += made;
        n -= made;
        s->out += made;
        if (zr == Z_STREAM_END) { s->ended = 1; continue; }
        if (zr == Z_MEM_ERROR) return err_set(s->e, MURAL_ENOMEM, "%s: inflate out of memory",
                                              s->name);
        if (zr == Z_DATA_ERROR || zr == Z_NEED_DICT || zr == Z_STREAM_ERROR)
            return err_set(s->e, MURAL_EFORMAT, "%s: expected gzip data, got corrupt input "
                           "near compressed byte %lld (%s)", s->name,
                           (long long)(s->off - s->z.avail_in), s->z.msg ? s->z.msg : "?");
        if (made == 0 && s->eof && s->z.avail_in == 0) return zin_trunc(s);
    }
    return 0;
}

static int zin_skip(zin *s, unsigned long long n)
{
    while (n > 0) {
        size_t k = n > NRRD_CHUNK ? NRRD_CHUNK : (size_t)n;
        int r = zin_read(s, s->scratch, k);
        if (r != 0) return r;
        n -= k;
    }
    return 0;
}

static int load_gzip(int fd, off_t start, const nrrd_info *in, volume *v, const char *name,
                     mural_error *e)
{
    zin *s = mem_calloc(1, sizeof *s);
    if (!s) return err_set(e, MURAL_ENOMEM, "%s: out of memory", name);
    s->fd = fd;
    s->off = start;
    s->name = name;
    s->e = e;
    s->z.zalloc = mem_zalloc;
    s->z.zfree = mem_zfree;
    int r = 0;
    if (inflateInit2(&s->z, 16 + MAX_WBITS) != Z_OK) {
        mem_free(s);
        return err_set(e, MURAL_ENOMEM, "%s: inflateInit2 failed", name);
    }
    const unsigned long long es = sample_size(in->stored);
    const unsigned long long nx = (unsigned long long)in->dim[0], ny = (unsigned long long)in->dim[1];
    const unsigned long long row = nx * es, slab = ny * row;
    const int full_x = v->lo[0] == 0 && v->hi[0] == in->dim[0];
    const size_t bx = (size_t)(v->hi[0] - v->lo[0]) * es;
    unsigned char *dst = v->data;
    r = zin_skip(s, (unsigned long long)in->byte_skip + (unsigned long long)v->lo[2] * slab);
    for (int k = v->lo[2]; r == 0 && k < v->hi[2]; k++) {
        r = zin_skip(s, (unsigned long long)v->lo[1] * row);
        for (int j = v->lo[1]; r == 0 && j < v->hi[1]; j++) {
            if (full_x) {
                r = zin_read(s, dst, bx);
            } else if ((r = zin_skip(s, (unsigned long long)v->lo[0] * es)) == 0 &&
                       (r = zin_read(s, dst, bx)) == 0) {
                r = zin_skip(s, (nx - (unsigned long long)v->hi[0]) * es);
            }
            dst += bx;
        }
        /* Rows after the box in the last slab are never needed: stop there. */
        if (r == 0 && k + 1 < v->hi[2])
            r = zin_skip(s, (ny - (unsigned long long)v->hi[1]) * row);
    }
    inflateEnd(&s->z);
    mem_free(s);
    return r;
}

/* Deflate turns one stored bit into at most 258 bytes, so a gzip stream expands at most about
 * 1032:1 (the zlib FAQ's figure); the bound below adds headroom for rounding. */
#define GZIP_MAX_RATIO 1040LL

/* Checks, before the volume is allocated, that the file can hold the box [lo, hi): raw data
 * must have every sample byte; gzip data must have enough compressed bytes to expand to the
 * box's last sample at deflate's maximum ratio.  *base gets the raw data's first byte.  A
 * header declaring gigabytes over a short file is thus MURAL_ETRUNC without allocating. */
static int check_size(int fd, off_t start, const nrrd_info *in, const int lo[3],
                      const int hi[3], long long *base, const char *name, mural_error *e)
{
    (void)lo;
    struct stat st;
    if (fstat(fd, &st) != 0)
        return err_set(e, MURAL_EIO, "%s: fstat failed: %s", name, strerror(errno));
    const long long es = (long long)sample_size(in->stored);
    const long long nx = in->dim[0], ny = in->dim[1];
    const long long total = es * nx * ny * in->dim[2], size = (long long)st.st_size;
    if (in->gzip) {
        /* decompressed bytes up to the end of the box's last row */
        long long need = in->byte_skip +
                         (((long long)(hi[2] - 1) * ny + (hi[1] - 1)) * nx + hi[0]) * es;
        long long have = size - (long long)start;
        if (have < 0) have = 0;
        if (have * GZIP_MAX_RATIO < need)
            return err_set(e, MURAL_ETRUNC, "%s: expected gzip data that can expand to %lld "
                           "bytes (at least %lld compressed bytes from byte %lld), got a file "
                           "of %lld bytes", name, need, (need + GZIP_MAX_RATIO - 1) /
                           GZIP_MAX_RATIO, (long long)start, size);
        *base = (long long)start;
        return 0;
    }
    *base = in->byte_skip < 0 ? size - total : (long long)start + in->byte_skip;
    if (*base < (long long)start || size - *base < total)
        return err_set(e, MURAL_ETRUNC, "%s: expected %lld bytes of raw samples from byte %lld, "
                       "got a file of %lld bytes", name, total,
                       in->byte_skip < 0 ? (long long)start : *base, size);
    return 0;
}

static int load_raw(int fd, long long base, const nrrd_info *in, volume *v, const char *name,
                    mural_error *e)
{
    const long long es = (long long)sample_size(in->stored);
    const long long nx = in->dim[0], ny = in->dim[1];
    unsigned char *dst = v->data;
    const long long bx = (v->hi[0] - v->lo[0]) * es, by = v->hi[1] - v->lo[1];
    const int full_x = v->lo[0] == 0 && v->hi[0] == in->dim[0];
    const int full_y = v->lo[1] == 0 && v->hi[1] == in->dim[1];
    if (full_x && full_y)
        return pread_full(fd, dst, (size_t)(by * bx * (v->hi[2] - v->lo[2])),
                          (off_t)(base + v->lo[2] * ny * nx * es), name, e);
    if (full_x) {
        for (long long k = v->lo[2]; k < v->hi[2]; k++, dst += by * bx) {
            int r = pread_full(fd, dst, (size_t)(by * bx),
                               (off_t)(base + (k * ny + v->lo[1]) * nx * es), name, e);
            if (r != 0) return r;
        }
        return 0;
    }
    /* Rows narrower than the grid: when the gap between two rows is small, reading the gap
     * costs less than a system call per row (and the kernel reads those pages anyway), so
     * read groups of rows in one pread into a bounce buffer of at most RUN_MAX bytes. */
    const long long stride = nx * es;
    long long group = stride - bx <= GAP_MAX ? RUN_MAX / stride : 1;
    if (group > by) group = by;
    if (group < 1) group = 1;
    unsigned char *bounce = NULL;
    if (group > 1 && !(bounce = mem_alloc((size_t)((group - 1) * stride + bx))))
        return err_set(e, MURAL_ENOMEM, "%s: out of memory", name);
    int r = 0;
    for (long long k = v->lo[2]; r == 0 && k < v->hi[2]; k++) {
        for (long long j = v->lo[1]; r == 0 && j < v->hi[1]; j += group) {
            long long g = v->hi[1] - j < group ? v->hi[1] - j : group;
            off_t off = (off_t)(base + ((k * ny + j) * nx + v->lo[0]) * es);
            if (g == 1 || !bounce) {
                r = pread_full(fd, dst, (size_t)bx, off, name, e);
                dst += bx;
                continue;
            }
            r = pread_full(fd, bounce, (size_t)((g - 1) * stride + bx), off, name, e);
            for (long long i = 0; r == 0 && i < g; i++, dst += bx)
                memcpy(dst, bounce + i * stride, (size_t)bx);
        }
    }
    mem_free(bounce);
    return r;
}

/* Data path of a detached header: relative names are relative to the header's folder. */
static int data_path(const char *hpath, const char *file, char *buf, size_t cap,
                     mural_error *e)
{
    size_t dl = 0;
    if (file[0] != '/') {
        const char *slash = strrchr(hpath, '/');
        dl = slash ? (size_t)(slash - hpath) + 1 : 0;
    }
    size_t fl = strlen(file);
    if (dl + fl + 1 > cap)
        return err_set(e, MURAL_ERANGE, "%s: expected a data file path under %zu bytes, got "
                       "%zu", hpath, cap, dl + fl);
    memcpy(buf, hpath, dl);
    memcpy(buf + dl, file, fl + 1);
    return 0;
}

/* Loads box [lo, hi) of the file whose header is already parsed into *in. */
static int load_box(const char *path, const nrrd_info *in, const int lo[3], const int hi[3],
                    volume *out, mural_error *e)
{
    int r;
    for (int a = 0; a < 3; a++)
        if (lo[a] < 0 || hi[a] > in->dim[a] || lo[a] >= hi[a])
            return err_set(e, MURAL_EINVAL, "%s: expected a box inside %d x %d x %d, got axis "
                           "%d [%d, %d)", path, in->dim[0], in->dim[1], in->dim[2], a, lo[a],
                           hi[a]);
    char dpath[NRRD_PATH_MAX + 4096];
    const char *name = path;
    off_t start = (off_t)in->data_offset;
    if (in->data_file[0]) {
        if ((r = data_path(path, in->data_file, dpath, sizeof dpath, e)) != 0) return r;
        name = dpath;
        start = 0;
    }
    int fd = open(name, O_RDONLY);
    if (fd < 0) return err_set(e, MURAL_EIO, "%s: cannot open data file %s: %s", path, name,
                               strerror(errno));
    long long base = 0;
    if ((r = skip_lines(fd, &start, in->line_skip, name, e)) != 0 ||
        (r = check_size(fd, start, in, lo, hi, &base, name, e)) != 0) goto fail;
    r = volume_init(out, in->dim, lo, hi, in->type);
    const size_t es = sample_size(in->stored), n = r ? 0 : volume_bytes(out) /
                                                            volume_type_size(out->type);
    if (r == 0 && es > volume_type_size(out->type)) {   /* double: room to read, then narrow */
        void *wide = mem_realloc(out->data, n * es);
        if (wide) out->data = wide;
        else r = MURAL_ENOMEM;
    }
    if (r != 0) {
        err_set(e, r, "%s: cannot hold box of %d x %d x %d samples (%s)", path, hi[0] - lo[0],
                hi[1] - lo[1], hi[2] - lo[2], err_str(r));
        goto fail;
    }
    for (int a = 0; a < 3; a++) {
        out->spacing[a] = in->spacing[a];
        out->origin[a] = in->origin[a];
    }
    r = in->gzip ? load_gzip(fd, start, in, out, name, e) : load_raw(fd, base, in, out, name, e);
    if (r != 0) goto fail;
    sample_convert(out->data, n, in->stored, in->big_endian);
    if (es > volume_type_size(out->type)) {
        void *narrow = mem_realloc(out->data, volume_bytes(out));
        if (narrow) out->data = narrow;   /* else the wider block still holds the samples */
    }
    close(fd);
    return 0;
fail:
    volume_fini(out);
    close(fd);
    return r;
}

int nrrd_load_info_box(const char *path, const nrrd_info *in, const int lo[3],
                       const int hi[3], volume *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (!in || !sample_size(in->stored) || sample_vol_type(in->stored) != in->type)
        return err_set(e, MURAL_EINVAL, "%s: expected a sample layout (stored and loaded "
                       "types that agree)", path);
    return load_box(path, in, lo, hi, out, e);
}

int nrrd_load_box(const char *path, const int lo[3], const int hi[3], volume *out,
                  mural_error *e)
{
    memset(out, 0, sizeof *out);
    nrrd_info in;
    int r = nrrd_read_header(path, &in, e);
    return r != 0 ? r : load_box(path, &in, lo, hi, out, e);
}

int nrrd_load(const char *path, volume *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    nrrd_info in;
    int r = nrrd_read_header(path, &in, e);
    const int lo[3] = { 0, 0, 0 };
    return r != 0 ? r : load_box(path, &in, lo, in.dim, out, e);
}

/* ---- writing ---- */
