/* mural-bench-pipe: do a few compositing tasks keep up with many renderers?  (PVR's
 * pipelined compositing tree, run_params.compositors; a benchmark, not a test.)
 *
 * Whole sort-last runs in one process (the master, the collector and every node as threads
 * over net/comm_local, as the run tests do) of a volume orbit: P = 8 render nodes with
 * compose bswap (the baseline, measured in the same invocation), then with compose tree and
 * C = 1, 2, 4 separate compositing tasks (K = 7, 4, 2 operations each), 2 frames in flight.
 * Printed per configuration: the steady frame time, the time between the writes of frame 1
 * and frame F - 1 over F - 2 (so setup and the pipeline's filling cancel), and its ratio to
 * bswap's; from the
 * per-frame stats, the mean render CPU of a render node per frame, the mean compose CPU per
 * frame of the busiest compositing task (for bswap: of the busiest node), and their ratio:
 * below 1 a compositing task needs less time per frame than a renderer, so it keeps up.
 * On a machine with fewer cores than threads the wall time mostly measures the total work
 * (everything shares the cores); the CPU figures are per thread and not disturbed by that.
 * Output: CSV on stdout.  Usage: mural-bench-pipe [-q] (quick: smaller frames, fewer). */
#include "core/clock.h"
#include "core/mem.h"
#include "net/comm_local.h"
#include "render/run/run.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define P      8
#define MAXR   (P + 4 + 2)

static const char scene_fmt[] =
    "image %d %d\n"
    "background 0.05 0.05 0.1\n"
    "eye 0.8 0.9 3.6\nfov 45\nnear 0.05\nfar 10\n"
    "orbit y 0 180 %d\n"
    "volume builtin:blobs\n"
    "  tf 0 0 0 0 0\n  tf 0.2 0.9 0.4 0.1 0\n  tf 0.4 1 0.5 0.1 0.05\n"
    "  tf 0.7 1 0.8 0.5 0.3\n  tf 1 1 1 1 0.8\n"
    "  tf_unit 0.02\n  shade on\n";

typedef struct acc {
    int    frames, written;
    double when[64];                      /* clock_now() as each frame was written */
    double render[MAXR], compose[MAXR];   /* per rank, summed over frames */
    int    compositor[MAXR];
} acc;

static int sink_frame(void *ud, int frame, const image *im, mural_error *e)
{
    acc *a = ud;
    (void)frame; (void)im; (void)e;
    if (a->written < 64) a->when[a->written] = clock_now();
    a->written++;
    return 0;
}

static void sink_stats(void *ud, const char *js)
{
    acc *a = ud;
    a->frames++;
    for (const char *p = strstr(js, "{\"rank\": "); p; p = strstr(p + 1, "{\"rank\": ")) {
        int r = atoi(p + 9);
        const char *end = strchr(p, '}');
        const char *rc = strstr(p, "\"render_cpu_s\": "), *cc = strstr(p, "\"compose_cpu_s\": ");
        const char *role = strstr(p, "\"role\": \"compositor\"");
        if (r < 0 || r >= MAXR || !rc || !cc || !end) continue;
        a->render[r] += atof(rc + 16);
        a->compose[r] += atof(cc + 17);
        a->compositor[r] = role && role < end;
    }
}

/* One run of `frames` frames; OUT: the steady frame time *secs, stats in *a. */
static int run_once(const char *compose, int C, int w, int h, int frames, double *secs, acc *a)
{
    char text[1024];
    snprintf(text, sizeof text, scene_fmt, w, h, frames);
    run_source src;
    memset(&src, 0, sizeof src);
    src.text = text;
    src.len = strlen(text);
    snprintf(src.name, sizeof src.name, "bench.scene");
    run_params p;
    run_params_default(&p);
    p.mode = RUN_SORT_LAST;
    snprintf(p.compose, sizeof p.compose, "%s", compose);
    p.compositors = C;
    p.in_flight = 2;
    p.timeout = 60;
    memset(a, 0, sizeof *a);
    run_sink sink = { a, sink_frame, sink_stats, NULL };
    run_result res;
    mural_error e = { 0, "" };
    if (run_local(2 + P + C, 60.0, &p, &src, &sink, &res, &e, NULL)) {
        fprintf(stderr, "mural-bench-pipe: %s C=%d: %s\n", compose, C, e.msg);
        return -1;
    }
    if (a->written != frames || frames < 3 || frames > 64) return -1;
    *secs = (a->when[frames - 1] - a->when[1]) / (frames - 2);
    return 0;
}

int main(int argc, char **argv)
{
    int quick = argc > 1 && !strcmp(argv[1], "-q");
    if (argc > 1 && !quick) {
        fprintf(stderr, "usage: mural-bench-pipe [-q]\n");
        return 2;
    }
    int w = quick ? 160 : 320, h = quick ? 120 : 240, F = quick ? 8 : 16;
    const struct { const char *compose; int C; } cfg[] = {
        { "bswap", 0 }, { "tree", 1 }, { "tree", 2 }, { "tree", 4 },
    };
    double base = 0;
    printf("P,compose,C,K,frame_s,frame_vs_bswap,render_cpu_per_node_s,"
           "compose_cpu_busiest_s,compose_over_render\n");
    for (size_t i = 0; i < sizeof cfg / sizeof *cfg; i++) {
        double frame;
        static acc af;
        if (run_once(cfg[i].compose, cfg[i].C, w, h, F, &frame, &af)) return 1;
        if (i == 0) base = frame;
        double rsum = 0, cmax = 0;
        int nr = 0;
        for (int r = RUN_FIRST_NODE; r < RUN_FIRST_NODE + P + cfg[i].C; r++) {
            int is_comp = af.compositor[r];
            if (!is_comp) {
                rsum += af.render[r];
                nr++;
            }
            /* the busiest compositing task; bswap: every node composites */
            if ((cfg[i].C == 0 || is_comp) && af.compose[r] > cmax) cmax = af.compose[r];
        }
        double rmean = nr && af.frames ? rsum / nr / af.frames : 0;
        double cper = af.frames ? cmax / af.frames : 0;
        int K = cfg[i].C ? (P - 1 + cfg[i].C - 1) / cfg[i].C : 0;
        printf("%d,%s,%d,%d,%.4f,%.3f,%.4f,%.4f,%.3f\n", P, cfg[i].compose, cfg[i].C, K, frame,
               base > 0 ? frame / base : 0, rmean, cper, rmean > 0 ? cper / rmean : 0);
        fflush(stdout);
    }
    return 0;
}
