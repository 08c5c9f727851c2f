/* Sort-last runs that lose a render node mid-run (issue 11, doc/sort-last.md "Losing a
 * node"), in one process over net/comm_local: the master re-partitions the data over the
 * survivors, they load their new shares, the interrupted frame is redone and the run goes
 * on.  Every frame must be written, meshes bit-identical and volumes within 1/255 of the
 * single-node render, whichever node is lost (the compositing root included), at any frame,
 * with every compositing strategy, down to one survivor; two nodes lost one after the other;
 * with compositing tasks (no recovery there) the run still stops naming the lost one; and
 * meshes inside a volume (the mixed renderer). */
#include "tests/sl_harness.h"
#include "render/run/proto.h"

#include <time.h>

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
        if (!cap.got[f])
            fail_msg("%s %s P=%d dead %d: frame %d missing", what, compose, nodes, dead, f);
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

/* Meshes inside a volume (the mixed renderer): the survivors' new shares are boxes of the
 * re-partitioned tree with their own fragment clip regions; frames within 1/255. */
static void test_sl_recover_mixed(void **state)
{
    (void)state;
    static const char text[] =
        "image 40 32\nbackground 0.05 0.05 0.1\neye 0.8 0.9 3.6\nfov 50\nnear 0.05\nfar 10\n"
        "orbit y 0 90 3\n"
        "mesh builtin:sphere\n  scale 0.35\n  translate -0.05 0.05 0.1\n  color 0.9 0.3 0.2\n"
        "mesh builtin:cube\n  scale 3 0.05 3\n  translate 0 -0.8 0\n"
        "volume builtin:blobs\n  tf 0 0 0 0 0\n  tf 0.2 0.3 0.5 1 0\n  tf 0.4 0.4 0.6 1 0.05\n"
        "  tf 1 1 1 1 0.8\n  tf_unit 0.02\n";
    image ref[MAXF];
    int nf = reference(text, ref);
    lose_one("mixed", text, ref, nf, 4, "bswap", 3, 2, 1);
    lose_one("mixed", text, ref, nf, 3, "direct", 2, 1, 1);         /* the root, first */
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* ---- two nodes lost: a rank whose communicator dies after a number of frame reports ---- */

typedef struct mortal {
    comm  base;
    comm *inner;
    int   reports_left;   /* sends of `type` to the master before it dies; then every call
                           * fails */
    int   type;           /* M_SLDONE (a node), M_FRAME (the collector) */
} mortal;

static int mo_send(comm *c, int dest, int tag, const void *buf, size_t len)
{
    mortal *m = (mortal *)c;
    if (m->reports_left <= 0) return MURAL_EPEER;
    if (dest == RUN_MASTER && len > 0 && ((const unsigned char *)buf)[0] == m->type &&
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
    m.type = comm_rank(c) == RUN_COLLECTOR ? M_FRAME : M_SLDONE;
    run_worker(&m.base, &a->e);
    return MURAL_EPEER;
}

static const char scene4[] =
    "image 64 48\nbackground 0.1 0.2 0.3\neye 0 0.3 3.2\nfov 40\nnear 0.5\nfar 10\n"
    "orbit y 0 90 4\n"
    "mesh builtin:sphere\n  scale 0.5\n  translate -0.6 0 0\n  color 0.9 0.3 0.2\n"
    "mesh builtin:torus\n  scale 0.45\n  translate 0.6 0.1 0\n";

/* A run of `nodes` nodes over scene `text` (its frames in ref, within tol) where rank r
 * dies after deaths[r] sends of its kind (0: never); every frame must be written. */
static int mortal_aa;   /* run_params.aa of run_mortal's runs */

static void run_mortal(const char *what, const char *text, const image *ref, int nf, int nodes,
                       const char *compose, const int *deaths, int lost, int tol)
{
    const int n = nodes + 2;
    memcpy(reports_before_death, deaths, sizeof reports_before_death);
    run_source src;
    text_source(&src, text);
    run_params p;
    sl_params(&p, compose);
    p.aa = mortal_aa;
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
    if (rcs[0]) fail_msg("%s %s: %s", what, compose, args[0].e.msg);
    assert_int_equal(res.nodes_lost, lost);
    assert_int_equal(res.frames, nf);
    assert_int_equal(cap.nstats, nf);
    for (int f = 0; f < nf; f++) {
        if (!cap.got[f]) fail_msg("%s %s: frame %d missing", what, compose, f);
        int d = max_diff(&cap.frames[f], &ref[f]);
        if (d > tol) fail_msg("%s %s: frame %d differs by %d", what, compose, f, d);
    }
    cap_free(&cap);
}

static void test_sl_recover_twice(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf = reference(scene4, ref);
    assert_int_equal(nf, 4);
    int deaths[MAXN] = { 0 };
    deaths[3] = 1;                                /* lost in frame 0 */
    deaths[5] = 3;                                /* lost later, in frame 2 or so */
    for (int k = 0; k < 3; k++)
        run_mortal("two lost", scene4, ref, nf, 5, strategies[k], deaths, 2, 0);
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* The collector dies after delivering 1 frame: the master collects the rest itself, meshes
 * bit-identical, volumes within 1/255; also with a node lost as well. */
static void test_sl_collector_lost(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf = reference(scene4, ref);
    int deaths[MAXN] = { 0 };
    deaths[RUN_COLLECTOR] = 2;                    /* dies instead of sending frame 1 */
    for (int k = 0; k < 3; k++)
        run_mortal("collector lost", scene4, ref, nf, 3, strategies[k], deaths, 0, 0);
    deaths[4] = 3;
    run_mortal("collector and node 4 lost", scene4, ref, nf, 4, "bswap", deaths, 1, 0);
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
    char text[1024];
    vol_text(&vcases[0], text, sizeof text);
    nf = reference(text, ref);
    deaths[4] = 0;
    deaths[RUN_COLLECTOR] = 1;                    /* before any frame */
    run_mortal("volume, collector lost", text, ref, nf, 3, "tree", deaths, 0, 1);
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* The master standing in for the collector box-filters a supersampled run's frames as the
 * collector does (render/run/params.c run_finish_frame): the frames equal mural-render's
 * --aa 2 frames. */
static void test_sl_collector_lost_aa(void **state)
{
    (void)state;
    image ref[MAXF];
    scene s;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(scene4, strlen(scene4), "ref", &s, &e), 0);
    s.aa = 2;
    job *j;
    assert_int_equal(job_open(&s, NULL, &j, &e), 0);
    img_rect all = { 0, 0, s.width, s.height };
    int nf = s.path.frames;
    for (int f = 0; f < nf; f++) {
        image im;
        assert_int_equal(job_render(j, f, all, &im, &e), 0);
        assert_int_equal(job_finish(&s, &im, 0, &ref[f], &e), 0);
        image_fini(&im);
    }
    job_close(j);
    int deaths[MAXN] = { 0 };
    deaths[RUN_COLLECTOR] = 2;
    mortal_aa = 2;
    run_mortal("collector lost, --aa 2", scene4, ref, nf, 3, "bswap", deaths, 0, 0);
    mortal_aa = 0;
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* ---- a node that stops answering (as under SIGSTOP) without dying ------------------------- */

typedef struct frozen {
    comm   base;
    comm  *inner;
    int    reports_left;   /* M_SLDONE sends before it freezes */
    double seconds;        /* how long it stays frozen, once */
} frozen;

static int fr_send(comm *c, int dest, int tag, const void *buf, size_t len)
{
    frozen *z = (frozen *)c;
    if (dest == RUN_MASTER && len > 0 && ((const unsigned char *)buf)[0] == M_SLDONE &&
        --z->reports_left == 0) {
        struct timespec ts = { (time_t)z->seconds, 0 };
        nanosleep(&ts, NULL);                      /* silent, alive */
    }
    return comm_send(z->inner, dest, tag, buf, len);
}

static int fr_recv(comm *c, int src, int tag, double timeout, void **buf, size_t *len, int *from)
{
    frozen *z = (frozen *)c;
    comm_set_timeout(z->inner, timeout);
    return comm_recv(z->inner, src, tag, buf, len, from);
}

static int fr_alive(comm *c, int rank) { return comm_peer_alive(((frozen *)c)->inner, rank); }

static const comm_ops frozen_ops = { "frozen", fr_send, fr_recv, mo_destroy, fr_alive };

static int freeze_rank, freeze_after;

static int frozen_body(comm *c, void *arg)
{
    harness_args *a = arg;
    if (comm_rank(c) == RUN_MASTER) return run_master(c, a->p, a->src, a->sink, a->res, &a->e);
    if (comm_rank(c) != freeze_rank) return run_worker(c, &a->e);
    frozen z;
    memset(&z, 0, sizeof z);
    z.base.ops = &frozen_ops;
    z.base.rank = comm_rank(c);
    z.base.size = comm_size(c);
    z.base.timeout = c->timeout;
    z.inner = c;
    z.reports_left = freeze_after;
    z.seconds = 7;
    return run_worker(&z.base, &a->e);
}

#define HF 8
typedef struct hcap { image f[HF]; int got[HF]; int nstats; char events[2048]; } hcap;

static int h_frame(void *ud, int frame, const image *im, mural_error *e)
{
    hcap *c = ud;
    (void)e;
    if (frame < 0 || frame >= HF || c->got[frame]) return MURAL_EINVAL;
    if (image_init(&c->f[frame], im->width, im->height, IMG_RGBA8)) return MURAL_ENOMEM;
    memcpy(c->f[frame].rgba8, im->rgba8, (size_t)im->width * im->height * 4);
    c->got[frame] = 1;
    return 0;
}

static void h_stats(void *ud, const char *js) { (void)js; ((hcap *)ud)->nstats++; }

static void h_event(void *ud, const char *text)
{
    hcap *c = ud;
    size_t n = strlen(c->events);
    snprintf(c->events + n, sizeof c->events - n, "%s\n", text);
}

static const char scene8[] =
    "image 48 36\nbackground 0.1 0.2 0.3\neye 0 0.3 3.2\nfov 40\nnear 0.5\nfar 10\n"
    "orbit y 0 120 8\n"
    "mesh builtin:sphere\n  scale 0.5\n  translate -0.6 0 0\n  color 0.9 0.3 0.2\n"
    "mesh builtin:torus\n  scale 0.45\n  translate 0.6 0.1 0\n";

static void refs8(image *ref)
{
    scene s;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(scene8, strlen(scene8), "ref", &s, &e), 0);
    job_opts o;
    memset(&o, 0, sizeof o);
    o.threads = 1;
    job *j;
    assert_int_equal(job_open(&s, &o, &j, &e), 0);
    img_rect all = { 0, 0, s.width, s.height };
    assert_int_equal(s.path.frames, HF);
    for (int f = 0; f < HF; f++) {
        image im;
        assert_int_equal(job_render(j, f, all, &im, &e), 0);
        assert_int_equal(job_finish(&s, &im, 0, &ref[f], &e), 0);
        image_fini(&im);
    }
    job_close(j);
}

/* Node 3 freezes for 7 s after its 4th frame report: with tiny frames the deadline is the
 * 2 s floor; the master pings, node 3 does not answer within another deadline and is taken
 * for lost; the others redo the frame and finish, every frame bit-identical, well before
 * node 3 wakes (which then finds itself left out and ends).  A straggler (every frame 0.25 s
 * late) answers and is not taken for lost. */
static void test_sl_hung_node(void **state)
{
    (void)state;
    image ref[HF];
    refs8(ref);
    for (int k = 0; k < 2; k++) {
        run_source src;
        text_source(&src, scene8);
        run_params p;
        sl_params(&p, k ? "direct" : "bswap");
        if (k) {                                   /* the straggler */
            p.fail_rank = 3;
            p.fail_mode = RUN_FAULT_SLOW;
            p.fail_after = 250;
        }
        freeze_rank = k ? -1 : 3;
        freeze_after = 4;
        hcap cap;
        memset(&cap, 0, sizeof cap);
        run_sink sink = { &cap, h_frame, h_stats, h_event };
        run_result res;
        const int n = 5;
        comm_local_world *w;
        assert_int_equal(comm_local_create(n, 30.0, &w), 0);
        harness_args args[8];
        void *argv[8];
        int rcs[8];
        memset(args, 0, sizeof args);
        for (int i = 0; i < n; i++) {
            args[i].p = &p; args[i].src = &src; args[i].sink = &sink; args[i].res = &res;
            argv[i] = &args[i];
        }
        double t0 = clock_now();
        assert_int_equal(comm_local_run(w, frozen_body, argv, rcs), 0);
        comm_local_destroy(w);
        print_message("%s: %.2f s, run %.2f s, %d lost; %s", k ? "straggler" : "frozen",
                      clock_now() - t0, res.seconds, res.nodes_lost, cap.events);
        if (rcs[0]) fail_msg("%s: %s", k ? "straggler" : "frozen", args[0].e.msg);
        assert_int_equal(res.nodes_lost, k ? 0 : 1);
        if (!k && !strstr(cap.events, "node 3 did not answer within 2.0 s"))
            fail_msg("frozen node not reported: %s", cap.events);
        if (!k) assert_true(res.seconds < 6.5);    /* done before node 3 woke */
        assert_int_equal(cap.nstats, HF);
        for (int f = 0; f < HF; f++) {
            assert_true(cap.got[f]);
            assert_memory_equal(cap.f[f].rgba8, ref[f].rgba8, (size_t)48 * 36 * 4);
            image_fini(&cap.f[f]);
        }
    }
    for (int f = 0; f < HF; f++) image_fini(&ref[f]);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sl_recover_mesh),
        cmocka_unit_test(test_sl_recover_volume),
        cmocka_unit_test(test_sl_recover_mixed),
        cmocka_unit_test(test_sl_recover_twice),
        cmocka_unit_test(test_sl_hung_node),
        cmocka_unit_test(test_sl_collector_lost),
        cmocka_unit_test(test_sl_collector_lost_aa),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("run_sl_recover", tests, NULL, NULL);
}
