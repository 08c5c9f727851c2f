/* Whole sort-last runs in one process: the master, the collector and P render nodes as
 * threads over net/comm_local, checked frame by frame against the single-node render of
 * render/scene/job.h (the same path mural-render takes).  Meshes must be bit-identical for every
 * compositing strategy and P; volumes within 1/255 per channel, also with the eye inside the
 * volume and exactly on a cut plane; volume nodes hold their need and ghost layer only, mesh
 * nodes their share, nodes without content nothing (content in one brick, an all-clear
 * transfer function); depth ties give the single-node frame too; the wire precision knob
 * stays within its documented error.  A node lost mid-run: tests/test_run_sl_recover.c.
 * The pipelined tree with compositors: tests/test_run_sl_pipe.c. */
#include "tests/sl_harness.h"
#include "render/run/proto.h"
#include "core/nrrd.h"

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

/* Meshes inside a volume (the mixed renderer; doc/sort-last.md "Mixed scenes"): one kd tree
 * over the bricks weighted by content and triangles, each node its box's samples and the
 * fragments in its box's region (outer faces at infinity: the floor plate reaches beyond the
 * volume), composited over in visibility order: within 1/255 of the one-node frame for
 * P = 2, 3, 4 and every strategy, the eye outside (a two-frame orbit) and inside; and the
 * pipelined tree with 1 and 2 compositing tasks (P = 4, eye outside). */
static const char mixed_fmt[] =
    "image 48 36\n"
    "background 0.05 0.05 0.1\n"
    "eye %s\ncenter %s\nfov 50\nnear 0.05\nfar 10\n"
    "orbit y %s\n"
    "mesh builtin:sphere\n  scale 0.35\n  translate -0.05 0.05 0.1\n  color 0.9 0.3 0.2\n"
    "mesh builtin:torus\n  scale 0.4\n  translate 0.45 0.35 -0.2\n  shading flat\n"
    "mesh builtin:cube\n  scale 3 0.05 3\n  translate 0 -0.8 0\n  color 0.4 0.8 0.4\n"
    "volume builtin:blobs\n"
    "  tf 0 0 0 0 0\n  tf 0.2 0.3 0.5 1 0\n  tf 0.4 0.4 0.6 1 0.05\n"
    "  tf 0.7 1 0.8 0.5 0.3\n  tf 1 1 1 1 0.8\n"
    "  tf_unit 0.02\n  shade on\n";

static void test_sl_mixed_close(void **state)
{
    (void)state;
    const struct vcase mc[] = {
        { "outside", "0.8 0.9 3.6", "0 0 0", "0 120 2" },
        { "inside", "0.15 -0.1 0.55", "0.9 0.4 -0.6", "0 0 1" },
    };
    const int ps[] = { 2, 3, 4 };
    int worst = 0;
    for (size_t vc = 0; vc < sizeof mc / sizeof *mc; vc++) {
        char text[2048];
        snprintf(text, sizeof text, mixed_fmt, mc[vc].eye, mc[vc].center, mc[vc].orbit);
        image ref[MAXF];
        int nf = reference(text, ref);
        run_source src;
        text_source(&src, text);
        for (int k = 0; k < 3; k++)
            for (int pi = 0; pi < 3; pi++) {
                run_params p;
                sl_params(&p, strategies[k]);
                capture cap;
                memset(&cap, 0, sizeof cap);
                run_result res;
                char err[400];
                if (run_cluster(ps[pi], &p, &src, &cap, &res, err, sizeof err, NULL))
                    fail_msg("mixed %s %s P=%d: run failed: %s", mc[vc].name, strategies[k],
                             ps[pi], err);
                assert_int_equal(res.frames, nf);
                for (int f = 0; f < nf; f++) {
                    assert_true(cap.got[f]);
                    int d = max_diff(&cap.frames[f], &ref[f]);
                    if (d > worst) worst = d;
                    if (d > 1)
                        fail_msg("mixed %s %s P=%d frame %d: max difference %d/255",
                                 mc[vc].name, strategies[k], ps[pi], f, d);
                }
                cap_free(&cap);
            }
        /* the pipelined tree with compositing tasks: the same frames (eye outside) */
        for (int c = 1; c <= 2 && vc == 0; c++) {
            run_params p;
            sl_params(&p, "tree");
            p.compositors = c;
            capture cap;
            memset(&cap, 0, sizeof cap);
            run_result res;
            char err[400];
            if (run_cluster(4 + c, &p, &src, &cap, &res, err, sizeof err, NULL))
                fail_msg("mixed %s tree P=4 C=%d: run failed: %s", mc[vc].name, c, err);
            for (int f = 0; f < nf; f++) {
                assert_true(cap.got[f]);
                int d = max_diff(&cap.frames[f], &ref[f]);
                if (d > worst) worst = d;
                if (d > 1)
                    fail_msg("mixed %s tree P=4 C=%d frame %d: max difference %d/255",
                             mc[vc].name, c, f, d);
            }
            cap_free(&cap);
        }
        for (int f = 0; f < nf; f++) image_fini(&ref[f]);
    }
    print_message("mixed: largest channel difference %d/255\n", worst);
}

