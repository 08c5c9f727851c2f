/* VTK writers (core/vtk.h): legacy STRUCTURED_POINTS (ASCII or big-endian BINARY) and .vti
 * with appended raw or zlib-block data, for tests and conversions. */
#include "core/vtk.h"
#include "core/mem.h"

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <zlib.h>

static const char *legacy_name(sample_type t)
{
    static const char *const n[SMP_COUNT] = {
        [SMP_U8] = "unsigned_char", [SMP_I8] = "char", [SMP_U16] = "unsigned_short",
        [SMP_I16] = "short", [SMP_U32] = "unsigned_int", [SMP_I32] = "int",
        [SMP_F32] = "float", [SMP_F64] = "double" };
    return t > SMP_NONE && t < SMP_COUNT ? n[t] : NULL;
}

static const char *xml_name(sample_type t)
{
    static const char *const n[SMP_COUNT] = {
        [SMP_U8] = "UInt8", [SMP_I8] = "Int8", [SMP_U16] = "UInt16", [SMP_I16] = "Int16",
        [SMP_U32] = "UInt32", [SMP_I32] = "Int32", [SMP_F32] = "Float32", [SMP_F64] = "Float64" };
    return t > SMP_NONE && t < SMP_COUNT ? n[t] : NULL;
}

/* Sample value f as type t, in byte order big (1) or little (0), into out. */
static void encode(sample_type t, float f, int big, unsigned char *out)
{
    unsigned char b[8];
    size_t es = sample_size(t);
    switch (t) {
    case SMP_U8: { uint8_t x = (uint8_t)f; memcpy(b, &x, 1); break; }
    case SMP_I8: { int8_t x = (int8_t)f; memcpy(b, &x, 1); break; }
    case SMP_U16: { uint16_t x = (uint16_t)f; memcpy(b, &x, 2); break; }
    case SMP_I16: { int16_t x = (int16_t)f; memcpy(b, &x, 2); break; }
    case SMP_U32: { uint32_t x = (uint32_t)f; memcpy(b, &x, 4); break; }
    case SMP_I32: { int32_t x = (int32_t)f; memcpy(b, &x, 4); break; }
    case SMP_F32: memcpy(b, &f, 4); break;
    default: { double x = f; memcpy(b, &x, 8); break; }
    }
    const uint16_t one = 1;
    unsigned char h[2];
    memcpy(h, &one, 2);
    int host_big = h[0] == 0;
    for (size_t i = 0; i < es; i++) out[i] = big == host_big ? b[i] : b[es - 1 - i];
}

static int check(const volume *v, sample_type t, mural_error *e)
{
    if (!v || !v->data || !sample_size(t) || !volume_type_size(v->type))
        return err_set(e, MURAL_EINVAL, "vtk write: bad volume or type");
    return 0;
}

/* The box's samples as type t (byte order big), packed; *n gets the byte count. */
static unsigned char *pack(const volume *v, sample_type t, int big, size_t *n)
{
    size_t es = sample_size(t), count = volume_bytes(v) / volume_type_size(v->type);
    unsigned char *b = mem_alloc_array(count, es), *p = b;
    if (!b) return NULL;
    for (int k = v->lo[2]; k < v->hi[2]; k++)
        for (int j = v->lo[1]; j < v->hi[1]; j++)
            for (int i = v->lo[0]; i < v->hi[0]; i++, p += es)
                encode(t, volume_get(v, i, j, k), big, p);
    *n = count * es;
    return b;
}

int vtk_write_legacy(const char *path, const volume *v, sample_type t, int binary,
                     mural_error *e)
{
    int rc = check(v, t, e);
    if (rc) return rc;
    FILE *f = fopen(path, "wb");
    if (!f) return err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno));
    int n[3];
    double org[3];
    for (int a = 0; a < 3; a++) {
        n[a] = v->hi[a] - v->lo[a];
        org[a] = v->origin[a] + v->lo[a] * v->spacing[a];
    }
    int bad = fprintf(f, "# vtk DataFile Version 3.0\nwritten by Mural\n%s\nDATASET "
                      "STRUCTURED_POINTS\nDIMENSIONS %d %d %d\nSPACING %.17g %.17g %.17g\n"
                      "ORIGIN %.17g %.17g %.17g\nPOINT_DATA %lld\nSCALARS values %s 1\n"
                      "LOOKUP_TABLE default\n", binary ? "BINARY" : "ASCII", n[0], n[1], n[2],
                      v->spacing[0], v->spacing[1], v->spacing[2], org[0], org[1], org[2],
                      (long long)n[0] * n[1] * n[2], legacy_name(t)) < 0;
    if (binary) {
        size_t len = 0;
        unsigned char *b = pack(v, t, 1, &len);
        if (!b) { fclose(f); return err_set(e, MURAL_ENOMEM, "%s: out of memory", path); }
        bad |= fwrite(b, 1, len, f) != len;
        bad |= fputc('\n', f) == EOF;
        mem_free(b);
    } else {
        long c = 0;
        for (int k = v->lo[2]; k < v->hi[2] && !bad; k++)
            for (int j = v->lo[1]; j < v->hi[1]; j++)
                for (int i = v->lo[0]; i < v->hi[0]; i++) {
                    float x = volume_get(v, i, j, k);
                    if (t == SMP_F32 || t == SMP_F64) bad |= fprintf(f, "%.9g", x) < 0;
                    else bad |= fprintf(f, "%.0f", (double)x) < 0;
                    bad |= fputc(++c % 9 ? ' ' : '\n', f) == EOF;
                }
        bad |= fputc('\n', f) == EOF;
    }
    if (fclose(f) != 0) bad = 1;
    return bad ? err_set(e, MURAL_EIO, "%s: write failed", path) : 0;
}

