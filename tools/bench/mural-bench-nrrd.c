/* Benchmark for core/nrrd.h: how much of a whole-volume load a sort-last node's sub-box load
 * costs, for gzip (streamed, cannot seek) and raw (pread of the box's rows) data.
 *
 * Usage: mural-bench-nrrd [file.nhdr|file.nrrd] [repeats]   (default tests/data/liver.nhdr, 5)
 * Prints the median time of each load and its ratio to the whole load of the same encoding,
 * both measured in this run.  The raw copy is written with nrrd_write to a temporary file
 * that is removed afterwards.  Not a test: it never fails on a slow number. */
#include "core/clock.h"
#include "core/err.h"
#include "core/nrrd.h"
#include "core/volume.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Median seconds of `reps` loads of box [lo,hi) of path; < 0 on error (printed). */
static double time_box(const char *path, const int lo[3], const int hi[3], int reps)
{
    double t[64];
    for (int i = 0; i < reps; i++) {
        volume v;
        mural_error e = { 0 };
        double t0 = clock_now();
        int r = nrrd_load_box(path, lo, hi, &v, &e);
        t[i] = clock_now() - t0;
        if (r != 0) { fprintf(stderr, "mural-bench-nrrd: %s\n", err_text(&e, r)); return -1; }
        volume_fini(&v);
    }
    qsort(t, (size_t)reps, sizeof t[0], cmp);
    return t[reps / 2];
}

static void row(const char *what, double t, double base, long long samples, long long all)
{
    printf("  %-44s %8.2f ms  ratio %.3f  (%.1f%% of the samples)\n", what, t * 1e3, t / base,
           100.0 * (double)samples / (double)all);
}

static long long count(const int lo[3], const int hi[3])
{
    return (long long)(hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "tests/data/liver.nhdr";
    int reps = argc > 2 ? atoi(argv[2]) : 5;
    if (reps < 1 || reps > 64) { fprintf(stderr, "mural-bench-nrrd: repeats 1..64\n"); return 2; }
    nrrd_info in;
    mural_error e = { 0 };
    int r = nrrd_read_header(path, &in, &e);
    if (r != 0) { fprintf(stderr, "mural-bench-nrrd: %s\n", err_text(&e, r)); return 1; }
    const int *d = in.dim, zero[3] = { 0, 0, 0 };
    const int q1[3] = { d[0], d[1], d[2] / 4 > 0 ? d[2] / 4 : 1 };
    const int q4lo[3] = { 0, 0, d[2] - q1[2] };
    const int ilo[3] = { d[0] * 3 / 8, d[1] * 3 / 8, d[2] * 3 / 8 };
    const int ihi[3] = { d[0] * 5 / 8 + 1, d[1] * 5 / 8 + 1, d[2] * 5 / 8 + 1 };
    long long all = count(zero, d);
    printf("nrrd %s: %d x %d x %d, %s, %d repeats, median times\n", path, d[0], d[1], d[2],
           in.gzip ? "gzip" : "raw", reps);

    /* A raw and a gzip copy, so both encodings are measured whatever the input is. */
    volume v;
    if ((r = nrrd_load(path, &v, &e)) != 0) {
        fprintf(stderr, "mural-bench-nrrd: %s\n", err_text(&e, r));
        return 1;
    }
    char raw[64], gz[64];
    snprintf(raw, sizeof raw, "/tmp/mural-bench-nrrd-%ld.raw.nrrd", (long)getpid());
    snprintf(gz, sizeof gz, "/tmp/mural-bench-nrrd-%ld.gz.nrrd", (long)getpid());
    r = nrrd_write(raw, &v, 0, &e);
    if (r == 0) r = nrrd_write(gz, &v, 1, &e);
    volume_fini(&v);
    if (r != 0) {
        fprintf(stderr, "mural-bench-nrrd: %s\n", err_text(&e, r));
        unlink(raw);
        unlink(gz);
        return 1;
    }
    int rc = 0;
    const char *files[2] = { gz, raw }, *names[2] = { "gzip", "raw" };
    for (int f = 0; f < 2 && rc == 0; f++) {
        double base = time_box(files[f], zero, d, reps);
        double a = time_box(files[f], zero, q1, reps);
        double b = time_box(files[f], q4lo, d, reps);
        double c = time_box(files[f], ilo, ihi, reps);
        if (base < 0 || a < 0 || b < 0 || c < 0) { rc = 1; break; }
        printf(" %s (written by nrrd_write):\n", names[f]);
        row("whole volume (baseline)", base, base, all, all);
        row("first quarter of the slabs", a, base, count(zero, q1), all);
        row("last quarter of the slabs", b, base, count(q4lo, d), all);
        row("inner box, a quarter of each axis", c, base, count(ilo, ihi), all);
    }
    unlink(raw);
    unlink(gz);
    return rc;
}