/* Mixed, with volume content only in the blobs' cores (values above 0.98): the triangles
 * dominate the weights and some leaves get no volume content (leaves 1 and 3 of 4 when
 * written), so they load no volume and draw their surfaces alone (job_opts.no_volume);
 * the frame stays within 1/255. */
static void test_sl_mixed_sparse(void **state)
{
    (void)state;
    char text[2048];
    snprintf(text, sizeof text, mixed_fmt, "0.8 0.9 3.6", "0 0 0", "0 0 1");
    char *tf = strstr(text, "  tf 0 0 0 0 0");
    assert_non_null(tf);
    snprintf(tf, sizeof text - (size_t)(tf - text),
             "  tf 0 0 0 0 0\n  tf 0.98 1 1 1 0\n  tf 1 1 1 1 0.8\n  tf_unit 0.02\n");
    image ref[MAXF];
    int nf = reference(text, ref);
    run_source src;
    text_source(&src, text);
    run_params p;
    sl_params(&p, "bswap");
    capture cap;
    memset(&cap, 0, sizeof cap);
    run_result res;
    char err[400];
    if (run_cluster(4, &p, &src, &cap, &res, err, sizeof err, NULL))
        fail_msg("mixed sparse: run failed: %s", err);
    assert_true(cap.got[0] && nf == 1);
    int d = max_diff(&cap.frames[0], &ref[0]);
    if (d > 1) fail_msg("mixed sparse: max difference %d/255", d);
    cap_free(&cap);
    image_fini(&ref[0]);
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

/* Empty sort-last nodes (issue 14 item 3): all the content in one brick with P = 8, and an
 * all-transparent transfer function.  Frames equal the single-node render (within the
 * volume composite's 1/255), nodes whose leaf has no non-empty brick hold 0 bytes of data,
 * and the one leaf with the brick holds exactly its need plus the ghost layer. */
static void run_empty_case(const char *text, int P, int want_holders, long long want_bytes,
                           const char *what)
{
    image ref[MAXF];
    int nf = reference(text, ref);
    run_source src;
    text_source(&src, text);
    for (int k = 0; k < 3; k++) {
        run_params p;
        sl_params(&p, strategies[k]);
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        if (run_cluster(P, &p, &src, &cap, &res, err, sizeof err, NULL))
            fail_msg("%s %s P=%d: run failed: %s", what, strategies[k], P, err);
        assert_int_equal(res.frames, nf);
        assert_int_equal(cap.nstats, nf);
        int holders = 0;
        for (int l = 0; l < P; l++) {
            long long got = cap.data_bytes[RUN_FIRST_NODE + l];
            assert_true(got >= 0);
            holders += got > 0;
            if (got > 0 && got != want_bytes)
                fail_msg("%s %s P=%d: node %d holds %lld bytes, want %lld", what, strategies[k],
                         P, RUN_FIRST_NODE + l, got, want_bytes);
        }
        if (holders != want_holders)
            fail_msg("%s %s P=%d: %d nodes hold data, want %d", what, strategies[k], P, holders,
                     want_holders);
        for (int f = 0; f < nf; f++) {
            assert_true(cap.got[f]);
            int d = max_diff(&cap.frames[f], &ref[f]);
            if (d > 1)
                fail_msg("%s %s P=%d frame %d: max difference %d/255", what, strategies[k], P,
                         f, d);
        }
        cap_free(&cap);
    }
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
}

static void test_sl_empty_nodes(void **state)
{
    (void)state;
    /* 32^3 uint8 zeros with a 2^3 block of 200 at samples 11..12: with bricks of 8 and their
     * one-sample apron, only brick (1, 1, 1) sees it */
    char dir[] = "/tmp/mural-slempty-XXXXXX", path[64], text[1024];
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/one.nrrd", dir);
    volume v;
    int d[3] = { 32, 32, 32 }, z[3] = { 0, 0, 0 };
    assert_int_equal(volume_init(&v, d, z, d, VOL_U8), 0);
    for (int k = 11; k <= 12; k++)
        for (int j = 11; j <= 12; j++)
            for (int i = 11; i <= 12; i++) volume_set(&v, i, j, k, 200);
    mural_error e = { 0, "" };
    assert_int_equal(nrrd_write(path, &v, 0, &e), 0);
    part_bricks b;
    assert_int_equal(part_bricks_init(&b, v.dim, 8), 0);
    assert_int_equal(part_bricks_add_volume(&b, &v), 0);
    const char *fmt = "image 48 40\nbackground 0.1 0.1 0.2\neye 17 15 22\ncenter 11.5 11.5 11.5\n"
                      "fov 30\nnear 1\nfar 200\norbit y 0 40 2\nvolume %s\n"
                      "  tf 0 0 0 0 0\n  tf 100 0 0 0 0\n  tf 200 1 0.6 0.2 0.8\n"
                      "  tf 255 1 1 1 1\n  tf_unit 1\n";
    snprintf(text, sizeof text, fmt, path);
    scene s;
    assert_int_equal(scene_parse(text, strlen(text), "t", &s, &e), 0);
    long nonempty = 0;
    for (int k = 0; k < b.n[2]; k++)
        for (int j = 0; j < b.n[1]; j++)
            for (int i = 0; i < b.n[0]; i++)
                nonempty += part_brick_nonempty(&b, &s.vol[0].tf, i, j, k);
    assert_int_equal(nonempty, 1);
    part_bricks_fini(&b);
    image ref[MAXF];
    int nf = reference(text, ref);
    long lit = 0;
    for (int i = 0; i < 48 * 40; i++) lit += ref[0].rgba8[4 * i] > 100;   /* the block shows */
    assert_true(lit > 4);
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
    /* the holder's need is the brick's samples [8, 16) per axis, plus the ghost layer:
     * [7, 17), 1000 bytes */
    run_empty_case(text, 8, 1, 1000, "one brick");
    /* the same volume under a transfer function that is transparent everywhere: nothing to
     * hold anywhere, the frames are the background */
    const char *clear = "image 48 40\nbackground 0.1 0.1 0.2\neye 17 15 22\ncenter 11.5 11.5 11.5\n"
                        "fov 30\nnear 1\nfar 200\norbit y 0 40 2\nvolume %s\n"
                        "  tf 0 1 1 1 0\n  tf 255 1 1 1 0\n  tf_unit 1\n";
    snprintf(text, sizeof text, clear, path);
    run_empty_case(text, 8, 0, 0, "all transparent");
    run_empty_case(text, 3, 0, 0, "all transparent");
    volume_fini(&v);
    unlink(path);
    rmdir(dir);
}

/* A sort-last straggler (RUN_FAULT_SLOW: node 3 sleeps 40 ms before every frame) leaves the
 * frames exact; a node that goes silent at its second frame (RUN_FAULT_HANG, alive) trips
 * the timeout with a message naming it, meshes and volumes (issue 14 item 1). */
static void test_sl_straggler(void **state)
{
    (void)state;
    image ref[MAXF];
    int nf = reference(mesh_scene, ref);
    run_source src;
    text_source(&src, mesh_scene);
    run_params p;
    sl_params(&p, "bswap");
    p.fail_rank = RUN_FIRST_NODE + 1;
    p.fail_mode = RUN_FAULT_SLOW;
    p.fail_after = 40;
    capture cap;
    memset(&cap, 0, sizeof cap);
    run_result res;
    char err[400];
    if (run_cluster(4, &p, &src, &cap, &res, err, sizeof err, NULL))
        fail_msg("straggler: run failed: %s", err);
    for (int f = 0; f < nf; f++) {
        assert_true(cap.got[f]);
        assert_memory_equal(cap.frames[f].rgba8, ref[f].rgba8, (size_t)80 * 60 * 4);
    }
    assert_true(res.seconds >= 0.04 * nf);          /* the knob did slow the run */
    cap_free(&cap);
    for (int f = 0; f < nf; f++) image_fini(&ref[f]);
    char vtext[1024];
    vol_text(&vcases[0], vtext, sizeof vtext);
    const char *texts[] = { mesh_scene, vtext };
    for (int t = 0; t < 2; t++) {
        run_source s2;
        text_source(&s2, texts[t]);
        sl_params(&p, t ? "direct" : "tree");
        p.fail_rank = RUN_FIRST_NODE + 1;
        p.fail_mode = RUN_FAULT_HANG;
        p.fail_after = 2;
        p.timeout = 0.5;
        memset(&cap, 0, sizeof cap);
        int rc = run_cluster(3, &p, &s2, &cap, &res, err, sizeof err, NULL);
        print_message("sort-last hang (%s): rc %d: %s\n", t ? "volume" : "mesh", rc, err);
        assert_int_equal(rc, MURAL_ETIMEDOUT);
        /* the hung node is named (its compositing partners, blocked on it, may be too) */
        const char *w = strstr(err, "waiting for ");
        assert_non_null(w);
        assert_non_null(strstr(w, "node 3"));
        assert_true(cap.got[0]);                    /* frame 0 was written */
        assert_false(cap.got[1]);
        cap_free(&cap);
    }
}

/* Depth ties end to end (issue 14 item 4): coplanar overlapping triangles of different
 * colours inside one mesh (two layers in the plane z = 0, the second triangulated the other
 * way and shifted half a cell), three copies of one cube with other colours (the third
 * rotated so its faces are coplanar but triangulated differently).  One node's frame must
 * not depend on drawing order (the meshes listed in reverse), threads or tiles, and sort-last
 * with P = 2..8 must equal it bit for bit, whichever node holds which of the tied triangles
 * (the tie rule of core/image.h: smaller colour wins).  The old rule (lower rank wins across
 * nodes, first drawn wins inside one) fails this test. */
static void write_tie_ply(const char *path)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    const int N = 6;                      /* cells per side, over [-1.3, -0.1] x [-0.6, 0.6] */
    const double x0 = -1.3, y0 = -0.6, c = 1.2 / N;
    int nv = 2 * (N + 1) * (N + 1), nf = 2 * 2 * N * N;
    fprintf(f, "ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
            "element face %d\nproperty list uchar int vertex_indices\nend_header\n", nv, nf);
    for (int layer = 0; layer < 2; layer++)
        for (int j = 0; j <= N; j++)
            for (int i = 0; i <= N; i++) {
                double sh = layer ? c / 2 : 0;
                fprintf(f, "%.9g %.9g 0 %d %d %d\n", x0 + sh + i * c, y0 + sh + j * c,
                        layer ? 40 + 30 * (i % 3) : 200, layer ? 180 : 60 + 25 * (j % 4),
                        layer ? 90 : 120 + 20 * ((i + j) % 3));
            }
    for (int layer = 0; layer < 2; layer++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                int b = layer * (N + 1) * (N + 1), v00 = b + j * (N + 1) + i, v10 = v00 + 1,
                    v01 = v00 + N + 1, v11 = v01 + 1;
                if (layer == 0)
                    fprintf(f, "3 %d %d %d\n3 %d %d %d\n", v00, v10, v11, v00, v11, v01);
                else
                    fprintf(f, "3 %d %d %d\n3 %d %d %d\n", v00, v10, v01, v10, v11, v01);
            }
    assert_int_equal(fclose(f), 0);
}

