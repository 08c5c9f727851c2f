/* mural-fmtconv: writes the files the format integration test (tests/integration/formats.sh)
 * compares, with the library's loaders and writers.
 *
 *   mural-fmtconv mesh IN.ply|IN.obj OUT.stl ascii|binary
 *   mural-fmtconv volume IN OUT TYPE [ENC]   IN: .nrrd .nhdr .vtk .vti; OUT by extension:
 *       .nrrd (raw; ENC big for big-endian), .vtk (ENC ascii|binary), .vti (ENC raw|zlib);
 *       TYPE: int8 uint8 int16 uint16 int32 uint32 float double (values cast to it)
 *   mural-fmtconv gen OUT.nrrd N            an N^3 uint16 volume of smooth blobs, 0..1000
 *   mural-fmtconv info IN                   "DX DY DZ TYPE MIN MAX" of a volume file
 * Exit 0 on success, 1 with a message on stderr. */
#include "core/err.h"
#include "core/mesh.h"
#include "core/nrrd.h"
#include "core/obj.h"
#include "core/fileio.h"
#include "core/ply.h"
#include "core/sample.h"
#include "core/stl.h"
#include "core/volume.h"
#include "core/vtk.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int die(const char *what, const mural_error *e)
{
    fprintf(stderr, "mural-fmtconv: %s: %s\n", what, e ? e->msg : "bad arguments");
    return 1;
}

static int load(const char *p, volume *v, mural_error *e)
{
    if (file_has_suffix(p, ".vtk") || file_has_suffix(p, ".vti")) return vtk_load(p, v, e);
    return nrrd_load(p, v, e);
}

static sample_type type_of(const char *s)
{
    for (sample_type t = SMP_U8; t < SMP_COUNT; t++)
        if (!strcmp(s, sample_name(t))) return t;
    return SMP_NONE;
}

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
    for (size_t i = 0; i < es; i++) out[i] = big == (h[0] == 0) ? b[i] : b[es - 1 - i];
}

static int write_nrrd(const char *p, const volume *v, sample_type t, int big)
{
    FILE *f = fopen(p, "wb");
    if (!f) return 1;
    fprintf(f, "NRRD0004\ntype: %s\ndimension: 3\nsizes: %d %d %d\nspace dimension: 3\n"
            "space directions: (%.17g,0,0) (0,%.17g,0) (0,0,%.17g)\nspace origin: (%.17g,%.17g,"
            "%.17g)\nendian: %s\nencoding: raw\n\n", sample_name(t), v->dim[0], v->dim[1],
            v->dim[2], v->spacing[0], v->spacing[1], v->spacing[2], v->origin[0], v->origin[1],
            v->origin[2], big ? "big" : "little");
    unsigned char b[8];
    for (int k = 0; k < v->dim[2]; k++)
        for (int j = 0; j < v->dim[1]; j++)
            for (int i = 0; i < v->dim[0]; i++) {
                encode(t, volume_get(v, i, j, k), big, b);
                fwrite(b, 1, sample_size(t), f);
            }
    return fclose(f) != 0;
}

int main(int argc, char **argv)
{
    mural_error e = { 0 };
    if (argc == 5 && !strcmp(argv[1], "mesh")) {
        mesh m;
        int rc = file_has_suffix(argv[2], ".obj") ? obj_load(argv[2], &m, &e)
                                                   : ply_load(argv[2], &m, &e);
        if (!rc) rc = stl_write(argv[3], &m, !strcmp(argv[4], "binary"), &e);
        mesh_fini(&m);
        return rc ? die(argv[2], &e) : 0;
    }
    if ((argc == 5 || argc == 6) && !strcmp(argv[1], "volume")) {
        sample_type t = type_of(argv[4]);
        const char *enc = argc == 6 ? argv[5] : "";
        if (t == SMP_NONE) return die(argv[4], NULL);
        volume v;
        if (load(argv[2], &v, &e)) return die(argv[2], &e);
        int rc = 0;
        if (file_has_suffix(argv[3], ".vtk"))
            rc = vtk_write_legacy(argv[3], &v, t, strcmp(enc, "ascii") != 0, &e);
        else if (file_has_suffix(argv[3], ".vti"))
            rc = vtk_write_vti(argv[3], &v, t, !strcmp(enc, "zlib"), !strcmp(enc, "zlib") ? 8 : 4,
                               32768, &e);
        else
            rc = write_nrrd(argv[3], &v, t, !strcmp(enc, "big"));
        volume_fini(&v);
        return rc ? die(argv[3], &e) : 0;
    }
    if (argc == 4 && !strcmp(argv[1], "gen")) {
        int n = atoi(argv[3]);
        if (n < 2 || n > 512) return die("N", NULL);
        volume v;
        const int dim[3] = { n, n, n }, lo[3] = { 0, 0, 0 };
        if (volume_init(&v, dim, lo, dim, VOL_U16)) return die("gen", NULL);
        for (int a = 0; a < 3; a++) {
            v.spacing[a] = 2.0 / (n - 1);
            v.origin[a] = -1.0;
        }
        v.spacing[2] *= 1.5;   /* anisotropic, as CT */
        const double c[3][4] = { { -0.3, 0.1, 0.0, 0.35 }, { 0.35, -0.2, 0.3, 0.3 },
                                 { 0.1, 0.4, -0.4, 0.25 } };
        for (int k = 0; k < n; k++)
            for (int j = 0; j < n; j++)
                for (int i = 0; i < n; i++) {
                    double x = v.origin[0] + i * v.spacing[0], y = v.origin[1] + j * v.spacing[1],
                           z = v.origin[2] + k * v.spacing[2], s = 0;
                    for (int b = 0; b < 3; b++) {
                        double d2 = (x - c[b][0]) * (x - c[b][0]) + (y - c[b][1]) * (y - c[b][1]) +
                                    (z - c[b][2]) * (z - c[b][2]);
                        s += exp(-d2 / (c[b][3] * c[b][3]));
                    }
                    volume_set(&v, i, j, k, (float)floor(1000.0 * (s > 1 ? 1 : s) + 0.5));
                }
        int rc = nrrd_write(argv[2], &v, 0, &e);
        volume_fini(&v);
        return rc ? die(argv[2], &e) : 0;
    }
    if (argc == 3 && !strcmp(argv[1], "info")) {
        volume v;
        if (load(argv[2], &v, &e)) return die(argv[2], &e);
        float mn = INFINITY, mx = -INFINITY;
        for (int k = 0; k < v.dim[2]; k++)
            for (int j = 0; j < v.dim[1]; j++)
                for (int i = 0; i < v.dim[0]; i++) {
                    float x = volume_get(&v, i, j, k);
                    if (x < mn) mn = x;
                    if (x > mx) mx = x;
                }
        printf("%d %d %d %d %g %g\n", v.dim[0], v.dim[1], v.dim[2], (int)v.type, mn, mx);
        volume_fini(&v);
        return 0;
    }
    fprintf(stderr, "usage: mural-fmtconv mesh IN OUT.stl ascii|binary | volume IN OUT TYPE "
            "[ENC] | gen OUT.nrrd N | info IN\n");
    return 1;
}
