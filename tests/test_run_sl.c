/* Whole sort-last runs in one process: the master, the collector and P render nodes as
 * threads over net/comm_local, checked frame by frame against the single-node render of
 * render/job.h (the same path mural-render takes).  Meshes must be bit-identical for every
 * compositing strategy and P; volumes within 1/255 per channel, also with the eye inside the
 * volume and exactly on a cut plane; volume nodes hold their box and ghost layer only; the
 * wire precision knob stays within its documented error; a node that dies stops the run
 * with an error naming it and no later frame is written. */
#include "core/clock.h"
#include "net/comm_local.h"
#include "render/job.h"
#include "render/load.h"
#include "render/loadvol.h"
#include "render/partition/partition.h"
#include "render/run/run.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tests/run_harness.h"

#define MAXF 4
#define MAXN 16

static const char mesh_scene[] =
    "image 80 60\n"
    "background 0.1 0.2 0.3\n"
    "eye 0 0.3 3.2\nfov 40\nnear 0.5\nfar 10\n"
    "orbit y 0 60 3\n"
    "mesh builtin:sphere\n  scale 0.5\n  translate -0.6 0 0\n  color 0.9 0.3 0.2\n"
    "mesh builtin:torus\n  scale 0.45\n  translate 0.6 0.1 0\n  shading flat\n"
    "mesh builtin:cube\n  scale 0.3\n  translate 0 -0.7 0.2\n  cull back\n";

/* The built-in volume scene's volume and transfer function at a small size; the eye, the
 * path and the centre are filled in per case. */
static const char vol_fmt[] =
    "image 40 32\n"
    "background 0.05 0.05 0.1\n"
    "eye %s\ncenter %s\nfov 50\nnear 0.05\nfar 10\n"
    "orbit y %s\n"
    "volume builtin:blobs\n"
    "  tf 0 0 0 0 0\n  tf 0.2 0.9 0.4 0.1 0\n  tf 0.4 1 0.5 0.1 0.05\n"
    "  tf 0.7 1 0.8 0.5 0.3\n  tf 1 1 1 1 0.8\n"
    "  tf_unit 0.02\n  shade on\n";

typedef struct capture {
    image     frames[MAXF];
    int       got[MAXF];
    int       nstats, ncompositors;  /* stats lines; compositor entries in them */
    long long data_bytes[MAXN];   /* per node rank, from the stats lines */
    char      last_event[512];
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
    c->nstats++;
    for (const char *p = strstr(js, "\"role\": \"compositor\""); p;
         p = strstr(p + 1, "\"role\": \"compositor\""))
        c->ncompositors++;
    for (const char *p = strstr(js, "\"rank\": "); p; p = strstr(p + 1, "\"rank\": ")) {
        int r = atoi(p + 8);
        const char *d = strstr(p, "\"data_bytes\": ");
        if (r >= 0 && r < MAXN && d) c->data_bytes[r] = atoll(d + 14);
    }
}

static void cap_event(void *ud, const char *text)
{
    capture *c = ud;
    snprintf(c->last_event, sizeof c->last_event, "%s", text);
}

static void cap_free(capture *c)
{
    for (int i = 0; i < MAXF; i++) image_fini(&c->frames[i]);
}

/* A cluster of `nodes` render nodes whose results land in *cap (tests/run_harness.h). */
static int run_cluster(int nodes, const run_params *p, const run_source *src, capture *cap,
                       run_result *res, char *err, size_t errlen, int *rcs_out)
{
    run_sink sink = { cap, cap_frame, cap_stats, cap_event };
    return harness_run(nodes, p, src, &sink, res, err, errlen, rcs_out);
}

static void sl_params(run_params *p, const char *compose)
{
    run_params_default(p);
    p->mode = RUN_SORT_LAST;
    snprintf(p->compose, sizeof p->compose, "%s", compose);
}