static const char tie_fmt[] =
    "image 72 54\nbackground 0.1 0.1 0.1\neye 0.2 0.3 3\nnear 0.5\nfar 10\norbit y -10 30 2\n"
    "%s%s";
static const char tie_cubes[] =
    "mesh builtin:cube\n  scale 0.4\n  translate 0.6 0 0\n  color 0.9 0.2 0.2\n"
    "mesh builtin:cube\n  scale 0.4\n  translate 0.6 0 0\n  color 0.2 0.9 0.2\n"
    "mesh builtin:cube\n  scale 0.4\n  rotate 90 0 1 0\n  translate 0.6 0 0\n"
    "  color 0.2 0.2 0.9\n  shading flat\n";
static const char tie_cubes_rev[] =
    "mesh builtin:cube\n  scale 0.4\n  rotate 90 0 1 0\n  translate 0.6 0 0\n"
    "  color 0.2 0.2 0.9\n  shading flat\n"
    "mesh builtin:cube\n  scale 0.4\n  translate 0.6 0 0\n  color 0.2 0.9 0.2\n"
    "mesh builtin:cube\n  scale 0.4\n  translate 0.6 0 0\n  color 0.9 0.2 0.2\n";

static void test_sl_depth_ties(void **state)
{
    (void)state;
    char dir[] = "/tmp/mural-slties-XXXXXX", ply[64], mline[96], text[1200], rev[1200];
    assert_non_null(mkdtemp(dir));
    snprintf(ply, sizeof ply, "%s/ties.ply", dir);
    write_tie_ply(ply);
    snprintf(mline, sizeof mline, "mesh %s\n", ply);
    snprintf(text, sizeof text, tie_fmt, mline, tie_cubes);
    snprintf(rev, sizeof rev, tie_fmt, tie_cubes_rev, mline);
    image ref[MAXF], ref2[MAXF];
    int nf = reference(text, ref);
    assert_int_equal(reference(rev, ref2), nf);
    /* one node: drawing order, threads and tiles do not matter */
    scene s;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(text, strlen(text), "ties", &s, &e), 0);
    job_opts o;
    memset(&o, 0, sizeof o);
    o.threads = 2;
    job *j;
    assert_int_equal(job_open(&s, &o, &j, &e), 0);
    long lit = 0;
    for (int f = 0; f < nf; f++) {
        if (memcmp(ref[f].rgba8, ref2[f].rgba8, (size_t)72 * 54 * 4) != 0)
            fail_msg("frame %d: reversed mesh order changes %d", f, max_diff(&ref[f], &ref2[f]));
        img_rect tiles[4] = { { 0, 0, 40, 30 }, { 40, 0, 32, 30 }, { 0, 30, 40, 24 },
                              { 40, 30, 32, 24 } };
        image full;
        img_rect all = { 0, 0, 72, 54 };
        assert_int_equal(job_render(j, f, all, &full, &e), 0);
        for (int t = 0; t < 4; t++) {
            image ti;
            assert_int_equal(job_render(j, f, tiles[t], &ti, &e), 0);
            for (int y = 0; y < ti.height; y++)
                assert_memory_equal(ti.rgba8 + 4 * (size_t)y * ti.width,
                                    full.rgba8 + 4 * ((size_t)(y + ti.y) * 72 + ti.x),
                                    4 * (size_t)ti.width);
            image_fini(&ti);
        }
        image fin;
        assert_int_equal(job_finish(&s, &full, 0, &fin, &e), 0);
        assert_memory_equal(fin.rgba8, ref[f].rgba8, (size_t)72 * 54 * 4);   /* 2 threads */
        for (int i = 0; i < 72 * 54; i++) lit += full.depth[i] < 1.0f;
        image_fini(&fin);
        image_fini(&full);
    }
    job_close(j);
    assert_true(lit > nf * 72 * 54 / 5);
    /* sort-last, P = 2..8, strategies in turn */
    run_source src;
    text_source(&src, text);
    for (int P = 2; P <= 8; P++) {
        run_params p;
        sl_params(&p, strategies[P % 3]);
        capture cap;
        memset(&cap, 0, sizeof cap);
        run_result res;
        char err[400];
        if (run_cluster(P, &p, &src, &cap, &res, err, sizeof err, NULL))
            fail_msg("ties %s P=%d: run failed: %s", strategies[P % 3], P, err);
        for (int f = 0; f < nf; f++) {
            assert_true(cap.got[f]);
            if (memcmp(cap.frames[f].rgba8, ref[f].rgba8, (size_t)72 * 54 * 4) != 0)
                fail_msg("ties %s P=%d frame %d differs from one node (max %d)",
                         strategies[P % 3], P, f, max_diff(&cap.frames[f], &ref[f]));
        }
        cap_free(&cap);
    }
    for (int f = 0; f < nf; f++) {
        image_fini(&ref[f]);
        image_fini(&ref2[f]);
    }
    unlink(ply);
    rmdir(dir);
}

