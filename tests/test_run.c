/* Whole runs in one process: the master, the collector and P render nodes as threads over
 * net/comm_local, checked against the single-node reference (render/scene/job.h) frame by frame.
 * Sort-first frames must be bit-identical for every balancer and P, also when a node dies
 * mid-run, and for meshes inside a volume (the mixed renderer); bad pieces are rejected
 * without harming a frame. */
#include "net/comm_local.h"
#include "render/scene/job.h"
#include "render/run/run.h"
#include "render/scene/scenes.h"
#include "render/run/estimate.h"
#include "core/clock.h"

#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/run_harness.h"

#define MAXF 8

static const char mesh_scene[] =
    "image 96 72\n"
    "background 0.1 0.2 0.3\n"
    "eye 0 0.3 3.2\nfov 40\nnear 0.5\nfar 10\n"
    "orbit y 0 60 3\n"
    "mesh builtin:sphere\n  scale 0.5\n  translate -0.6 0 0\n  color 0.9 0.3 0.2\n"
    "mesh builtin:torus\n  scale 0.45\n  translate 0.6 0.1 0\n  shading flat\n"
    "mesh builtin:cube\n  scale 0.3\n  translate 0 -0.7 0.2\n  cull back\n";

/* All geometry in one corner, and it moves across the screen as the camera turns. */
static const char skew_scene[] =
    "image 320 240\n"
    "eye 0 0 4\nfov 40\nnear 0.5\nfar 10\n"
    "orbit y -12 12 4\n"
    "mesh builtin:sphere\n  scale 0.35\n  translate 0.95 0.62 0\n";

typedef struct capture {
    image frames[MAXF];
    int   got[MAXF];
    int   events;
    char  last_event[512];
    double lb_sum;
    int    nstats;
    int    stats_ok;     /* stats lines that carry every per-node field */
} capture;

static int cap_frame(void *ud, int frame, const image *im, mural_error *e)
{
    capture *c = ud;
    (void)e;
    if (frame < 0 || frame >= MAXF || c->got[frame]) return MURAL_EINVAL;
    if (image_init(&c->frames[frame], im->width, im->height, IMG_RGBA8)) return MURAL_ENOMEM;
    memcpy(c->frames[frame].rgba8, im->rgba8, (size_t)im->width * im->height * 4);
    c->got[frame] = 1;
    return 0;
}

static void cap_stats(void *ud, const char *js)
{
    capture *c = ud;
    const char *p = strstr(js, "\"lb\": ");
    if (p) { c->lb_sum += atof(p + 6); c->nstats++; }
    if (strstr(js, "\"nodes\": [{\"rank\": ") && strstr(js, "\"render_s\": ") &&
        strstr(js, "\"encode_s\": ") && strstr(js, "\"tiles\": ") && strstr(js, "\"bytes\": "))
        c->stats_ok++;
}

static void cap_event(void *ud, const char *text)
{
    capture *c = ud;
    c->events++;
    snprintf(c->last_event, sizeof c->last_event, "%s", text);
}

static void cap_free(capture *c)
{
    for (int i = 0; i < MAXF; i++) image_fini(&c->frames[i]);
}

/* A cluster of `nodes` render nodes whose results land in *cap (tests/run_harness.h). */
static int run_cluster(int nodes, const run_params *p, const run_source *src, capture *cap,
                       run_result *res, char *err, size_t errlen)
{
    run_sink sink = { cap, cap_frame, cap_stats, cap_event };
    return harness_run(nodes, p, src, &sink, res, err, errlen, NULL);
}

/* The reference frames: one node, full frame, same finish. */
static void reference(const char *text, const char *rname, image *ref, int *nframes)
{
    scene s;
    mural_error e = { 0 };
    assert_int_equal(scene_parse(text, strlen(text), "ref", &s, &e), 0);
    job_opts o;
    memset(&o, 0, sizeof o);
    o.renderer = rname;
    o.threads = 1;
    job *j;
    assert_int_equal(job_open(&s, &o, &j, &e), 0);
    *nframes = s.path.frames;
    img_rect all = { 0, 0, s.width, s.height };
    for (int f = 0; f < s.path.frames; f++) {
        image im;
        assert_int_equal(job_render(j, f, all, &im, &e), 0);
        assert_int_equal(job_finish(&s, &im, 0, &ref[f], &e), 0);
        image_fini(&im);
    }
    job_close(j);
}

