/* mural-bench-prec: what the wire precision and the zlib level of sort-last pieces cost and
 * save, two parts measured in one run.
 *
 * (1) Converters: encode/decode throughput of core/prec (float passthrough, half, u8)
 * against memcpy of the same float plane.  The plane is 1024x1024 premultiplied RGBA float
 * pixels (16 MiB), every pixel active with random colour and alpha, the way a volume
 * renderer's partial image looks in its busy part.  Figures are Mpixel/s and the ratio of
 * memcpy's time (16 bytes a pixel copied) to the converter's time, so 1.00 means "as fast as
 * copying the floats"; each is the best of REPS repetitions, jobs interleaved so they see
 * the same machine load.
 *
 * (2) Compositing (error against time): the built-in volume scene at 512 x 512, cut by the
 * content-balanced kd tree into P = 4 boxes, each box ray-cast once (frames 0 and 5 of the
 * scene's path); then comp_run of every strategy at precision float|half|u8 x zlib
 * off|1|6 over the in-process communicator (4 threads), configurations round-robin, best of
 * REPS per frame.  Per configuration: composite wall time (slowest rank) and CPU time (all
 * ranks) per frame, bytes sent per frame by all ranks, and the error of the composite
 * against the float/off composite of the same strategy: max abs and PSNR of the premultiplied
 * float pixels (peak 1) and of the finished 8-bit frame (job_finish, as the collector
 * writes it); ratios are against float/off of the same strategy.
 * Usage: mural-bench-prec [-c CSV] [-n] [reps]  (default 7; -c: part 2 also as CSV rows;
 * -n: part 1 only).  Not a test: it never fails on a slow figure. */
#include "core/clock.h"
#include "tools/lib/benchtime.h"
#include "core/mem.h"
#include "core/prec.h"
#include "net/comm_local.h"
#include "render/compose/compose.h"
#include "tools/lib/imgdiff.h"
#include "render/scene/job.h"
#include "render/scene/loadvol.h"
#include "render/partition/partition.h"
#include "render/scene/scenes.h"
#include "render/volume/volume.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NPIX ((size_t)1024 * 1024)
#define RAW  (NPIX * 16)

static int reps = 7;
static volatile uint8_t sink;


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