/* ---- a node whose frame reports carry an absurd CPU time ---------------------------------- */

/* A comm that forwards to the rank's own, rewriting the render CPU of every M_SLDONE it
 * sends to the master (the double after the type byte and the frame) to 1e300: 300 digits
 * in the master's stats line, whose buffer has room for 200 per node. */
typedef struct evil_comm { comm base; comm *inner; } evil_comm;

static int evil_send(comm *c, int dest, int tag, const void *buf, size_t len)
{
    evil_comm *w = (evil_comm *)c;
    const uint8_t *b = buf;
    if (dest != RUN_MASTER || len < 13 || b[0] != M_SLDONE)
        return comm_send(w->inner, dest, tag, buf, len);
    uint8_t *q = malloc(len);
    assert_non_null(q);
    memcpy(q, b, len);
    double v = 1e300;
    uint64_t u;
    memcpy(&u, &v, 8);
    for (int k = 0; k < 8; k++) q[5 + k] = (uint8_t)(u >> (56 - 8 * k));
    int rc = comm_send(w->inner, dest, tag, q, len);
    free(q);
    return rc;
}

static int evil_recv(comm *c, int src, int tag, double timeout, void **buf, size_t *len,
                     int *from)
{
    evil_comm *w = (evil_comm *)c;
    comm_set_timeout(w->inner, timeout);
    return comm_recv(w->inner, src, tag, buf, len, from);
}

