/* Sort-last runs that lose a render node mid-run (issue 11, doc/sort-last.md "Losing a
 * node"), in one process over net/comm_local: the master re-partitions the data over the
 * survivors, they load their new shares, the interrupted frame is redone and the run goes
 * on.  Every frame must be written, meshes bit-identical and volumes within 1/255 of the
 * single-node render, whichever node is lost (the compositing root included), at any frame,
 * with every compositing strategy, down to one survivor; two nodes lost one after the other;
 * with compositing tasks (no recovery there) the run still stops naming the lost one. */
#include "tests/sl_harness.h"
#include "render/run/proto.h"

static const char *strategies[] = { "direct", "bswap", "tree" };

/* Runs `nodes` nodes losing rank `dead` at its `after`-th frame; checks every frame against
 * ref within tol (0: identical) and that the loss was reported. */
static void lose_one(const char *what, const char *text, const image *ref, int nf, int nodes,
                     const char *compose, int dead, int after, int tol)
{
    run_source src;
    text_source(&src, text);
    run_params p;
    sl_params(&p, compose);
    p.fail_rank = dead;
    p.fail_after = after;
    capture cap;
    memset(&cap, 0, sizeof cap);
    run_result res;
    char err[400];
    int rcs[MAXN];
    int rc = run_cluster(nodes, &p, &src, &cap, &res, err, sizeof err, rcs);
    if (rc)
        fail_msg("%s %s P=%d, node %d lost at frame %d: run failed (%d): %s", what, compose,
                 nodes, dead, after - 1, rc, err);
    assert_int_equal(res.nodes_lost, 1);
    assert_int_equal(res.frames, nf);
    assert_int_equal(cap.nstats, nf);              /* a stats line per frame, lost or not */
    if (!strstr(cap.last_event, "re-partitioned over"))
        fail_msg("%s: the loss was not reported: '%s'", what, cap.last_event);
    for (int f = 0; f < nf; f++) {
        if (!cap.got[f]) fail_msg("%s %s P=%d dead %d: frame %d missing", what, compose, nodes, dead, f);
        int d = max_diff(&cap.frames[f], &ref[f]);
        if (d > tol)
            fail_msg("%s %s P=%d, node %d lost at frame %d: frame %d differs by %d/255", what,
                     compose, nodes, dead, after - 1, f, d);
    }
    for (int r = 0; r < nodes + 2; r++)
        if (r != dead && rcs[r] != 0) fail_msg("%s: rank %d ended with %d", what, r, rcs[r]);
    cap_free(&cap);
}