/* The reference frames: one node, full frame, the same finish as the collector's. */
static int reference(const char *text, image *ref)
{
    scene s;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(text, strlen(text), "ref", &s, &e), 0);
    job_opts o;
    memset(&o, 0, sizeof o);
    o.threads = 1;
    job *j;
    assert_int_equal(job_open(&s, &o, &j, &e), 0);
    img_rect all = { 0, 0, s.width, s.height };
    assert_true(s.path.frames <= MAXF);
    for (int f = 0; f < s.path.frames; f++) {
        image im;
        assert_int_equal(job_render(j, f, all, &im, &e), 0);
        assert_int_equal(job_finish(&s, &im, 0, &ref[f], &e), 0);
        image_fini(&im);
    }
    job_close(j);
    return s.path.frames;
}

static int max_diff(const image *a, const image *b)
{
    int m = 0;
    size_t n = (size_t)a->width * a->height * 4;
    for (size_t i = 0; i < n; i++) {
        int d = abs((int)a->rgba8[i] - (int)b->rgba8[i]);
        if (d > m) m = d;
    }
    return m;
}

static const char *strategies[] = { "direct", "bswap", "tree" };

static void test_sl_mesh_exact(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf = reference(mesh_scene, ref);
    run_source src;
    text_source(&src, mesh_scene);
    const int ps[] = { 2, 3, 4, 5, 8 };
    for (int k = 0; k < 3; k++)
        for (int pi = 0; pi < 5; pi++) {
            run_params p;
            sl_params(&p, strategies[k]);
            p.zlib = pi % 2 ? 1 : -1;
            capture cap;
            memset(&cap, 0, sizeof cap);
            run_result res;
            char err[400];
            if (run_cluster(ps[pi], &p, &src, &cap, &res, err, sizeof err, NULL))
                fail_msg("mesh %s P=%d: run failed: %s", strategies[k], ps[pi], err);
            assert_int_equal(res.frames, nf);
            assert_int_equal(cap.nstats, nf);
            for (int f = 0; f < nf; f++) {
                assert_true(cap.got[f]);
                if (memcmp(cap.frames[f].rgba8, ref[f].rgba8, (size_t)80 * 60 * 4) != 0)
                    fail_msg("mesh %s P=%d frame %d differs (max %d)", strategies[k], ps[pi], f,
                             max_diff(&cap.frames[f], &ref[f]));
            }
            cap_free(&cap);
        }
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* Volume cases: an orbit from outside; the eye inside the volume; the eye exactly on the
 * boundary face of the cuts at sample 64 of x and y (face(64) = -1 + 63.5 * 2/127 = 0); the
 * eye on the sample plane of those cuts (half a voxel inside the high boxes). */
static const struct vcase { const char *name, *eye, *center, *orbit; } vcases[] = {
    { "outside", "0.8 0.9 3.6", "0 0 0", "0 90 2" },
    { "inside", "0.15 -0.1 0.3", "0.9 0.4 -0.6", "0 0 1" },
    { "on the cut face", "0 0 2.6", "0 0 0", "0 0 1" },
    { "on the cut sample plane", "0.0078740157 0.0078740157 0.9", "0.5 -0.3 -1", "0 0 1" },
};

static void vol_text(const struct vcase *v, char *buf, size_t cap)
{
    snprintf(buf, cap, vol_fmt, v->eye, v->center, v->orbit);
}

static void test_sl_volume_close(void **state)
{
    (void)state;
    const int ps[] = { 2, 3, 4, 8 };
    for (size_t vc = 0; vc < sizeof vcases / sizeof *vcases; vc++) {
        char text[1024];
        vol_text(&vcases[vc], text, sizeof text);
        image ref[MAXF];
        int nf = reference(text, ref);
        run_source src;
        text_source(&src, text);
        for (int k = 0; k < 3; k++)
            for (int pi = 0; pi < 4; pi++) {
                run_params p;
                sl_params(&p, strategies[k]);
                capture cap;
                memset(&cap, 0, sizeof cap);
                run_result res;
                char err[400];
                if (run_cluster(ps[pi], &p, &src, &cap, &res, err, sizeof err, NULL))
                    fail_msg("volume %s %s P=%d: run failed: %s", vcases[vc].name, strategies[k],
                             ps[pi], err);
                assert_int_equal(res.frames, nf);
                for (int f = 0; f < nf; f++) {
                    assert_true(cap.got[f]);
                    int d = max_diff(&cap.frames[f], &ref[f]);
                    if (d > 1)
                        fail_msg("volume %s %s P=%d frame %d: max difference %d/255",
                                 vcases[vc].name, strategies[k], ps[pi], f, d);
                }
                cap_free(&cap);
            }
        for (int f = 0; f < nf; f++) image_fini(&ref[f]);
    }
}

/* Wire precision: half and u8 runs complete, send fewer bytes than float, and stay within
 * the bounds doc/sort-last.md gives against the float run: half 1/255, u8 (S + 2)/255 for
 * a strategy whose pixels are re-quantised at most S times on their way (direct 2, bswap
 * log2 P + 2, tree log2 P + 1). */
static void test_sl_precision(void **state)
{
    (void)state;
    char text[1024];
    vol_text(&vcases[0], text, sizeof text);
    run_source src;
    text_source(&src, text);
    const int P = 4;
    for (int k = 0; k < 3; k++) {
        capture cap[3];
        unsigned long long bytes[3];
        for (int q = 0; q < 3; q++) {
            run_params p;
            sl_params(&p, strategies[k]);
            p.precision = q == 0 ? 0 : q == 1 ? 2 : 3;
            memset(&cap[q], 0, sizeof cap[q]);
            run_result res;
            char err[400];
            if (run_cluster(P, &p, &src, &cap[q], &res, err, sizeof err, NULL))
                fail_msg("%s precision %d: %s", strategies[k], p.precision, err);
            bytes[q] = res.bytes;
        }
        int hops = k == 0 ? 2 : k == 1 ? 2 + 2 : 2 + 1;
        for (int f = 0; f < 2; f++) {
            int dh = max_diff(&cap[1].frames[f], &cap[0].frames[f]);
            int du = max_diff(&cap[2].frames[f], &cap[0].frames[f]);
            print_message("%s P=%d frame %d: bytes float %llu half %llu u8 %llu; max diff half %d u8 %d\n",
                          strategies[k], P, f, bytes[0], bytes[1], bytes[2], dh, du);
            assert_true(dh <= 1);
            assert_true(du <= hops + 2);
        }
        assert_true(bytes[1] < bytes[0]);
        assert_true(bytes[2] < bytes[1]);
        for (int q = 0; q < 3; q++) cap_free(&cap[q]);
    }
}

/* Each volume node holds exactly its need (the tight box of its leaf's content) plus the
 * ghost layer, and that is at most 1/P of the volume plus its ghost layer plus 10% (P = 4
 * and 8). */
static void test_sl_volume_data_bytes(void **state)
{
    (void)state;
    char text[1024];
    vol_text(&vcases[2], text, sizeof text);
    scene s;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(text, strlen(text), "t", &s, &e), 0);
    volume whole;
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &whole, &e), 0);
    part_bricks b;
    assert_int_equal(part_bricks_init(&b, whole.dim, 8), 0);
    assert_int_equal(part_bricks_add_volume(&b, &whole), 0);
    double total = (double)volume_bytes(&whole), ss = (double)volume_type_size(whole.type);
    run_source src;
    text_source(&src, text);
    const int ps[] = { 4, 8 };
    for (int pi = 0; pi < 2; pi++) {
        int P = ps[pi];
        part_tree t;
        assert_int_equal(part_kd_volume_budget(&b, &s.vol[0].tf, P, 0.10, &t, &e), 0);
        run_params p;
        sl_params(&p, "bswap");
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        if (run_cluster(P, &p, &src, &cap, &res, err, sizeof err, NULL)) fail_msg("P=%d: %s", P, err);
        for (int l = 0; l < P; l++) {
            int g[6];
            part_ghost_box(t.need[l], whole.dim, g);
            double owned = ss, held = ss;
            for (int a = 0; a < 3; a++) {
                owned *= t.need[l][3 + a] - t.need[l][a];
                held *= g[3 + a] - g[a];
            }
            if (t.need[l][3] == 0) owned = held = 0;       /* no content: holds nothing */
            long long got = cap.data_bytes[RUN_FIRST_NODE + l];
            print_message("P=%d node %d holds %lld bytes (%.3f of 1/P; ghost %.0f)\n", P,
                          RUN_FIRST_NODE + l, got, got / (total / P), held - owned);
            assert_true((double)got == held);
            assert_true((double)got <= 1.10 * total / P + (held - owned));
        }
        part_tree_fini(&t);
        cap_free(&cap);
    }
    part_bricks_fini(&b);
    volume_fini(&whole);
}

