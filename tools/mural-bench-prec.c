/* mural-bench-prec: encode/decode throughput of the wire precisions of core/prec (float
 * passthrough, half, u8) against memcpy of the same float plane, measured in the same run.
 *
 * The plane is 1024x1024 premultiplied RGBA float pixels (16 MiB), every pixel active with
 * random colour and alpha, the way a volume renderer's partial image looks in its busy part.
 * Figures are Mpixel/s and the ratio of memcpy's time (16 bytes a pixel copied) to the
 * converter's time, so 1.00 means "as fast as copying the floats"; each is the best of REPS
 * repetitions, jobs interleaved so they see the same machine load.
 * Usage: mural-bench-prec [reps]  (default 7).  Not a test: it never fails on a slow figure. */
#include "core/clock.h"
#include "core/mem.h"
#include "core/prec.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NPIX ((size_t)1024 * 1024)
#define RAW  (NPIX * 16)

static int reps = 7;
static volatile uint8_t sink;

static uint32_t rng = 2463534242u;
static uint32_t rnd(void)
{
    rng ^= rng << 13; rng ^= rng >> 17; rng ^= rng << 5;
    return rng;
}

typedef struct ctx { int prec; float *src, *back; uint8_t *wire, *copy; } ctx;

static void do_memcpy(void *p)
{
    ctx *c = p;
    memcpy(c->copy, c->src, RAW);
    sink ^= c->copy[RAW / 3];
}
static void do_encode(void *p)
{
    ctx *c = p;
    if (prec_encode(c->prec, c->src, NPIX, c->wire)) abort();
    sink ^= c->wire[NPIX];
}
static void do_decode(void *p)
{
    ctx *c = p;
    if (prec_decode(c->prec, c->wire, NPIX, c->back)) abort();
    sink ^= (uint8_t)c->back[NPIX / 2];
}

/* Times every job round-robin, reps rounds, each measurement at least 30 ms long, keeping
 * each job's best seconds per call. */
typedef void (*bench_fn)(void *ctx);
typedef struct job { bench_fn fn; void *ctx; double best; } job;
static void best_times(job *jobs, int nj)
{
    for (int j = 0; j < nj; j++) jobs[j].best = 1e30;
    for (int r = 0; r < reps; r++)
        for (int j = 0; j < nj; j++) {
            int calls = 0;
            double t0 = clock_now(), t;
            do { jobs[j].fn(jobs[j].ctx); calls++; t = clock_now() - t0; } while (t < 0.03);
            if (t / calls < jobs[j].best) jobs[j].best = t / calls;
        }
}

int main(int argc, char **argv)
{
    if (argc > 1) {
        reps = atoi(argv[1]);
        if (reps < 1 || reps > 1000) { fprintf(stderr, "usage: %s [reps 1..1000]\n", argv[0]); return 2; }
    }
    float *src = mem_alloc(RAW), *back = mem_alloc(RAW);
    uint8_t *copy = mem_alloc(RAW), *wire[3];
    if (!src || !back || !copy) { fprintf(stderr, "out of memory\n"); return 1; }
    for (size_t i = 0; i < NPIX; i++) {
        float a = (float)(rnd() % 65536) / 65535.0f;
        for (int k = 0; k < 3; k++) src[4 * i + k] = a * (float)(rnd() % 65536) / 65535.0f;
        src[4 * i + 3] = a;
    }
    ctx cs[3];
    job jobs[7];
    cs[0].prec = PREC_FLOAT; cs[1].prec = PREC_HALF; cs[2].prec = PREC_U8;
    jobs[0] = (job){ do_memcpy, &cs[0], 0 };
    for (int k = 0; k < 3; k++) {
        wire[k] = mem_alloc(NPIX * prec_pixel_size(cs[k].prec));
        if (!wire[k]) { fprintf(stderr, "out of memory\n"); return 1; }
        cs[k].src = src; cs[k].back = back; cs[k].wire = wire[k]; cs[k].copy = copy;
        do_encode(&cs[k]);                    /* the decoder's input */
        jobs[1 + 2 * k] = (job){ do_encode, &cs[k], 0 };
        jobs[2 + 2 * k] = (job){ do_decode, &cs[k], 0 };
    }
    best_times(jobs, 7);
    double tm = jobs[0].best;
    printf("prec: %zu RGBA float pixels (%zu MiB), best of %d; ratio = memcpy time / time\n",
           NPIX, RAW >> 20, reps);
    printf("  %-10s %6s %12s %8s %12s %8s\n", "precision", "B/px", "enc Mpx/s", "ratio",
           "dec Mpx/s", "ratio");
    printf("  %-10s %6d %12.0f %8.2f %12s %8s\n", "memcpy", 16, NPIX / tm / 1e6, 1.0, "", "");
    for (int k = 0; k < 3; k++) {
        double te = jobs[1 + 2 * k].best, td = jobs[2 + 2 * k].best;
        printf("  %-10s %6zu %12.0f %8.2f %12.0f %8.2f\n", prec_name(cs[k].prec),
               prec_pixel_size(cs[k].prec), NPIX / te / 1e6, tm / te, NPIX / td / 1e6, tm / td);
    }
    for (int k = 0; k < 3; k++) mem_free(wire[k]);
    mem_free(src); mem_free(back); mem_free(copy);
    return 0;
}
