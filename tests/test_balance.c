/* Unit tests for render/balance/: the cost map against a per-pixel reference, exact tiling
 * by every strategy, static interleaving, dynamic ordering and its simulated balance, the
 * adaptive kd split on a skewed cost map, and reactive packing with damping. */
#include "render/balance/balance.h"

#include "core/err.h"
#include "core/mem.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"

static void test_costmap_values(void **state)
{
    (void)state;
    lb_costmap m;
    assert_int_equal(lb_costmap_init(&m, 100, 60, 16), 0);
    assert_int_equal(m.cw, 7);
    assert_int_equal(m.ch, 4);
    /* pixels 10..39 x 10..29: cells x 0..2, y 0..1, six cells of 1 each */
    lb_costmap_add(&m, (img_rect){ 10, 10, 30, 20 }, 6.0, 0.0);
    for (int j = 0; j < 4; j++)
        for (int i = 0; i < 7; i++) assert_true(m.cost[j * 7 + i] == (i <= 2 && j <= 1 ? 1.0 : 0.0));
    lb_costmap_add(&m, (img_rect){ 0, 0, 16, 16 }, 0.0, 0.5);      /* 256 pixels of 0.5 */
    assert_true(m.cost[0] == 129.0);
    lb_costmap_add(&m, (img_rect){ 200, 0, 10, 10 }, 99.0, 1.0);   /* off screen: nothing */
    lb_costmap_add(&m, (img_rect){ 90, 50, 50, 50 }, 4.0, 0.0);    /* clipped: cells (5,3), (6,3) */
    assert_true(m.cost[3 * 7 + 5] == 2.0 && m.cost[3 * 7 + 6] == 2.0);
    lb_costmap_finish(&m);
    assert_true(fabs(lb_costmap_sum(&m, (img_rect){ 0, 0, 100, 60 }) - (6 + 128 + 4)) < 1e-9);
    assert_true(fabs(lb_costmap_sum(&m, (img_rect){ -50, -50, 500, 500 }) - 138) < 1e-9);
    lb_costmap_fini(&m);
    assert_int_equal(lb_costmap_init(&m, 0, 10, 4), MURAL_EINVAL);
    assert_int_equal(lb_costmap_init(&m, 10, 10, 0), MURAL_EINVAL);
}

/* Sums of random rectangles, aligned or not, against pixel-by-pixel density. */
static void test_costmap_sums(void **state)
{
    (void)state;
    lb_costmap m;
    const int Wd = 123, Ht = 77, C = 10;
    assert_int_equal(lb_costmap_init(&m, Wd, Ht, C), 0);
    srand(3);
    for (int k = 0; k < 300; k++) {
        img_rect r = { rand() % Wd - 5, rand() % Ht - 5, 1 + rand() % 40, 1 + rand() % 30 };
        lb_costmap_add(&m, r, 1.0 + rand() % 3, (rand() % 2) * 0.01);
    }
    lb_costmap_finish(&m);
    for (int k = 0; k < 500; k++) {
        img_rect r;
        if (k % 2)
            r = (img_rect){ (rand() % 13) * C, (rand() % 8) * C, (1 + rand() % 5) * C,
                            (1 + rand() % 4) * C };
        else r = (img_rect){ rand() % Wd, rand() % Ht, 1 + rand() % 60, 1 + rand() % 50 };
        double want = 0;
        for (int y = r.y; y < r.y + r.h && y < Ht; y++)
            for (int x = r.x; x < r.x + r.w && x < Wd; x++) {
                int i = x / C, j = y / C;
                int cw = (i + 1) * C <= Wd ? C : Wd - i * C, ch = (j + 1) * C <= Ht ? C : Ht - j * C;
                want += m.cost[j * m.cw + i] / (cw * ch);
            }
        double got = lb_costmap_sum(&m, r);
        assert_true(fabs(got - want) <= 1e-9 * (1 + want));
    }
    lb_costmap_fini(&m);
}