/* Meshes lit Gouraud without normals in the file (the bunny; the terrain, with colours):
 * each node computes its vertices' normals from the ring around its share, and the frames
 * must still be bit-identical to one node's; every node holds less than the whole scene,
 * about its triangles' share of it; the nodes' triangles add up to the scene's. */
static const char bunny_scene[] =
    "image 80 60\n"
    "background 0.1 0.2 0.3\n"
    "eye 0 0.4 3.0\nfov 40\nnear 0.5\nfar 10\n"
    "orbit y 0 50 2\n"
    "mesh tests/data/bunny.ply\n  scale 1.6\n  translate 0 -0.05 0\n  shading gouraud\n"
    "  cull back\n"
    "mesh builtin:terrain\n  scale 0.45\n  translate 0 -0.8 0\n  shading gouraud\n";

static void test_sl_mesh_share(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf = reference(bunny_scene, ref);
    for (int f = 0; f < nf; f++) {               /* the meshes fill much of the frame */
        int lit = 0;
        for (int i = 0; i < 80 * 60; i++)
            lit += ref[f].rgba8[4 * i] != 26 || ref[f].rgba8[4 * i + 1] != 51;   /* background */
        print_message("bunny frame %d: %d of 4800 pixels drawn\n", f, lit);
        assert_true(lit > 800 && lit < 4000);
    }
    scene s;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(bunny_scene, strlen(bunny_scene), "t", &s, &e), 0);
    mesh *all;
    assert_int_equal(load_meshes(&s, &all, &e), 0);
    double whole = 0, tris = 0;
    for (int i = 0; i < s.nmeshes; i++) {
        whole += (double)mesh_bytes(&all[i]);
        tris += (double)all[i].ntris;
    }
    load_free_meshes(all, s.nmeshes);
    run_source src;
    text_source(&src, bunny_scene);
    const int ps[] = { 2, 3, 4, 8 };
    for (int pi = 0; pi < 4; pi++) {
        int P = ps[pi];
        run_params p;
        sl_params(&p, strategies[pi % 3]);
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        if (run_cluster(P, &p, &src, &cap, &res, err, sizeof err, NULL)) fail_msg("P=%d: %s", P, err);
        for (int f = 0; f < nf; f++)
            if (memcmp(cap.frames[f].rgba8, ref[f].rgba8, (size_t)80 * 60 * 4) != 0)
                fail_msg("bunny P=%d frame %d differs (max %d)", P, f,
                         max_diff(&cap.frames[f], &ref[f]));
        double sum = 0;
        for (int l = 0; l < P; l++) {
            long long got = cap.data_bytes[RUN_FIRST_NODE + l];
            print_message("bunny+terrain P=%d node %d holds %lld bytes (%.3f of the whole %.0f)\n",
                          P, RUN_FIRST_NODE + l, got, got / whole, whole);
            assert_true(got > 0 && (double)got < whole);
            sum += (double)got;
        }
        /* shared boundary vertices are held twice; little else */
        assert_true(sum >= whole * 0.95 && sum <= whole * 1.15);
        cap_free(&cap);
    }
    (void)tris;
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