static void assert_frames_equal(const capture *c, const image *ref, int nframes, const char *what)
{
    for (int f = 0; f < nframes; f++) {
        if (!c->got[f]) fail_msg("%s: frame %d missing", what, f);
        size_t n = (size_t)ref[f].width * ref[f].height * 4;
        if (memcmp(c->frames[f].rgba8, ref[f].rgba8, n) != 0) {
            size_t diff = 0;
            for (size_t i = 0; i < n; i++) diff += c->frames[f].rgba8[i] != ref[f].rgba8[i];
            fail_msg("%s: frame %d differs from the reference in %zu bytes", what, f, diff);
        }
    }
}

static void test_sort_first_exact(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf;
    reference(mesh_scene, NULL, ref, &nf);
    const char *bal[] = { "static", "dynamic", "adaptive", "reactive" };
    int ps[] = { 1, 2, 3, 4, 7 };
    run_source src;
    text_source(&src, mesh_scene);
    for (int b = 0; b < 4; b++)
        for (int k = 0; k < 5; k++) {
            run_params p;
            run_params_default(&p);
            snprintf(p.balance, sizeof p.balance, "%s", bal[b]);
            p.in_flight = 2;
            p.zlib = (k % 2) ? 1 : -1;
            capture cap;
            memset(&cap, 0, sizeof cap);
            run_result res;
            char err[400];
            char what[64];
            snprintf(what, sizeof what, "%s P=%d", bal[b], ps[k]);
            int rc = run_cluster(ps[k], &p, &src, &cap, &res, err, sizeof err);
            if (rc) fail_msg("%s: run failed: %s", what, err);
            assert_int_equal(res.frames, nf);
            assert_frames_equal(&cap, ref, nf, what);
            assert_int_equal(cap.nstats, nf);
            assert_int_equal(cap.stats_ok, nf);
            cap_free(&cap);
        }
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* Meshes inside a volume (the mixed renderer, render/volume/mixed.c): every tile is what the
 * one node renders, so frames are bit-identical to it, for every balancer; the eye outside
 * the volume, then (frame 2) inside it. */
static const char mixed_scene[] =
    "image 80 60\n"
    "background 0.1 0.2 0.3\n"
    "eye 0.8 0.9 3.0\nfov 40\nnear 0.1\nfar 10\n"
    "orbit y 0 60 2\n"
    "mesh builtin:sphere\n  scale 0.4\n  translate -0.3 0 0\n  color 0.9 0.3 0.2\n"
    "mesh builtin:cube\n  scale 0.4\n  translate 0.5 0.2 0.3\n  shading flat\n"
    "volume builtin:blobs\n  tf 0 0 0 0 0\n  tf 0.2 0.3 0.5 1 0\n  tf 0.4 0.4 0.6 1 0.05\n"
    "  tf 1 1 1 1 0.7\n";

static void test_sort_first_mixed(void **state)
{
    (void)state;
    char inside[sizeof mixed_scene + 64];
    snprintf(inside, sizeof inside, "%s", mixed_scene);
    memcpy(strstr(inside, "eye 0.8 0.9 3.0"), "eye 0.2 0.1 0.9", 15);   /* in the volume */
    const char *texts[2] = { mixed_scene, inside };
    const char *bal[] = { "static", "dynamic" };
    int ps[] = { 2, 3 };
    for (int t = 0; t < 2; t++) {
        image ref[MAXF];
        int nf;
        reference(texts[t], NULL, ref, &nf);
        run_source src;
        text_source(&src, texts[t]);
        for (int b = 0; b < 2; b++) {
            run_params p;
            run_params_default(&p);
            snprintf(p.balance, sizeof p.balance, "%s", bal[b]);
            capture cap;
            memset(&cap, 0, sizeof cap);
            run_result res;
            char err[400], what[64];
            snprintf(what, sizeof what, "mixed %s %s P=%d", t ? "eye inside" : "eye outside",
                     bal[b], ps[b]);
            if (run_cluster(ps[b], &p, &src, &cap, &res, err, sizeof err))
                fail_msg("%s: run failed: %s", what, err);
            assert_int_equal(res.frames, nf);
            assert_frames_equal(&cap, ref, nf, what);
            cap_free(&cap);
        }
        for (int f = 0; f < nf; f++) image_fini(&ref[f]);
    }
}

/* A node stops dead after two tasks: its unfinished work moves, every frame is still
 * written and bit-identical, and the run says what happened. */
static void test_sort_first_node_dies(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf;
    reference(mesh_scene, NULL, ref, &nf);
    run_source src;
    text_source(&src, mesh_scene);
    const char *bal[] = { "static", "dynamic", "adaptive", "reactive" };
    for (int b = 0; b < 4; b++) {
        run_params p;
        run_params_default(&p);
        snprintf(p.balance, sizeof p.balance, "%s", bal[b]);
        p.fail_rank = RUN_FIRST_NODE + 1;
        p.fail_after = 2;
        p.in_flight = 3;
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        int rc = run_cluster(3, &p, &src, &cap, &res, err, sizeof err);
        if (rc) fail_msg("%s: run failed: %s", bal[b], err);
        assert_int_equal(res.nodes_lost, 1);
        assert_true(cap.events >= 1);
        assert_non_null(strstr(cap.last_event, "node 3 died"));
        assert_frames_equal(&cap, ref, nf, bal[b]);
        cap_free(&cap);
    }
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* A truncated piece is rejected by the collector and rendered again: frames stay exact. */
/* Stragglers and hangs (issue 14 item 1), with the RUN_FAULT_SLOW / RUN_FAULT_HANG knob:
 * node 3 of 4 sleeps 30 ms before every tile.  Frames stay exact under static and dynamic;
 * dynamic, which hands tiles out on demand, finishes in clearly less wall time than static,
 * which gives the straggler a quarter of the tiles whatever it does.  A node that goes
 * silent (alive) at its second tile trips the timeout with a message naming it. */
static void test_sort_first_straggler(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf;
    reference(mesh_scene, NULL, ref, &nf);
    run_source src;
    text_source(&src, mesh_scene);
    const char *bal[] = { "static", "dynamic" };
    double secs[2];
    for (int b = 0; b < 2; b++) {
        run_params p;
        run_params_default(&p);
        snprintf(p.balance, sizeof p.balance, "%s", bal[b]);
        p.granularity = 8;
        p.fail_rank = RUN_FIRST_NODE + 1;
        p.fail_mode = RUN_FAULT_SLOW;
        p.fail_after = 30;
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        int rc = run_cluster(4, &p, &src, &cap, &res, err, sizeof err);
        if (rc) fail_msg("straggler %s: run failed: %s", bal[b], err);
        assert_int_equal(res.nodes_lost, 0);
        assert_frames_equal(&cap, ref, nf, bal[b]);
        secs[b] = res.seconds;
        cap_free(&cap);
    }
    print_message("straggler (30 ms a tile): static %.3f s, dynamic %.3f s\n", secs[0], secs[1]);
    assert_true(secs[1] < 0.6 * secs[0]);
    /* a hang: alive but silent from its second tile on */
    run_params p;
    run_params_default(&p);
    p.fail_rank = RUN_FIRST_NODE + 1;
    p.fail_mode = RUN_FAULT_HANG;
    p.fail_after = 2;
    p.timeout = 0.5;
    capture cap;
    memset(&cap, 0, sizeof cap);
    run_result res;
    char err[400];
    double t0 = clock_now();
    int rc = run_cluster(4, &p, &src, &cap, &res, err, sizeof err);
    print_message("hang: rc %d after %.2f s: %s\n", rc, clock_now() - t0, err);
    assert_int_equal(rc, MURAL_ETIMEDOUT);
    assert_non_null(strstr(err, "no progress"));
    assert_non_null(strstr(err, "waiting for node 3"));
    cap_free(&cap);
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* Sort-first edge runs (issue 14 item 5; doc/sort-first.md "When a node dies"): all the
 * geometry off-screen, a 4x3 frame with P = 7, every balancer bit-identical to one node;
 * the only render node dying fails the run ("every render node died"); a tile corrupted on
 * every try (its piece truncated) is re-rendered 3 times, then the run fails naming frame,
 * tile and node. */
static const char offscreen_scene[] =
    "image 64 48\nbackground 0.2 0.1 0.3\neye 0 0 4\ncenter 0 0 9\nnear 0.5\nfar 10\n"
    "orbit y 0 20 2\nmesh builtin:sphere\n  scale 0.5\n";
static const char tiny_scene[] =
    "image 4 3\nbackground 0.1 0.1 0.1\neye 0 0 2.2\nnear 0.5\nfar 10\norbit y 0 30 2\n"
    "mesh builtin:sphere\n  scale 0.6\n";

static void test_sort_first_edges(void **state)
{
    (void)state;
    const char *bal[] = { "static", "dynamic", "adaptive", "reactive" };
    const struct { const char *text; int P; const char *what; } cases[] = {
        { offscreen_scene, 3, "geometry off-screen" }, { tiny_scene, 7, "4x3 frame, P = 7" },
    };
    for (int c = 0; c < 2; c++) {
        image ref[MAXF];
        int nf;
        reference(cases[c].text, NULL, ref, &nf);
        long bg = 0, n = (long)ref[0].width * ref[0].height;
        for (long i = 0; i < n; i++) bg += ref[0].rgba8[4 * i] == 51 && ref[0].rgba8[4 * i + 2] == 76;
        if (c == 0) assert_int_equal(bg, n);                  /* nothing is drawn */
        run_source src;
        text_source(&src, cases[c].text);
        for (int b = 0; b < 4; b++) {
            run_params p;
            run_params_default(&p);
            snprintf(p.balance, sizeof p.balance, "%s", bal[b]);
            capture cap;
            memset(&cap, 0, sizeof cap);
            run_result res;
            char err[400];
            if (run_cluster(cases[c].P, &p, &src, &cap, &res, err, sizeof err))
                fail_msg("%s %s: run failed: %s", cases[c].what, bal[b], err);
            assert_int_equal(res.frames, nf);
            assert_frames_equal(&cap, ref, nf, cases[c].what);
            cap_free(&cap);
        }
        for (int f = 0; f < nf; f++) image_fini(&ref[f]);
    }
    run_source src;
    text_source(&src, mesh_scene);
    /* every render node dies (P = 1, at its second tile) */
    run_params p;
    run_params_default(&p);
    p.fail_rank = RUN_FIRST_NODE;
    p.fail_after = 2;
    capture cap;
    memset(&cap, 0, sizeof cap);
    run_result res;
    char err[400];
    int rc = run_cluster(1, &p, &src, &cap, &res, err, sizeof err);
    print_message("every node dead: rc %d: %s\n", rc, err);
    assert_int_equal(rc, MURAL_EPEER);
    assert_non_null(strstr(err, "every render node died"));
    assert_false(cap.got[1] && cap.got[2]);
    cap_free(&cap);
    /* a tile corrupted on every try */
    for (int b = 0; b < 2; b++) {
        run_params_default(&p);
        snprintf(p.balance, sizeof p.balance, "%s", bal[b]);
        p.fail_rank = RUN_FIRST_NODE;
        p.fail_after = 3;
        p.fail_mode = RUN_FAULT_TRUNC_ALL;
        memset(&cap, 0, sizeof cap);
        rc = run_cluster(1, &p, &src, &cap, &res, err, sizeof err);
        print_message("corrupted 4 times (%s): rc %d: %s\n", bal[b], rc, err);
        assert_int_equal(rc, MURAL_EPROTO);
        assert_non_null(strstr(err, "rejected 4 times"));
        assert_non_null(strstr(err, "node 2"));
        assert_true(cap.events >= 3);                 /* three re-renders announced */
        cap_free(&cap);
    }
    run_params_default(&p);
    p.fail_mode = RUN_FAULT_TRUNC_ALL;
    p.mode = RUN_SORT_LAST;
    mural_error e = { 0 };
    assert_int_equal(run_check_params(&p, &e), MURAL_EINVAL);
}

static void test_sort_first_bad_piece(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf;
    reference(mesh_scene, NULL, ref, &nf);
    run_source src;
    text_source(&src, mesh_scene);
    for (int z = -1; z <= 1; z += 2) {
        run_params p;
        run_params_default(&p);
        p.fail_rank = RUN_FIRST_NODE;
        p.fail_after = 3;
        p.fail_mode = 1;
        p.zlib = z;
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        int rc = run_cluster(2, &p, &src, &cap, &res, err, sizeof err);
        if (rc) fail_msg("run failed: %s", err);
        assert_int_equal(res.nodes_lost, 0);
        assert_non_null(strstr(cap.last_event, "collector rejected"));
        assert_frames_equal(&cap, ref, nf, "bad piece");
        cap_free(&cap);
    }
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* Bad parameters and a scene that does not parse fail cleanly with a message. */
static void test_run_bad_input(void **state)
{
    (void)state;
    run_source src;
    text_source(&src, "image 10 10\nfov 400\n");
    run_params p;
    run_params_default(&p);
    capture cap;
    memset(&cap, 0, sizeof cap);
    run_result res;
    char err[400];
    assert_int_not_equal(run_cluster(1, &p, &src, &cap, &res, err, sizeof err), 0);
    assert_non_null(strstr(err, "test.scene:2"));
    text_source(&src, mesh_scene);
    snprintf(p.balance, sizeof p.balance, "psychic");
    assert_int_equal(run_cluster(1, &p, &src, &cap, &res, err, sizeof err), MURAL_EINVAL);
    assert_non_null(strstr(err, "psychic"));
    run_params_default(&p);
    snprintf(p.renderer, sizeof p.renderer, "volume");          /* a mesh scene */
    assert_int_not_equal(run_cluster(2, &p, &src, &cap, &res, err, sizeof err), 0);
    assert_non_null(strstr(err, "volume"));
    cap_free(&cap);
}

/* Geometry that moves across the screen: an off-centre sphere swept by a half orbit. */
static const char moving_scene[] =
    "image 320 240\n"
    "eye 0 0 4\nfov 40\nnear 0.5\nfar 10\n"
    "orbit y -60 60 5\n"
    "mesh builtin:sphere\n  scale 0.35\n  translate 0 0.3 1.6\n";

/* The LB of an assigned plan (static, adaptive) as a dedicated node would see it: the plan
 * made as the master makes it (render/run/estimate.h and the balancer, 4 nodes), every
 * node's regions rendered on this one thread, the regions interleaved, 7 rounds, each
 * region's best CPU time; per frame the least node total over the greatest, mean over the
 * frames.  Timing the nodes where they run (4 threads on 2 shared vCPUs) measures the host
 * as much as the plan: the same code measured adaptive at 0.93 and, 40 minutes later,
 * 0.70 that way, while this replay gave 0.92 at the later time
 * (doc/sort-first-balance.md, "Measuring region times"). */
static double replay_lb(const char *text, const char *balance)
{
    scene s;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(text, strlen(text), "replay", &s, &e), 0);
    mesh *ms;
    int nm;
    lb_costmap cm;
    assert_int_equal(est_open(&s, &ms, &nm, &cm, &e), 0);
    job *j;
    job_opts o;
    memset(&o, 0, sizeof o);
    o.threads = 1;
    assert_int_equal(job_open(&s, &o, &j, &e), 0);
    run_params p;
    run_params_default(&p);
    double sum = 0;
    int nf = s.path.frames > 0 ? s.path.frames : 1;
    for (int f = 0; f < nf; f++) {
        assert_int_equal(est_costmap(&s, ms, nm, f, &cm), 0);
        lb_input in;
        memset(&in, 0, sizeof in);
        in.width = s.width;
        in.height = s.height;
        in.nodes = 4;
        in.granularity = p.granularity;
        in.cost = &cm;
        lb_state st;
        memset(&st, 0, sizeof st);
        lb_plan plan;
        assert_int_equal(lb_run(lb_strategy_find(balance), &in, &st, &plan, &e), 0);
        double *best = malloc(sizeof *best * (size_t)plan.ntasks), node[4] = { 0, 0, 0, 0 };
        assert_non_null(best);
        for (int i = 0; i < plan.ntasks; i++) best[i] = 1e9;
        for (int round = 0; round < 7; round++)
            for (int i = 0; i < plan.ntasks; i++) {
                image im;
                double c0 = clock_thread_cpu();
                assert_int_equal(job_render(j, f, plan.tasks[i].rect, &im, &e), 0);
                double c1 = clock_thread_cpu();
                image_fini(&im);
                if (c1 - c0 < best[i]) best[i] = c1 - c0;
            }
        for (int i = 0; i < plan.ntasks; i++) {
            assert_true(plan.tasks[i].node >= 0 && plan.tasks[i].node < 4);
            node[plan.tasks[i].node] += best[i];
        }
        double lo = node[0], hi = node[0];
        for (int k = 1; k < 4; k++) {
            if (node[k] < lo) lo = node[k];
            if (node[k] > hi) hi = node[k];
        }
        sum += hi > 0 ? lo / hi : 1.0;
        free(best);
        lb_plan_fini(&plan);
        lb_state_fini(&st);
    }
    job_close(j);
    est_close(ms, nm, &cm);
    return sum / nf;
}

/* Runs static, dynamic and adaptive on a scene through the whole frame loop (4 nodes as
 * threads) and fills lb[] with each one's balance: dynamic's is its best LB of three runs
 * replayed on dedicated nodes (render/run/sf_master.c says why; noise on a shared machine
 * only ever lowers a measured balance); static's and adaptive's are their plans replayed
 * on one thread (replay_lb).  The runs' own measured LB swings with the machine's load, so
 * it is judged only where no load can blur the answer: every mean is in (0, 1], min in
 * [0, mean] (an on-demand balancer may leave a node without a tile in a frame when the OS
 * deschedules it: min 0 seen once in ~20 runs under load), and dynamic's best and adaptive's in-run means beat static's (static leaves nodes
 * idle on these scenes: in-run 0.07-0.11 at load 12, dynamic 0.49-0.76, adaptive 0.80-0.89). */
static void balance_case(const char *text, const char *name, double lb[3])
{
    run_source src;
    text_source(&src, text);
    const char *bal[] = { "static", "dynamic", "adaptive" };
    double in_run[3] = { 0, 0, 0 };
    for (int b = 0; b < 3; b++) {
        lb[b] = 0;
        for (int rep = 0; rep < (b == 1 ? 3 : 1); rep++) {
            run_params p;
            run_params_default(&p);
            snprintf(p.balance, sizeof p.balance, "%s", bal[b]);
            /* 48 tiles a node: since the rasterizer culls by Morton groups an empty tile costs
             * almost nothing, so on the skewed scene 16 tiles a node left a few costly tiles
             * that no on-demand order balances (dedicated 0.77-0.84 on a quiet machine);
             * with 48 dedicated is 0.97-0.998 */
            if (b == 1) p.granularity = 48;
            capture cap;
            memset(&cap, 0, sizeof cap);
            run_result res;
            char err[400];
            int rc = run_cluster(4, &p, &src, &cap, &res, err, sizeof err);
            if (rc) fail_msg("%s %s: run failed: %s", name, bal[b], err);
            if (b == 1 && res.lb_dedicated > lb[b]) lb[b] = res.lb_dedicated;
            if (!(res.lb_mean > 0 && res.lb_mean <= 1 && res.lb_min >= 0 &&
                  res.lb_min <= res.lb_mean + 1e-12 && res.lb_dedicated > 0 &&
                  res.lb_dedicated <= 1))
                fail_msg("%s %s: LB figures out of range: mean %g min %g dedicated %g", name,
                         bal[b], res.lb_mean, res.lb_min, res.lb_dedicated);
            if (res.lb_mean > in_run[b]) in_run[b] = res.lb_mean;
            print_message("%s scene, 4 nodes, %s: run LB mean %.3f min %.3f, on dedicated nodes %.3f\n",
                          name, bal[b], res.lb_mean, res.lb_min, res.lb_dedicated);
            cap_free(&cap);
        }
        if (b != 1) {
            lb[b] = replay_lb(text, bal[b]);
            print_message("%s scene, %s: plan replayed on one thread, LB mean %.3f\n", name,
                          bal[b], lb[b]);
        }
    }
    if (!(in_run[1] > in_run[0] && in_run[2] > in_run[0]))
        fail_msg("%s: in-run LB, dynamic's best %.3f or adaptive's %.3f does not beat "
                 "static's %.3f", name, in_run[1], in_run[2], in_run[0]);
}

/* The adaptive balancer's cost model (render/run/estimate.c) is calibrated on optimised
 * builds; a sanitizer slows memory-heavy work (filling pixels) far more than arithmetic
 * (setting up triangles), so there its estimates are skewed and only "clearly better than
 * static" can be asked of it (plans replayed under ASan: 0.66-0.72 against static's
 * 0.17-0.27). */
#if defined(__SANITIZE_ADDRESS__)
#define ADAPTIVE_OK(lb) ((lb)[2] >= 1.5 * (lb)[0])
#else
#define ADAPTIVE_OK(lb) ((lb)[2] >= 0.85)
#endif

/* The skewed scene (all geometry in one corner) and the moving one, by per-node CPU time
 * (balance_case: dynamic replayed on dedicated nodes, static and adaptive plans replayed on
 * one thread): static balances worse than dynamic and adaptive, which reach 0.85
 * (adaptive: see ADAPTIVE_OK). */
static void test_sort_first_skewed_balance(void **state)
{
    (void)state;
    double lb[3];
    balance_case(skew_scene, "skewed", lb);
    assert_true(lb[0] < lb[1]);
    assert_true(lb[1] >= 0.85);
    assert_true(lb[0] < lb[2]);
    assert_true(ADAPTIVE_OK(lb));
}

static void test_sort_first_moving_balance(void **state)
{
    (void)state;
    double lb[3];
    balance_case(moving_scene, "moving", lb);
    assert_true(lb[0] < lb[1]);
    assert_true(lb[1] >= 0.85);
    assert_true(lb[0] < lb[2]);
    assert_true(ADAPTIVE_OK(lb));
}

int main(int argc, char **argv)
{
#ifdef __GLIBC__
    /* as mural-node: freed tile buffers stay in the heap, so a render's CPU time does not
     * include fresh page faults (expensive on VMs, and they vary from render to render) */
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sort_first_exact),
        cmocka_unit_test(test_sort_first_mixed),
        cmocka_unit_test(test_sort_first_node_dies),
        cmocka_unit_test(test_sort_first_straggler),
        cmocka_unit_test(test_sort_first_edges),
        cmocka_unit_test(test_sort_first_bad_piece),
        cmocka_unit_test(test_run_bad_input),
        cmocka_unit_test(test_sort_first_skewed_balance),
        cmocka_unit_test(test_sort_first_moving_balance),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
#ifdef __GLIBC__
    /* as mural-node does: keep freed tile buffers instead of unmapping them, so per-task
     * CPU times measure rendering, not this VM's expensive page faults */
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
    return cmocka_run_group_tests_name("run", tests, NULL, NULL);
}
