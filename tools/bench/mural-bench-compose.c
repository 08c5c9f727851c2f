/* mural-bench-compose: sort-last compositing over the in-process communicator (P threads
 * of this process, so it measures the algorithms and the codec, not a network).
 *
 * For P = 2, 4, 8 and frame sizes 512^2 and 1024^2 (2048^2 with -l), every strategy and
 * both wire codecs composite RGBA8+depth images of two kinds: "dense", every rank a full
 * frame of active pixels, and "sparse", every rank a disk covering its share of the frame
 * inside its bounding rectangle, the way a kd partition's pieces look.  Printed per row:
 * best-of-REPS wall time, that time over the serial reference composite of the same images
 * (comp_reference, measured in the same run), the largest number of bytes one rank sent,
 * and that over the per-rank lower bound for dense full frames: every pixel of the final
 * frame needs the other P-1 contributions moved to one place and the result moved to the
 * root, (P-1)/P + 1/P = 1 frame of 8-byte pixels per rank.  Then, from the same best
 * repetition, the mean bytes per rank, and the largest and the summed thread CPU time of the
 * ranks' calls (on a machine with fewer cores than P the wall time mostly measures waiting
 * for a core; CPU time is the work).  -d: dense images only.
 * Output: CSV on stdout (header first).  Usage: mural-bench-compose [-l] [-d] [reps]. */
#include "core/clock.h"
#include "core/image.h"
#include "core/mem.h"
#include "net/comm.h"
#include "net/comm_local.h"
#include "render/compose/compose.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAXP 8

typedef struct bench {
    const comp_strategy *s;
    comp_params          p;
    image               *in;
    image                out[MAXP];
    comp_stats           st[MAXP];
    double               cpu[MAXP];     /* thread CPU seconds of each rank's call */
} bench;

static bench *cur;

static int body(comm *c, void *arg)
{
    (void)arg;
    int r = comm_rank(c);
    double t0 = clock_thread_cpu();
    int rc = comp_run(cur->s, c, &cur->p, &cur->in[r], &cur->out[r], &cur->st[r], NULL);
    cur->cpu[r] = clock_thread_cpu() - t0;
    return rc;
}

static int make_inputs(image *in, int P, int n, int sparse)
{
    for (int r = 0; r < P; r++) {
        memset(&in[r], 0, sizeof in[r]);
        int w = n, h = n, x0 = 0, y0 = 0;
        if (sparse) {   /* a grid of P cells; rank r's disk fills cell r */
            int gx = (int)ceil(sqrt((double)P)), gy = (P + gx - 1) / gx;
            w = n / gx;
            h = n / gy;
            x0 = (r % gx) * w;
            y0 = (r / gx) * h;
        }
        if (image_init(&in[r], w, h, IMG_RGBA8 | IMG_DEPTH)) return -1;
        in[r].x = x0;
        in[r].y = y0;
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++) {
                size_t i = (size_t)y * w + x;
                double dx = (x + 0.5) / w - 0.5, dy = (y + 0.5) / h - 0.5;
                if (sparse && dx * dx + dy * dy > 0.25) continue;
                in[r].depth[i] = (float)(0.2 + 0.6 * fabs(dx + dy) + 0.01 * r);
                in[r].rgba8[4 * i] = (uint8_t)(40 * r);
                in[r].rgba8[4 * i + 1] = (uint8_t)x;
                in[r].rgba8[4 * i + 2] = (uint8_t)y;
                in[r].rgba8[4 * i + 3] = 255;
            }
    }
    return 0;
}

int main(int argc, char **argv)
{
    int reps = 3, large = 0, dense_only = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-l") == 0) large = 1;
        else if (strcmp(argv[i], "-d") == 0) dense_only = 1;
        else if (atoi(argv[i]) > 0) reps = atoi(argv[i]);
        else {
            fprintf(stderr, "usage: mural-bench-compose [-l] [-d] [reps]\n");
            return 2;
        }
    }
    const int ps[] = { 2, 4, 8 }, sizes[] = { 512, 1024, 2048 };
    static bench b;
    image in[MAXP];
    printf("P,size,images,strategy,wire,seconds,ratio_to_serial,max_bytes_per_rank,ratio_to_bound,mean_bytes_per_rank,cpu_max_s,cpu_total_s\n");
    for (size_t si = 0; si < (large ? 3u : 2u); si++)
        for (size_t pi = 0; pi < 3; pi++)
            for (int sparse = 0; sparse < (dense_only ? 1 : 2); sparse++) {
                int P = ps[pi], n = sizes[si];
                if (make_inputs(in, P, n, sparse)) {
                    fprintf(stderr, "out of memory\n");
                    return 1;
                }
                comp_params p = { COMP_DEPTH, n, n, 0, NULL, 0, 0, 0, 0, 0, 0 };
                double serial = INFINITY;
                for (int k = 0; k < reps; k++) {
                    image ref;
                    double t0 = clock_now();
                    if (comp_reference(&p, in, P, &ref)) return 1;
                    double t = clock_now() - t0;
                    if (t < serial) serial = t;
                    image_fini(&ref);
                }
                for (int s = 0; s < comp_strategy_count(); s++)
                    for (int wire = COMP_WIRE_RLE; wire <= COMP_WIRE_RAW; wire++) {
                        double best = INFINITY, cmax = 0, csum = 0;
                        uint64_t maxb = 0, sumb = 0;
                        for (int k = 0; k < reps; k++) {
                            comm_local_world *w;
                            if (comm_local_create(P, 60.0, &w)) return 1;
                            memset(&b, 0, sizeof b);
                            b.s = comp_strategy_at(s);
                            b.p = p;
                            b.p.wire = wire;
                            b.in = in;
                            cur = &b;
                            int rcs[MAXP];
                            double t0 = clock_now();
                            comm_local_run(w, body, NULL, rcs);
                            double t = clock_now() - t0;
                            comm_local_destroy(w);
                            uint64_t mb = 0, sb = 0;
                            double cm = 0, cs = 0;
                            for (int r = 0; r < P; r++) {
                                if (rcs[r]) {
                                    fprintf(stderr, "%s failed: %s\n", b.s->name, err_str(rcs[r]));
                                    return 1;
                                }
                                if (b.st[r].bytes_sent > mb) mb = b.st[r].bytes_sent;
                                sb += b.st[r].bytes_sent;
                                if (b.cpu[r] > cm) cm = b.cpu[r];
                                cs += b.cpu[r];
                                image_fini(&b.out[r]);
                            }
                            if (t < best) {
                                best = t;
                                cmax = cm;
                                csum = cs;
                            }
                            maxb = mb;  /* the same every repetition */
                            sumb = sb;
                        }
                        double bound = 8.0 * n * n;
                        printf("%d,%d,%s,%s,%s,%.5f,%.2f,%llu,%.3f,%llu,%.5f,%.5f\n", P, n,
                               sparse ? "sparse" : "dense", comp_strategy_at(s)->name,
                               wire == COMP_WIRE_RLE ? "rle" : "raw", best, best / serial,
                               (unsigned long long)maxb, maxb / bound,
                               (unsigned long long)(sumb / (uint64_t)P), cmax, csum);
                        fflush(stdout);
                    }
                for (int r = 0; r < P; r++) image_fini(&in[r]);
            }
    return 0;
}