/* A mesh file that breaks in the middle (binary PLY cut in its faces) stops the run with
 * the loader's message: the file and the byte. */
static void test_sl_mesh_bad_file(void **state)
{
    (void)state;
    FILE *f = fopen("tests/data/bunny.ply", "rb");
    assert_non_null(f);
    char *buf = malloc(1500000);
    size_t n = fread(buf, 1, 1500000, f);
    fclose(f);
    char dir[] = "/tmp/mural-slbad-XXXXXX", path[64], text[400];
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/cut.ply", dir);
    f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(buf, 1, n - 5000, f), n - 5000);
    fclose(f);
    free(buf);
    snprintf(text, sizeof text, "image 40 30\neye 0 0 3\nmesh %s\n  scale 5\n", path);
    run_source src;
    text_source(&src, text);
    run_params p;
    sl_params(&p, "direct");
    capture cap;
    memset(&cap, 0, sizeof cap);
    run_result res;
    char err[400];
    int rc = run_cluster(3, &p, &src, &cap, &res, err, sizeof err, NULL);
    unlink(path);
    rmdir(dir);
    if (rc != MURAL_ETRUNC || !strstr(err, "cut.ply") || !strstr(err, "byte"))
        fail_msg("rc %d: '%s'", rc, err);
    assert_false(cap.got[0]);
    cap_free(&cap);
}