static int converters(void)
{
    float *src = mem_alloc(RAW), *back = mem_alloc(RAW);
    uint8_t *copy = mem_alloc(RAW), *wire[3];
    if (!src || !back || !copy) { fprintf(stderr, "out of memory\n"); return 1; }
    for (size_t i = 0; i < NPIX; i++) {
        float a = (float)(bench_rand() % 65536) / 65535.0f;
        for (int k = 0; k < 3; k++) src[4 * i + k] = a * (float)(bench_rand() % 65536) / 65535.0f;
        src[4 * i + 3] = a;
    }
    ctx cs[3];
    bench_job jobs[7];
    cs[0].prec = PREC_FLOAT; cs[1].prec = PREC_HALF; cs[2].prec = PREC_U8;
    jobs[0] = (bench_job){ do_memcpy, &cs[0], 0 };
    for (int k = 0; k < 3; k++) {
        wire[k] = mem_alloc(NPIX * prec_pixel_size(cs[k].prec));
        if (!wire[k]) { fprintf(stderr, "out of memory\n"); return 1; }
        cs[k].src = src; cs[k].back = back; cs[k].wire = wire[k]; cs[k].copy = copy;
        do_encode(&cs[k]);                    /* the decoder's input */
        jobs[1 + 2 * k] = (bench_job){ do_encode, &cs[k], 0 };
        jobs[2 + 2 * k] = (bench_job){ do_decode, &cs[k], 0 };
    }
    bench_best_times(jobs, 7, reps);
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

/* ---- (2) compositing real volume pieces ---- */

#define CP  4                 /* ranks */
#define CF  2                 /* frames */
#define NCFG 9                /* precision x zlib */

typedef struct cjob {
    const comp_strategy *s;
    comp_params          p;
    image                in[CP], out[CP];
    comp_stats           st[CP];
} cjob;

static int cbody(comm *c, void *arg)
{
    cjob *j = arg;
    int r = comm_rank(c);
    mural_error e = { 0, "" };
    int rc = comp_run(j->s, c, &j->p, &j->in[r], &j->out[r], &j->st[r], &e);
    if (rc) fprintf(stderr, "compose: rank %d: %s\n", r, err_text(&e, rc));
    return rc;
}

/* One composite: OUT *wall (slowest rank), *cpu (process), *bytes; the root's frame stays
 * in j->out[0] (the caller's). */
static int composite(cjob *j, double *wall, double *cpu, uint64_t *bytes)
{
    comm_local_world *w;
    if (comm_local_create(CP, 30.0, &w)) return 1;
    void *args[CP];
    int rcs[CP];
    for (int r = 0; r < CP; r++) args[r] = j;
    double c0 = clock_process_cpu();
    int rc = comm_local_run(w, cbody, args, rcs);
    *cpu = clock_process_cpu() - c0;
    comm_local_destroy(w);
    *wall = 0;
    *bytes = 0;
    for (int r = 0; r < CP; r++) {
        if (rcs[r]) rc = 1;
        if (j->st[r].seconds > *wall) *wall = j->st[r].seconds;
        *bytes += j->st[r].bytes_sent;
        if (r) image_fini(&j->out[r]);
    }
    return rc;
}

/* The CP pieces and visibility order of `frame` (as the sort-last nodes draw them). */
static int render_pieces(const scene *s, const volume *v, const part_tree *t, int frame,
                         image *pieces, int *order)
{
    vr_options opt;
    vr_options_default(&opt);
    opt.ert = 1.0f;                               /* as render/volume/entry.c in sort-last */
    opt.threads = 1;
    vr_view view;
    vr_view_from_scene(s, frame, &view);
    double eye[3];
    part_world_to_index(v->origin, v->spacing, view.cam.eye, eye);
    for (int a = 0; a < 3; a++) eye[a] += 0.5;
    part_order(t, eye, order);
    mural_error e = { 0, "" };
    for (int r = 0; r < CP; r++) {
        int rc = vr_render(v, t->box[r], t->box[r] + 3, &s->vol[0].tf, &view, &opt, NULL,
                           &pieces[r], &e);
        if (rc) { fprintf(stderr, "render: %s\n", err_text(&e, rc)); return 1; }
    }
    return 0;
}

typedef struct cres {
    double wall, cpu, bytes;                      /* per frame: best wall, best cpu, bytes */
    double fmax, fpsnr, psnr8;                    /* worst frame */
    int    max8, same;                            /* same: bit-identical to zlib off */
} cres;

static void float_err(const image *a, const image *b, double *maxabs, double *psnr)
{
    size_t n = 4 * (size_t)a->width * (size_t)a->height;
    double m = 0, sq = 0;
    for (size_t i = 0; i < n; i++) {
        double d = fabs((double)a->rgbaf[i] - b->rgbaf[i]);
        if (d > m) m = d;
        sq += d * d;
    }
    *maxabs = m;
    *psnr = sq > 0 ? 20 * log10(1.0 / sqrt(sq / (double)n)) : INFINITY;
}

static int compositing(const char *csv)
{
    static const int precs[3] = { PREC_FLOAT, PREC_HALF, PREC_U8 }, zl[3] = { 0, 1, 6 };
    scene s;
    if (scenes_get("volume", &s)) return 1;
    mural_error e = { 0, "" };
    volume v;
    int rc = load_volume(&s, 0, NULL, NULL, &v, &e);
    if (rc) { fprintf(stderr, "volume: %s\n", err_text(&e, rc)); return 1; }
    part_bricks b;
    part_tree t;
    memset(&t, 0, sizeof t);
    rc = part_bricks_init(&b, v.dim, 8);
    if (!rc) rc = part_bricks_add_volume(&b, &v);
    if (!rc) rc = part_kd_volume(&b, &s.vol[0].tf, CP, &t, &e);
    part_bricks_fini(&b);
    if (rc) { fprintf(stderr, "partition: %s\n", err_text(&e, rc)); return 1; }
    static cjob j[CF];
    int orders[CF][CP], frames[CF] = { 0, 5 };
    for (int f = 0; f < CF && !rc; f++)
        rc = render_pieces(&s, &v, &t, frames[f] % s.path.frames, j[f].in, orders[f]);
    part_tree_fini(&t);
    volume_fini(&v);
    if (rc) return 1;
    int ns = comp_strategy_count();
    FILE *out = csv ? fopen(csv, "w") : NULL;
    if (csv && !out) { fprintf(stderr, "cannot write %s\n", csv); return 1; }
    if (out)
        fprintf(out, "strategy,precision,zlib,wall_ms,cpu_ms,bytes_frame,wall_ratio,"
                     "cpu_ratio,bytes_ratio,max_abs_float,psnr_float,max_abs_8bit,psnr_8bit,"
                     "same_as_zlib_off\n");
    printf("compositing: builtin volume %dx%d, P = %d, frames 0 and 5, best of %d; error "
           "against float/off of the same strategy; ratios too\n", s.width, s.height, CP, reps);
    printf("  %-7s %-6s %4s %9s %9s %11s %6s %6s %6s %9s %8s %5s %8s\n", "strategy", "prec",
           "zlib", "wall ms", "cpu ms", "bytes/fr", "wall", "cpu", "bytes", "maxabs", "PSNR",
           "max8", "PSNR8");
    for (int si = 0; si < ns; si++) {
        cres res[NCFG];
        double fw[NCFG][CF], fc[NCFG][CF];           /* best wall and cpu per frame */
        image ref[CF][NCFG];
        memset(ref, 0, sizeof ref);
        for (int c = 0; c < NCFG; c++) res[c] = (cres){ 1e30, 1e30, 0, 0, 0, INFINITY, 0, 1 };
        for (int k = 0; k < reps; k++)
            for (int c = 0; c < NCFG; c++)
                for (int f = 0; f < CF; f++) {
                    cjob *jj = &j[f];
                    jj->s = comp_strategy_at(si);
                    jj->p = (comp_params){ COMP_OVER, s.width, s.height, 0, orders[f], 0, 0, 0,
                                           COMP_WIRE_RLE, precs[c / 3], zl[c % 3] };
                    double wall, cpu;
                    uint64_t bytes;
                    if (composite(jj, &wall, &cpu, &bytes)) return 1;
                    if (k == 0) res[c].bytes += (double)bytes / CF;
                    if (k == 0 || wall < fw[c][f]) fw[c][f] = wall;
                    if (k == 0 || cpu < fc[c][f]) fc[c][f] = cpu;
                    if (k == 0) ref[f][c] = jj->out[0];
                    else image_fini(&jj->out[0]);
                }
        for (int c = 0; c < NCFG; c++) {                /* mean over the frames of the bests */
            res[c].wall = res[c].cpu = 0;
            for (int f = 0; f < CF; f++) {
                res[c].wall += fw[c][f] / CF;
                res[c].cpu += fc[c][f] / CF;
            }
        }
        for (int c = 0; c < NCFG; c++)
            for (int f = 0; f < CF; f++) {
                const image *x = &ref[f][c], *base = &ref[f][0];
                double fm, fp;
                float_err(x, base, &fm, &fp);
                const image *sameprec = &ref[f][c - c % 3];
                if (memcmp(x->rgbaf, sameprec->rgbaf, 16 * (size_t)x->width * x->height))
                    res[c].same = 0;
                image a8, b8;
                imgdiff_stats d;
                if (job_finish(&s, x, 0, &a8, &e) || job_finish(&s, base, 0, &b8, &e) ||
                    imgdiff_compare(&a8, &b8, 0, &d, &e))
                    return 1;
                image_fini(&a8);
                image_fini(&b8);
                if (fm > res[c].fmax) res[c].fmax = fm;
                if (f == 0 || fp < res[c].fpsnr) res[c].fpsnr = fp;
                if (d.max_abs > res[c].max8) res[c].max8 = d.max_abs;
                if (f == 0 || d.psnr < res[c].psnr8) res[c].psnr8 = d.psnr;
            }
        const cres *r0 = &res[0];
        for (int c = 0; c < NCFG; c++) {
            const cres *r = &res[c];
            char zs[8];
            snprintf(zs, sizeof zs, "%d", zl[c % 3]);
            const char *zname = zl[c % 3] ? zs : "off";
            printf("  %-7s %-6s %4s %9.2f %9.2f %11.0f %6.2f %6.2f %6.3f %9.2e %8.1f %5d %8.1f%s\n",
                   comp_strategy_at(si)->name, prec_name(precs[c / 3]), zname, 1e3 * r->wall,
                   1e3 * r->cpu, r->bytes, r->wall / r0->wall, r->cpu / r0->cpu,
                   r->bytes / r0->bytes, r->fmax, r->fpsnr, r->max8, r->psnr8,
                   r->same ? "" : "  (differs from zlib off!)");
            if (out)
                fprintf(out, "%s,%s,%s,%.3f,%.3f,%.0f,%.3f,%.3f,%.4f,%.3e,%.2f,%d,%.2f,%d\n",
                        comp_strategy_at(si)->name, prec_name(precs[c / 3]), zname,
                        1e3 * r->wall, 1e3 * r->cpu, r->bytes, r->wall / r0->wall,
                        r->cpu / r0->cpu, r->bytes / r0->bytes, r->fmax,
                        isinf(r->fpsnr) ? 999.0 : r->fpsnr, r->max8,
                        isinf(r->psnr8) ? 999.0 : r->psnr8, r->same);
        }
        for (int f = 0; f < CF; f++)
            for (int c = 0; c < NCFG; c++) image_fini(&ref[f][c]);
    }
    for (int f = 0; f < CF; f++)
        for (int r = 0; r < CP; r++) image_fini(&j[f].in[r]);
    if (out) fclose(out);
    return 0;
}

int main(int argc, char **argv)
{
    const char *csv = NULL;
    int only_conv = 0, i = 1;
    for (; i < argc && argv[i][0] == '-'; i++) {
        if (!strcmp(argv[i], "-c") && i + 1 < argc) csv = argv[++i];
        else if (!strcmp(argv[i], "-n")) only_conv = 1;
        else { fprintf(stderr, "usage: %s [-c CSV] [-n] [reps 1..1000]\n", argv[0]); return 2; }
    }
    if (i < argc) {
        reps = atoi(argv[i]);
        if (reps < 1 || reps > 1000 || i + 1 < argc) {
            fprintf(stderr, "usage: %s [-c CSV] [-n] [reps 1..1000]\n", argv[0]);
            return 2;
        }
    }
    if (converters()) return 1;
    return only_conv ? 0 : compositing(csv);
}
