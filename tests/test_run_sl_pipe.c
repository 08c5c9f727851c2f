/* Whole sort-last runs with PVR's pipelined compositing tree on separate compositing tasks
 * (run_params.compositors), in one process over net/comm_local: frames against the
 * single-node render (meshes bit-identical, volumes within 1/255 while the visibility order
 * changes between frames), layouts that cannot work refused, failures of compositors and
 * render nodes named, and fail_mode 1 (a truncated frame) rejected by the collector. */
#include "tests/sl_harness.h"

/* ---- the pipelined tree with separate compositing tasks (run_params.compositors) ---- */

/* Valid (P, C) pairs: C <= P - 1 and K = ceil((P-1)/C) leaves no compositor idle; the
 * third of each row gives K >= 2 where there is one (P = 4, 5, 8: C = 1 or 2, and 3). */
static const int pipe_cases[][2] = { { 2, 1 }, { 3, 1 }, { 3, 2 }, { 4, 1 }, { 4, 2 },
                                     { 5, 1 }, { 5, 2 }, { 8, 1 }, { 8, 2 }, { 8, 3 } };

static void pipe_params(run_params *p, int C, int depth)
{
    sl_params(p, "tree");
    p->compositors = C;
    p->in_flight = depth;
}

static void test_sl_pipe_mesh_exact(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf = reference(mesh_scene, ref);
    run_source src;
    text_source(&src, mesh_scene);
    for (size_t i = 0; i < sizeof pipe_cases / sizeof *pipe_cases; i++) {
        int P = pipe_cases[i][0], C = pipe_cases[i][1], depth = i % 2 ? 3 : 1;
        run_params p;
        pipe_params(&p, C, depth);
        p.zlib = i % 3 == 0 ? 6 : -1;   /* zlib on the tree's pieces: still bit-identical */
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        if (run_cluster(P + C, &p, &src, &cap, &res, err, sizeof err, NULL))
            fail_msg("mesh pipe P=%d C=%d depth %d: run failed: %s", P, C, depth, err);
        assert_int_equal(res.frames, nf);
        assert_int_equal(cap.nstats, nf);
        assert_int_equal(cap.ncompositors, C * nf);   /* every compositor reports every frame */
        assert_true(res.lb_min > 0);                 /* LB over render nodes (compositors: 0) */
        for (int f = 0; f < nf; f++) {
            assert_true(cap.got[f]);
            if (memcmp(cap.frames[f].rgba8, ref[f].rgba8, (size_t)80 * 60 * 4) != 0)
                fail_msg("mesh pipe P=%d C=%d frame %d differs (max %d)", P, C, f,
                         max_diff(&cap.frames[f], &ref[f]));
        }
        cap_free(&cap);
    }
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* The kd tree the master builds for P (test_sl_volume_data_bytes does the same) and the
 * visibility order of frame f: 1 if the order differs between some frames, so the orbit
 * really changes which child is in front somewhere in the tree; 0 if not; -1 if every cut
 * lies along the orbit axis, so no orbit could. */
static int orders_change(const char *text, int P, int nf)
{
    scene s;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(text, strlen(text), "t", &s, &e), 0);
    volume whole;
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &whole, &e), 0);
    part_bricks b;
    assert_int_equal(part_bricks_init(&b, whole.dim, 8), 0);
    assert_int_equal(part_bricks_add_volume(&b, &whole), 0);
    part_tree t;
    assert_int_equal(part_kd_volume_budget(&b, &s.vol[0].tf, P, 0.10, &t, &e), 0);
    int first[PART_MAX_PARTS], changed = 0;
    for (int f = 0; f < nf; f++) {
        camera cam = scene_camera(&s, f);
        double eye[3];
        int order[PART_MAX_PARTS];
        part_world_to_index(whole.origin, whole.spacing, cam.eye, eye);
        for (int a = 0; a < 3; a++) eye[a] += 0.5;
        part_order(&t, eye, order);
        if (f == 0) memcpy(first, order, (size_t)P * sizeof *order);
        else if (memcmp(first, order, (size_t)P * sizeof *order) != 0) changed = 1;
    }
    int across = 0;                      /* cuts not along the orbit's axis (y) */
    for (int i = 0; i < t.nnodes; i++) across += t.nodes[i].axis >= 0 && t.nodes[i].axis != 1;
    if (!across) changed = -1;           /* no orbit about y can change this tree's order */
    part_tree_fini(&t);
    part_bricks_fini(&b);
    volume_fini(&whole);
    return changed;
}