static void put_word(unsigned char *p, unsigned long long u, int hb)
{
    for (int i = 0; i < hb; i++) p[i] = (unsigned char)(u >> (8 * i));
}

int vtk_write_vti(const char *path, const volume *v, sample_type t, int zlib, int hb,
                  size_t block, mural_error *e)
{
    int rc = check(v, t, e);
    if (rc) return rc;
    if ((hb != 4 && hb != 8) || (zlib && block == 0))
        return err_set(e, MURAL_EINVAL, "vtk write: header bytes 4 or 8, a block size > 0");
    size_t len = 0;
    unsigned char *b = pack(v, t, 0, &len);
    if (!b) return err_set(e, MURAL_ENOMEM, "%s: out of memory", path);
    FILE *f = fopen(path, "wb");
    if (!f) { mem_free(b); return err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno)); }
    double org[3];
    for (int a = 0; a < 3; a++) org[a] = v->origin[a];
    int bad = fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" "
                      "byte_order=\"LittleEndian\" header_type=\"%s\"%s>\n"
                      "  <ImageData WholeExtent=\"%d %d %d %d %d %d\" Origin=\"%.17g %.17g "
                      "%.17g\" Spacing=\"%.17g %.17g %.17g\">\n"
                      "    <Piece Extent=\"%d %d %d %d %d %d\">\n"
                      "      <PointData Scalars=\"values\">\n"
                      "        <DataArray type=\"%s\" Name=\"values\" format=\"appended\" "
                      "offset=\"0\"/>\n      </PointData>\n      <CellData>\n      </CellData>\n"
                      "    </Piece>\n  </ImageData>\n  <AppendedData encoding=\"raw\">\n   _",
                      hb == 8 ? "UInt64" : "UInt32",
                      zlib ? " compressor=\"vtkZLibDataCompressor\"" : "",
                      v->lo[0], v->hi[0] - 1, v->lo[1], v->hi[1] - 1, v->lo[2], v->hi[2] - 1,
                      org[0], org[1], org[2], v->spacing[0], v->spacing[1], v->spacing[2],
                      v->lo[0], v->hi[0] - 1, v->lo[1], v->hi[1] - 1, v->lo[2], v->hi[2] - 1,
                      xml_name(t)) < 0;
    unsigned char h[8];
    if (!zlib) {
        put_word(h, len, hb);
        bad |= fwrite(h, 1, (size_t)hb, f) != (size_t)hb || fwrite(b, 1, len, f) != len;
    } else {
        size_t nb = (len + block - 1) / block, last = len - (nb - 1) * block;
        unsigned long long *cs = mem_calloc(nb, sizeof *cs);
        uLongf cap = compressBound((uLong)block);
        unsigned char *c = mem_alloc(nb * (size_t)cap);
        if (!cs || !c) {
            mem_free(cs); mem_free(c); mem_free(b); fclose(f);
            return err_set(e, MURAL_ENOMEM, "%s: out of memory", path);
        }
        for (size_t i = 0; i < nb; i++) {
            uLongf n = cap;
            size_t bl = i + 1 == nb ? last : block;
            if (compress2(c + i * cap, &n, b + i * block, (uLong)bl, 6) != Z_OK) bad = 1;
            cs[i] = n;
        }
        put_word(h, nb, hb);
        bad |= fwrite(h, 1, (size_t)hb, f) != (size_t)hb;
        put_word(h, block, hb);
        bad |= fwrite(h, 1, (size_t)hb, f) != (size_t)hb;
        put_word(h, last == block ? 0 : last, hb);
        bad |= fwrite(h, 1, (size_t)hb, f) != (size_t)hb;
        for (size_t i = 0; i < nb; i++) {
            put_word(h, cs[i], hb);
            bad |= fwrite(h, 1, (size_t)hb, f) != (size_t)hb;
        }
        for (size_t i = 0; i < nb; i++)
            bad |= fwrite(c + i * cap, 1, (size_t)cs[i], f) != cs[i];
        mem_free(cs);
        mem_free(c);
    }
    bad |= fprintf(f, "\n  </AppendedData>\n</VTKFile>\n") < 0;
    mem_free(b);
    if (fclose(f) != 0) bad = 1;
    return bad ? err_set(e, MURAL_EIO, "%s: write failed", path) : 0;
}