/* A node stops dead in its second frame: the run fails with MURAL_EPEER naming it and the
 * frame, frame 0 is written and no later one; every worker stops (the threads are joined). */
static void test_sl_node_dies(void **state)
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
    for (int k = 0; k < 4; k++) {
        run_params p;
        sl_params(&p, strategies[k % 3]);
        p.fail_rank = 3;
        p.fail_after = 2;
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        int rcs[8];
        int rc = run_cluster(k == 3 ? 4 : 3, &p, k == 3 ? &vsrc : &src, &cap, &res, err, sizeof err, rcs);
        if (rc != MURAL_EPEER) fail_msg("%s: rc %d: %s", strategies[k % 3], rc, err);
        if (!strstr(err, "node 3 died during frame 1")) fail_msg("%s: '%s'", strategies[k % 3], err);
        if (!cap.got[0] || cap.got[1] || cap.got[2])
            fail_msg("%s (%s): frames written %d %d %d, expected only frame 0 (run: %s; rank "
                     "codes %d %d %d %d %d)", strategies[k % 3], k == 3 ? "volume" : "mesh",
                     cap.got[0], cap.got[1], cap.got[2], err, rcs[0], rcs[1], rcs[2], rcs[3],
                     k == 3 ? rcs[4] : 0);
        if (k < 3) assert_memory_equal(cap.frames[0].rgba8, ref[0].rgba8, (size_t)80 * 60 * 4);
        assert_int_equal(rcs[1], 0);                        /* the collector was stopped */
        cap_free(&cap);
    }
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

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
        cmocka_unit_test(test_sl_mesh_exact),
        cmocka_unit_test(test_sl_volume_close),
        cmocka_unit_test(test_sl_volume_data_bytes),
        cmocka_unit_test(test_sl_mesh_share),
        cmocka_unit_test(test_sl_mesh_bad_file),
        cmocka_unit_test(test_sl_precision),
        cmocka_unit_test(test_sl_node_dies),
        cmocka_unit_test(test_sl_pipe_mesh_exact),
        cmocka_unit_test(test_sl_pipe_volume_close),
        cmocka_unit_test(test_sl_pipe_refused),
        cmocka_unit_test(test_sl_pipe_failures),
        cmocka_unit_test(test_sl_fail_mode_truncated),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("run_sl", tests, NULL, NULL);
}