/* Nearly everything in the top-left hw x hh pixels of a 320 x 240 frame: many small
 * primitives. */
static void skewed_map(lb_costmap *m, int cell, int hw, int hh)
{
    assert_int_equal(lb_costmap_init(m, 320, 240, cell), 0);
    srand(5);
    for (int k = 0; k < 4000; k++) {
        img_rect r = { rand() % (hw - 4), rand() % (hh - 4), 1 + rand() % 4, 1 + rand() % 4 };
        lb_costmap_add(m, r, 1.0, 0.0);
    }
    for (int k = 0; k < 100; k++)   /* a little everywhere */
        lb_costmap_add(m, (img_rect){ rand() % 310, rand() % 230, 8, 8 }, 1.0, 0.0);
    lb_costmap_finish(m);
}

static void check_tiling(const lb_plan *p, int w, int h, int nodes)
{
    unsigned char *cov = calloc((size_t)w * h, 1);
    for (int i = 0; i < p->ntasks; i++) {
        img_rect r = p->tasks[i].rect;
        assert_true(r.x >= 0 && r.y >= 0 && r.w > 0 && r.h > 0 && r.x + r.w <= w && r.y + r.h <= h);
        assert_true(p->on_demand ? p->tasks[i].node == -1
                                 : (p->tasks[i].node >= 0 && p->tasks[i].node < nodes));
        for (int y = r.y; y < r.y + r.h; y++)
            for (int x = r.x; x < r.x + r.w; x++) cov[y * w + x]++;
    }
    for (int i = 0; i < w * h; i++) assert_int_equal(cov[i], 1);
    free(cov);
}

static void test_every_strategy_tiles_exactly(void **state)
{
    (void)state;
    lb_costmap m;
    skewed_map(&m, 8, 64, 48);
    const int ps[] = { 1, 2, 3, 5, 8 };
    for (int si = 0; si < lb_strategy_count(); si++)
        for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++)
            for (int tiles = 0; tiles < 2; tiles++) {
                const lb_strategy *s = lb_strategy_at(si);
                lb_input in = { 320, 240, ps[pi], tiles ? 48 : 0, tiles ? 40 : 0, 0, &m, NULL, 0, 0 };
                lb_state st = { 0 };
                lb_plan p;
                assert_int_equal(lb_run(s, &in, &st, &p, NULL), 0);
                check_tiling(&p, 320, 240, ps[pi]);
                if (s->id == LB_ADAPTIVE) assert_int_equal(p.ntasks, ps[pi]);
                /* estimates add up to the map's total */
                double sum = 0;
                for (int i = 0; i < p.ntasks; i++) sum += p.tasks[i].est;
                assert_true(fabs(sum - lb_costmap_sum(&m, (img_rect){ 0, 0, 320, 240 })) < 1e-6);
                lb_plan_fini(&p);
                lb_state_fini(&st);
            }
    lb_costmap_fini(&m);
}

static void test_static_interleaved(void **state)
{
    (void)state;
    for (int P = 2; P <= 6; P++) {
        lb_input in = { 200, 100, P, 20, 20, 0, NULL, NULL, 0, 0 };
        lb_plan p;
        assert_int_equal(lb_run(lb_strategy_find("static"), &in, NULL, &p, NULL), 0);
        assert_int_equal(p.ntasks, 50);
        int count[6] = { 0 };
        for (int ty = 0; ty < 5; ty++)
            for (int tx = 0; tx < 10; tx++) {
                int n = p.tasks[ty * 10 + tx].node;
                count[n]++;
                if (tx > 0) assert_int_not_equal(n, p.tasks[ty * 10 + tx - 1].node);
                if (ty > 0) assert_int_not_equal(n, p.tasks[(ty - 1) * 10 + tx].node);
            }
        for (int n = 0; n < P; n++) assert_true(count[n] >= 50 / P - 2 && count[n] <= 50 / P + 2);
        lb_plan_fini(&p);
    }
}

/* True cost of each task = the cost map's estimate (the estimate is perfect here; what is
 * measured is how well each strategy distributes it). */