static void test_sl_recover_mesh(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf = reference(mesh_scene, ref);
    assert_int_equal(nf, 3);
    for (int k = 0; k < 3; k++) {
        lose_one("mesh", mesh_scene, ref, nf, 3, strategies[k], 3, 2, 0);
        lose_one("mesh", mesh_scene, ref, nf, 4, strategies[k], 2, 1, 0);   /* the root, first */
        lose_one("mesh", mesh_scene, ref, nf, 4, strategies[k], 5, 3, 0);   /* the last frame */
    }
    lose_one("mesh", mesh_scene, ref, nf, 2, "bswap", 2, 2, 0);             /* one survivor */
    lose_one("mesh", mesh_scene, ref, nf, 5, "tree", 4, 2, 0);
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

static void test_sl_recover_volume(void **state)
{
    (void)state;
    for (int vc = 0; vc < 2; vc++) {
        char text[1024];
        vol_text(&vcases[vc], text, sizeof text);
        image ref[MAXF];
        int nf = reference(text, ref);
        for (int k = 0; k < 3 && vc == 0; k++) {
            lose_one("volume", text, ref, nf, 4, strategies[k], 3, nf, 1);
            lose_one("volume", text, ref, nf, 3, strategies[k], 2, 1, 1);
        }
        lose_one("volume", text, ref, nf, 2, vc ? "direct" : "bswap", 3, 1, 1);
        if (vc) lose_one("volume", text, ref, nf, 4, "tree", 4, 1, 1);   /* eye inside */
        for (int f = 0; f < nf; f++) image_fini(&ref[f]);
    }
}

/* ---- two nodes lost: a rank whose communicator dies after a number of frame reports ---- */

typedef struct mortal {
    comm  base;
    comm *inner;
    int   reports_left;   /* M_SLDONE sends before it dies; then every call fails */
} mortal;

static int mo_send(comm *c, int dest, int tag, const void *buf, size_t len)
{
    mortal *m = (mortal *)c;
    if (m->reports_left <= 0) return MURAL_EPEER;
    if (dest == RUN_MASTER && len > 0 && ((const unsigned char *)buf)[0] == M_SLDONE &&
        --m->reports_left == 0)
        return MURAL_EPEER;                        /* dies instead of this report */
    return comm_send(m->inner, dest, tag, buf, len);
}

static int mo_recv(comm *c, int src, int tag, double timeout, void **buf, size_t *len, int *from)
{
    mortal *m = (mortal *)c;
    if (m->reports_left <= 0) return MURAL_ECLOSED;
    comm_set_timeout(m->inner, timeout);
    return comm_recv(m->inner, src, tag, buf, len, from);
}

static int mo_alive(comm *c, int rank)
{
    mortal *m = (mortal *)c;
    return m->reports_left > 0 && comm_peer_alive(m->inner, rank);
}

static void mo_destroy(comm *c) { (void)c; }

static const comm_ops mortal_ops = { "mortal", mo_send, mo_recv, mo_destroy, mo_alive };

static int reports_before_death[MAXN];

static int mortal_body(comm *c, void *arg)
{
    harness_args *a = arg;
    if (comm_rank(c) == RUN_MASTER) return run_master(c, a->p, a->src, a->sink, a->res, &a->e);
    int k = reports_before_death[comm_rank(c)];
    if (!k) return run_worker(c, &a->e);
    mortal m;
    memset(&m, 0, sizeof m);
    m.base.ops = &mortal_ops;
    m.base.rank = comm_rank(c);
    m.base.size = comm_size(c);
    m.base.timeout = c->timeout;
    m.inner = c;
    m.reports_left = k;
    run_worker(&m.base, &a->e);
    return MURAL_EPEER;
}

static void test_sl_recover_twice(void **state)
{
    (void)state;
    static const char scene4[] =
        "image 64 48\nbackground 0.1 0.2 0.3\neye 0 0.3 3.2\nfov 40\nnear 0.5\nfar 10\n"
        "orbit y 0 90 4\n"
        "mesh builtin:sphere\n  scale 0.5\n  translate -0.6 0 0\n  color 0.9 0.3 0.2\n"
        "mesh builtin:torus\n  scale 0.45\n  translate 0.6 0.1 0\n";
    image ref[MAXF];
    int nf = reference(scene4, ref);
    assert_int_equal(nf, 4);
    const int nodes = 5, n = nodes + 2;
    for (int k = 0; k < 3; k++) {
        memset(reports_before_death, 0, sizeof reports_before_death);
        reports_before_death[3] = 1;              /* lost in frame 0 */
        reports_before_death[5] = 3;              /* lost later, in frame 2 or so */
        run_source src;
        text_source(&src, scene4);
        run_params p;
        sl_params(&p, strategies[k]);
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_sink sink = { &cap, cap_frame, cap_stats, cap_event };
        run_result res;
        comm_local_world *w;
        assert_int_equal(comm_local_create(n, 30.0, &w), 0);
        harness_args args[MAXN];
        void *argv[MAXN];
        int rcs[MAXN];
        memset(args, 0, sizeof args);
        for (int i = 0; i < n; i++) {
            args[i].p = &p; args[i].src = &src; args[i].sink = &sink; args[i].res = &res;
            argv[i] = &args[i];
        }
        assert_int_equal(comm_local_run(w, mortal_body, argv, rcs), 0);
        comm_local_destroy(w);
        if (rcs[0]) fail_msg("%s: two lost: %s", strategies[k], args[0].e.msg);
        assert_int_equal(res.nodes_lost, 2);
        assert_int_equal(cap.nstats, nf);
        for (int f = 0; f < nf; f++) {
            assert_true(cap.got[f]);
            if (memcmp(cap.frames[f].rgba8, ref[f].rgba8, (size_t)64 * 48 * 4) != 0)
                fail_msg("%s: frame %d differs by %d", strategies[k], f, max_diff(&cap.frames[f], &ref[f]));
        }
        cap_free(&cap);
    }
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sl_recover_mesh),
        cmocka_unit_test(test_sl_recover_volume),
        cmocka_unit_test(test_sl_recover_twice),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("run_sl_recover", tests, NULL, NULL);
}