static void test_sl_pipe_volume_close(void **state)
{
    (void)state;
    /* a 270 degree orbit in 4 frames around the volume: the eye crosses the cuts */
    const struct vcase orbit = { "orbit", "0.8 0.9 3.6", "0 0 0", "0 270 4" };
    char text[1024];
    vol_text(&orbit, text, sizeof text);
    image ref[MAXF];
    int nf = reference(text, ref);
    assert_int_equal(nf, 4);
    run_source src;
    text_source(&src, text);
    int changing = 0;
    for (size_t i = 0; i < sizeof pipe_cases / sizeof *pipe_cases; i++) {
        int P = pipe_cases[i][0], C = pipe_cases[i][1], depth = i % 2 ? 1 : 3;
        int ch = orders_change(text, P, nf);
        assert_int_not_equal(ch, 0);     /* a tree with a cut across y changes order */
        changing += ch == 1;
        run_params p;
        pipe_params(&p, C, depth);
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        if (run_cluster(P + C, &p, &src, &cap, &res, err, sizeof err, NULL))
            fail_msg("volume pipe P=%d C=%d depth %d: run failed: %s", P, C, depth, err);
        assert_int_equal(res.frames, nf);
        assert_int_equal(cap.nstats, nf);
        for (int f = 0; f < nf; f++) {
            assert_true(cap.got[f]);
            int d = max_diff(&cap.frames[f], &ref[f]);
            if (d > 1) fail_msg("volume pipe P=%d C=%d frame %d: max difference %d/255", P, C, f, d);
        }
        cap_free(&cap);
    }
    assert_true(changing >= 5);          /* most cases do reorder between frames */
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* Layouts that cannot work are refused before any frame, with a message saying why. */
static void test_sl_pipe_refused(void **state)
{
    (void)state;
    run_source src;
    text_source(&src, mesh_scene);
    /* strategy, P, C, what the message must say */
    const struct { const char *compose; int P, C; const char *why; } bad[] = {
        { "bswap", 3, 1, "compose tree" },
        { "direct", 3, 1, "compose tree" },
        { "tree", 3, 3, "at most 2 compositors" },
        { "tree", 5, 3, "use 2" },
        { "tree", 1, 1, "at least 2 render nodes" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        run_params p;
        sl_params(&p, bad[i].compose);
        p.compositors = bad[i].C;
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        int rc = run_cluster(bad[i].P + bad[i].C, &p, &src, &cap, &res, err, sizeof err, NULL);
        if (rc != MURAL_EINVAL || !strstr(err, bad[i].why))
            fail_msg("case %zu: rc %d '%s', expected EINVAL with '%s'", i, rc, err, bad[i].why);
        mural_error e = { 0, "" };
        assert_int_equal(run_check_layout(&p, bad[i].P, &e), MURAL_EINVAL);
        cap_free(&cap);
    }
    run_params ok;
    pipe_params(&ok, 2, 2);
    assert_int_equal(run_check_layout(&ok, 8, NULL), 0);
}

/* Failures in a pipelined run, P = 4 render nodes (ranks 2..5) and C = 2 compositors
 * (ranks 6, 7; rank 7 runs the top operation and streams the frames): a compositor or a
 * render node that stops dead in its second frame stops the run with an error naming it;
 * a truncated frame from the root is rejected by the collector, naming the root; an error
 * a compositor reports is the run's error.  Frame 0 is written, no frame after the
 * failure, every worker stops (the threads are joined) well before the timeout. */
static void test_sl_pipe_failures(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf = reference(mesh_scene, ref);
    assert_int_equal(nf, 3);
    run_source src;
    text_source(&src, mesh_scene);
    char vtext[1024];
    vol_text(&vcases[0], vtext, sizeof vtext);
    run_source vsrc;
    text_source(&vsrc, vtext);
    const struct { int rank, mode, volume, depth; const char *want; int code; } cases[] = {
        { 6, 0, 0, 1, "compositor 6 died during frame 1", MURAL_EPEER },
        { 7, 0, 0, 3, "compositor 7 died during frame 1", MURAL_EPEER },
        { 6, 0, 1, 2, "compositor 6 died during frame 1", MURAL_EPEER },
        { 3, 0, 0, 2, "node 3 died during frame 1", MURAL_EPEER },
        { 7, 1, 0, 1, "collector rejected frame 1 from node 7", MURAL_EPROTO },
        { 6, 1, 0, 2, "compositor 6: injected error in frame 1", MURAL_EPROTO },
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        run_params p;
        pipe_params(&p, 2, cases[i].depth);
        p.fail_rank = cases[i].rank;
        p.fail_after = 2;
        p.fail_mode = cases[i].mode;
        p.timeout = 20;
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        int rcs[8];
        double t0 = clock_now();
        int rc = run_cluster(6, &p, cases[i].volume ? &vsrc : &src, &cap, &res, err, sizeof err, rcs);
        double dt = clock_now() - t0;
        if (rc != cases[i].code || !strstr(err, cases[i].want))
            fail_msg("case %zu: rc %d '%s', expected %d '%s'", i, rc, err, cases[i].code,
                     cases[i].want);
        if (!cap.got[0] || cap.got[1] || cap.got[2])
            fail_msg("case %zu: frames written %d %d %d, expected only frame 0", i, cap.got[0],
                     cap.got[1], cap.got[2]);
        if (!cases[i].volume) assert_memory_equal(cap.frames[0].rgba8, ref[0].rgba8, (size_t)80 * 60 * 4);
        assert_int_equal(rcs[1], 0);                        /* the collector was stopped */
        assert_true(dt < 10.0);
        cap_free(&cap);
    }
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* fail_mode 1 in the lockstep path: rank 2 (which streams the frames) sends frame 1
 * truncated and the collector's rejection names it; another node reports an injected
 * error, which becomes the run's error.  Only frame 0 is written either way. */
static void test_sl_fail_mode_truncated(void **state)
{
    (void)state;
    run_source src;
    text_source(&src, mesh_scene);
    const struct { const char *compose; int rank; const char *want; int code; } cases[] = {
        { "bswap", 2, "collector rejected frame 1 from node 2", MURAL_EPROTO },
        { "tree", 2, "collector rejected frame 1 from node 2", MURAL_EPROTO },
        { "direct", 3, "node 3: injected error in frame 1", MURAL_EPROTO },
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        run_params p;
        sl_params(&p, cases[i].compose);
        p.fail_rank = cases[i].rank;
        p.fail_after = 2;
        p.fail_mode = 1;
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        int rc = run_cluster(3, &p, &src, &cap, &res, err, sizeof err, NULL);
        if (rc != cases[i].code || !strstr(err, cases[i].want))
            fail_msg("case %zu: rc %d '%s', expected '%s'", i, rc, err, cases[i].want);
        if (!cap.got[0] || cap.got[1] || cap.got[2])
            fail_msg("case %zu: frames written %d %d %d", i, cap.got[0], cap.got[1], cap.got[2]);
        cap_free(&cap);
    }
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sl_pipe_mesh_exact),
        cmocka_unit_test(test_sl_pipe_volume_close),
        cmocka_unit_test(test_sl_pipe_refused),
        cmocka_unit_test(test_sl_pipe_failures),
        cmocka_unit_test(test_sl_fail_mode_truncated),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("run_sl_pipe", tests, NULL, NULL);
}