static double simulated_lb(const lb_plan *p, int P)
{
    double cost[4096], fin[64];
    for (int i = 0; i < p->ntasks; i++) cost[i] = p->tasks[i].est;
    lb_simulate(p, cost, P, fin);
    return lb_ratio(fin, P);
}

static void test_dynamic_and_adaptive_balance(void **state)
{
    (void)state;
    /* a quarter of the screen holds nearly all the work; dynamic gets 16 tiles a node (a
     * coarser grid cannot balance a hot spot smaller than a tile, which is the point of
     * granularity) */
    lb_costmap m;
    skewed_map(&m, 4, 160, 120);
    const int ps[] = { 2, 3, 4, 8 };
    for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++) {
        int P = ps[pi];
        lb_plan sp, dp, ap;
        lb_input in = { 320, 240, P, 0, 0, 16, &m, NULL, 0, 0 };
        lb_input sin = in;
        sin.granularity = 0;    /* static at its default, 4 tiles a node */
        assert_int_equal(lb_run(lb_strategy_find("static"), &sin, NULL, &sp, NULL), 0);
        assert_int_equal(lb_run(lb_strategy_find("dynamic"), &in, NULL, &dp, NULL), 0);
        assert_int_equal(lb_run(lb_strategy_find("adaptive"), &in, NULL, &ap, NULL), 0);
        assert_true(dp.ntasks >= 12 * P && dp.ntasks <= 20 * P);
        for (int i = 1; i < dp.ntasks; i++) assert_true(dp.tasks[i - 1].est >= dp.tasks[i].est);
        double ls = simulated_lb(&sp, P), ld = simulated_lb(&dp, P), la = simulated_lb(&ap, P);
        print_message("P=%d tiles=%d LB static %.3f dynamic %.3f adaptive %.3f\n", P,
                      dp.ntasks, ls, ld, la);
        assert_true(ld > ls);
        assert_true(la > ls);
        assert_true(ld >= 0.85);
        assert_true(la >= 0.95);
        /* adaptive: each region's estimate near total / P */
        double total = lb_costmap_sum(&m, (img_rect){ 0, 0, 320, 240 });
        for (int i = 0; i < ap.ntasks; i++) assert_true(fabs(ap.tasks[i].est - total / P) <= 0.1 * total / P);
        lb_plan_fini(&sp);
        lb_plan_fini(&dp);
        lb_plan_fini(&ap);
    }
    /* more nodes than pixels */
    lb_costmap tiny;
    assert_int_equal(lb_costmap_init(&tiny, 2, 2, 4), 0);
    lb_input in = { 2, 2, 5, 0, 0, 0, &tiny, NULL, 0, 0 };
    lb_plan p;
    assert_int_equal(lb_run(lb_strategy_find("adaptive"), &in, NULL, &p, NULL), MURAL_ERANGE);
    in.nodes = 4;                       /* one pixel each */
    assert_int_equal(lb_run(lb_strategy_find("adaptive"), &in, NULL, &p, NULL), 0);
    check_tiling(&p, 2, 2, 4);
    lb_plan_fini(&p);
    lb_costmap_fini(&tiny);
    assert_int_equal(lb_costmap_init(&tiny, 8, 8, 4), 0);
    in = (lb_input){ 8, 8, 4, 0, 0, 0, &tiny, NULL, 0, 0 };
    /* an empty map is split by area */
    in.nodes = 4;
    assert_int_equal(lb_run(lb_strategy_find("adaptive"), &in, NULL, &p, NULL), 0);
    for (int i = 0; i < 4; i++) assert_int_equal(p.tasks[i].rect.w * p.tasks[i].rect.h, 16);
    lb_plan_fini(&p);
    lb_costmap_fini(&tiny);
    lb_costmap_fini(&m);
}

/* Coarse cells (32 pixels, so the hot quarter is 5 x 4 cells): cuts refined inside cells
 * still balance; cell boundaries alone could not (their best is measured here too). */