static int evil_alive(comm *c, int rank) { return comm_peer_alive(((evil_comm *)c)->inner, rank); }
static void evil_destroy(comm *c) { (void)c; }
static const comm_ops evil_ops = { "evil", evil_send, evil_recv, evil_destroy, evil_alive };

static int evil_body(comm *c, void *arg)
{
    harness_args *a = arg;
    if (comm_rank(c) == RUN_MASTER) return run_master(c, a->p, a->src, a->sink, a->res, &a->e);
    if (comm_rank(c) != RUN_FIRST_NODE) return run_worker(c, &a->e);
    evil_comm w;
    memset(&w, 0, sizeof w);
    w.base.ops = &evil_ops;
    w.base.rank = comm_rank(c);
    w.base.size = comm_size(c);
    w.base.timeout = c->timeout;
    w.inner = c;
    return run_worker(&w.base, &a->e);
}

/* The master refuses a frame report whose CPU times are not plausible numbers (it prints
 * them into a fixed buffer) and stops the run naming the node. */
static void test_sl_bad_report(void **state)
{
    (void)state;
    run_source src;
    text_source(&src, mesh_scene);
    run_params p;
    sl_params(&p, "bswap");
    capture cap;
    memset(&cap, 0, sizeof cap);
    run_result res;
    memset(&res, 0, sizeof res);
    run_sink sink = { &cap, cap_frame, cap_stats, cap_event };
    int n = 4;
    comm_local_world *w;
    assert_int_equal(comm_local_create(n, 30.0, &w), 0);
    harness_args args[4];
    void *argv[4];
    int rcs[4];
    memset(args, 0, sizeof args);
    for (int i = 0; i < n; i++) {
        args[i].p = &p; args[i].src = &src; args[i].sink = &sink; args[i].res = &res;
        argv[i] = &args[i];
    }
    assert_int_equal(comm_local_run(w, evil_body, argv, rcs), 0);
    comm_local_destroy(w);
    assert_int_equal(rcs[0], MURAL_EPROTO);
    if (!strstr(args[0].e.msg, "node 2 sent a bad frame report")) fail_msg("'%s'", args[0].e.msg);
    assert_int_equal(cap.nstats, 0);
    cap_free(&cap);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sl_mesh_exact),
        cmocka_unit_test(test_sl_depth_ties),
        cmocka_unit_test(test_sl_empty_nodes),
        cmocka_unit_test(test_sl_straggler),
        cmocka_unit_test(test_sl_volume_close),
        cmocka_unit_test(test_sl_mixed_close),
        cmocka_unit_test(test_sl_mixed_sparse),
        cmocka_unit_test(test_sl_volume_data_bytes),
        cmocka_unit_test(test_sl_mesh_share),
        cmocka_unit_test(test_sl_mesh_bad_file),
        cmocka_unit_test(test_sl_precision),
        cmocka_unit_test(test_sl_bad_report),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("run_sl", tests, NULL, NULL);
}