static void test_adaptive_subcell(void **state)
{
    (void)state;
    lb_costmap m;
    skewed_map(&m, 32, 160, 120);
    double total = lb_costmap_sum(&m, (img_rect){ 0, 0, 320, 240 });
    for (int P = 2; P <= 8; P *= 2) {
        lb_input in = { 320, 240, P, 0, 0, 0, &m, NULL, 0, 0 };
        lb_plan p;
        assert_int_equal(lb_run(lb_strategy_find("adaptive"), &in, NULL, &p, NULL), 0);
        check_tiling(&p, 320, 240, P);
        double worst = 0;
        for (int i = 0; i < P; i++) {
            double d = fabs(p.tasks[i].est - total / P) / (total / P);
            if (d > worst) worst = d;
        }
        print_message("32-pixel cells, P=%d: largest region off its share by %.3f\n", P, worst);
        assert_true(worst <= 0.05);
        lb_plan_fini(&p);
    }
    lb_costmap_fini(&m);
}

/* Per-tile "true" times of a scene whose busy spot sits at column cx (in tiles). */
static void scene_times(double *t, int nx, int ny, double cx, double wobble, int frame)
{
    for (int ty = 0; ty < ny; ty++)
        for (int tx = 0; tx < nx; tx++) {
            double d = (tx - cx) * (tx - cx) + (ty - 2.0) * (ty - 2.0);
            double noise = 1.0 + wobble * sin(1.7 * frame + 0.9 * (tx * ny + ty));
            t[ty * nx + tx] = (0.1 + 10.0 / (1.0 + d)) * noise;
        }
}

static int run_frames(double smoothing, double hysteresis, int frames, double *last_lb)
{
    enum { NX = 8, NY = 5 };
    lb_state st = { 0 };
    double times[NX * NY];
    lb_feedback fb = { NX * NY, times };
    int have = 0;
    for (int f = 0; f < frames; f++) {
        lb_input in = { 320, 200, 4, 40, 40, 0, NULL, have ? &fb : NULL, smoothing, hysteresis };
        lb_plan p;
        assert_int_equal(lb_run(lb_strategy_find("reactive"), &in, &st, &p, NULL), 0);
        assert_int_equal(p.ntasks, NX * NY);
        /* the camera drifts slowly: the hot spot moves 0.02 tiles a frame, 3% noise */
        scene_times(times, NX, NY, 3.0 + 0.02 * f, 0.03, f);
        double fin[4];
        lb_simulate(&p, times, 4, fin);
        *last_lb = lb_ratio(fin, 4);
        have = 1;
        lb_plan_fini(&p);
    }
    int changes = st.changes;
    lb_state_fini(&st);
    return changes;
}

static void test_reactive_packing_and_damping(void **state)
{
    (void)state;
    double lb_damped, lb_raw;
    int damped = run_frames(0, 0, 30, &lb_damped);           /* defaults: 0.5, 10% */
    int raw = run_frames(1.0, 1e-12, 30, &lb_raw);            /* no smoothing, no hysteresis */
    /* first frame (areas) + first measured frame, then at most one more */
    assert_true(damped <= 3);
    assert_true(raw >= 8);
    assert_true(damped < raw);
    assert_true(lb_damped >= 0.8);

    /* greedy packing: loads differ by at most the largest tile */
    enum { NX = 8, NY = 5 };
    lb_state st = { 0 };
    double times[NX * NY];
    scene_times(times, NX, NY, 1.0, 0.0, 0);
    lb_feedback fb = { NX * NY, times };
    lb_input in = { 320, 200, 3, 40, 40, 0, NULL, &fb, 1.0, 1e-12 };
    lb_plan p;
    assert_int_equal(lb_run(lb_strategy_find("reactive"), &in, &st, &p, NULL), 0);
    double loads[3], maxt = 0;
    lb_plan_loads(&p, 3, loads);
    for (int i = 0; i < NX * NY; i++) maxt = times[i] > maxt ? times[i] : maxt;
    double lo = fmin(loads[0], fmin(loads[1], loads[2])), hi = fmax(loads[0], fmax(loads[1], loads[2]));
    assert_true(hi - lo <= maxt + 1e-12);
    double sum = loads[0] + loads[1] + loads[2], tsum = 0;
    for (int i = 0; i < NX * NY; i++) tsum += times[i];
    assert_true(fabs(sum - tsum) < 1e-9);
    lb_plan_fini(&p);

    /* a sudden jump (the hot spot moves to the far side) is followed within 2 frames even
     * with damping */
    int before = st.changes;
    scene_times(times, NX, NY, 7.0, 0.0, 0);
    in.smoothing = 0;
    in.hysteresis = 0;
    for (int f = 0; f < 2; f++) {
        assert_int_equal(lb_run(lb_strategy_find("reactive"), &in, &st, &p, NULL), 0);
        lb_plan_fini(&p);
    }
    assert_true(st.changes > before);
    lb_state_fini(&st);
}

static void test_bad_input(void **state)
{
    (void)state;
    lb_plan p;
    lb_input in = { 100, 100, 0, 0, 0, 0, NULL, NULL, 0, 0 };
    assert_int_equal(lb_run(lb_strategy_find("static"), &in, NULL, &p, NULL), MURAL_EINVAL);
    in.nodes = 2;
    assert_int_equal(lb_run(lb_strategy_find("adaptive"), &in, NULL, &p, NULL), MURAL_EINVAL);
    assert_int_equal(lb_run(lb_strategy_find("reactive"), &in, NULL, &p, NULL), MURAL_EINVAL);
    in.granularity = 1e12;
    assert_int_equal(lb_run(lb_strategy_find("dynamic"), &in, NULL, &p, NULL), MURAL_EINVAL);
    in.granularity = 0;
    in.tile_w = 10;                           /* tile_h missing */
    assert_int_equal(lb_run(lb_strategy_find("dynamic"), &in, NULL, &p, NULL), MURAL_EINVAL);
    assert_null(lb_strategy_find("nope"));
    assert_ptr_equal(lb_strategy_get(LB_REACTIVE), lb_strategy_find("reactive"));
    assert_null(lb_strategy_at(lb_strategy_count()));
}

/* Allocation failures in every strategy: MURAL_ENOMEM and a zeroed plan, then success. */
static void test_out_of_memory(void **state)
{
    (void)state;
    lb_costmap m;
    skewed_map(&m, 8, 64, 48);
    for (int si = 0; si < lb_strategy_count(); si++) {
        int ok = 0;
        for (long k = 0; k < 10 && !ok; k++) {
            lb_input in = { 320, 240, 3, 0, 0, 0, &m, NULL, 0, 0 };
            lb_state st = { 0 };
            lb_plan p;
            mem_fail_after(k);
            int rc = lb_run(lb_strategy_at(si), &in, &st, &p, NULL);
            mem_fail_after(-1);
            if (rc == 0) ok = 1;
            else {
                assert_int_equal(rc, MURAL_ENOMEM);
                assert_null(p.tasks);
            }
            lb_plan_fini(&p);
            lb_state_fini(&st);
        }
        assert_true(ok);
    }
    lb_costmap_fini(&m);
    mem_fail_after(0);
    int rc = lb_costmap_init(&m, 10, 10, 2);
    mem_fail_after(-1);
    assert_int_equal(rc, MURAL_ENOMEM);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_costmap_values),
    cmocka_unit_test(test_costmap_sums),
    cmocka_unit_test(test_every_strategy_tiles_exactly),
    cmocka_unit_test(test_static_interleaved),
    cmocka_unit_test(test_dynamic_and_adaptive_balance),
    cmocka_unit_test(test_adaptive_subcell),
    cmocka_unit_test(test_reactive_packing_and_damping),
    cmocka_unit_test(test_bad_input),
    cmocka_unit_test(test_out_of_memory),
};
MURAL_TEST_MAIN("balance", tests)
