/* Sort-last of real scenes inside one process, the network-free half of issue 6's tests.
 * Meshes: the built-in "mesh" scene's meshes are cut by the kd tree (render/partition/),
 * each rank rasterises only its triangles (render/raster/) and crops to its screen bounding
 * rectangle; every compositing strategy must give a frame bit-identical to the rasteriser
 * drawing the whole scene, P = 2, 3, 5, 8.  Volumes: the built-in "volume" scene is cut by
 * the content-balanced kd tree, each rank ray-casts only its box (render/volume/volume.h), and
 * every strategy composites in the visibility order from the tree and the eye; the frame
 * must match the whole-volume render to float rounding, with the eye outside the volume,
 * inside it, and exactly on a cut plane. */
#include "core/camera.h"
#include "core/err.h"
#include "core/image.h"
#include "core/mem.h"
#include "core/mesh.h"
#include "core/scene.h"
#include "net/comm.h"
#include "net/comm_local.h"
#include "render/compose/compose.h"
#include "render/scene/load.h"
#include "render/partition/partition.h"
#include "render/renderer.h"
#include "render/scene/scenes.h"
#include "render/scene/loadvol.h"
#include "render/volume/volume.h"

#include <math.h>
#include <string.h>

#include "tests/test_main.h"

#define MAXP 8

static scene   scn;
static mesh   *full;          /* scn.nmeshes meshes with vertex normals */
static image   pieces[MAXP];
static const comp_strategy *strat;
static image   out[MAXP];

static int render_meshes(const mesh *ms, img_rect tile, image *img)
{
    const renderer *r = &renderer_raster;
    renderer_input in;
    memset(&in, 0, sizeof in);
    in.scn = &scn;
    in.meshes = ms;
    void *st;
    mural_error e = { 0 };
    int rc = r->prepare(&in, &st, &e);
    if (rc) return rc;
    camera cam = scene_camera(&scn, 0);
    rc = renderer_render(r, st, &cam, scn.width, scn.height, tile, img, &e);
    r->destroy(st);
    return rc;
}

static int body_op = COMP_DEPTH;
static const int *body_order;

static int body(comm *c, void *arg)
{
    (void)arg;
    int r = comm_rank(c);
    comp_params p = { body_op, scn.width, scn.height, 0, body_order, 0, 0, 0, COMP_WIRE_RLE, 0, 0 };
    return comp_run(strat, c, &p, &pieces[r], &out[r], NULL, NULL);
}

static void test_mesh_scene_bit_identical(void **state)
{
    (void)state;
    assert_int_equal(scenes_get("mesh", &scn), 0);
    scn.width = 240;
    scn.height = 180;
    mural_error e = { 0 };
    assert_int_equal(load_meshes(&scn, &full, &e), 0);
    for (int i = 0; i < scn.nmeshes; i++)
        if (!full[i].nrm) assert_int_equal(mesh_compute_normals(&full[i]), 0);
    img_rect frame = { 0, 0, scn.width, scn.height };
    image ref;
    assert_int_equal(render_meshes(full, frame, &ref), 0);
    assert_false(rect_empty(image_active_rect(&ref)));

    const int ps[] = { 2, 3, 5, 8 };
    for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++) {
        int P = ps[pi];
        /* each mesh is cut into P kd leaves; rank r draws leaf r of every mesh, sharing the
         * full vertex arrays (so vertex normals are the full mesh's) */
        uint32_t *tris[SCENE_MAX_MESHES][MAXP];
        size_t ntris[SCENE_MAX_MESHES][MAXP];
        for (int i = 0; i < scn.nmeshes; i++) {
            int *owner = mem_alloc(full[i].ntris * sizeof *owner);
            part_tree t;
            assert_int_equal(part_kd_mesh(&full[i], NULL, P, &t, owner, NULL), 0);
            for (int r = 0; r < P; r++) {
                tris[i][r] = mem_alloc(full[i].ntris * 3 * sizeof(uint32_t));
                ntris[i][r] = 0;
            }
            for (size_t k = 0; k < full[i].ntris; k++) {
                int r = owner[k];
                memcpy(tris[i][r] + 3 * ntris[i][r]++, full[i].tri + 3 * k, 3 * sizeof(uint32_t));
            }
            part_tree_fini(&t);
            mem_free(owner);
        }
        for (int r = 0; r < P; r++) {
            mesh sub[SCENE_MAX_MESHES];
            for (int i = 0; i < scn.nmeshes; i++) {
                sub[i] = full[i];
                sub[i].tri = tris[i][r];
                sub[i].ntris = ntris[i][r];
            }
            image whole;
            assert_int_equal(render_meshes(sub, frame, &whole), 0);
            img_rect act = image_active_rect(&whole);
            memset(&pieces[r], 0, sizeof pieces[r]);
            if (!rect_empty(act)) assert_int_equal(image_crop(&whole, act, &pieces[r]), 0);
            image_fini(&whole);
        }
        for (int si = 0; si < comp_strategy_count(); si++) {
            strat = comp_strategy_at(si);
            comm_local_world *w;
            assert_int_equal(comm_local_create(P, 10.0, &w), 0);
            int rcs[MAXP];
            memset(out, 0, sizeof out);
            assert_int_equal(comm_local_run(w, body, NULL, rcs), 0);
            comm_local_destroy(w);
            for (int r = 0; r < P; r++) assert_int_equal(rcs[r], 0);
            size_t n = (size_t)scn.width * scn.height;
            if (memcmp(out[0].rgba8, ref.rgba8, 4 * n) || memcmp(out[0].depth, ref.depth, 4 * n))
                print_message("%s P=%d differs from the full render\n", strat->name, P);
            assert_memory_equal(out[0].rgba8, ref.rgba8, 4 * n);
            assert_memory_equal(out[0].depth, ref.depth, 4 * n);
            for (int r = 0; r < P; r++) image_fini(&out[r]);
        }
        for (int r = 0; r < P; r++) image_fini(&pieces[r]);
        for (int i = 0; i < scn.nmeshes; i++)
            for (int r = 0; r < P; r++) mem_free(tris[i][r]);
    }
    image_fini(&ref);
    load_free_meshes(full, scn.nmeshes);
}

static void test_volume_scene_matches(void **state)
{
    (void)state;
    assert_int_equal(scenes_get("volume", &scn), 0);
    scn.width = 120;
    scn.height = 100;
    mural_error e = { 0 };
    volume vol;
    assert_int_equal(load_volume(&scn, 0, NULL, NULL, &vol, &e), 0);
    const tf1d *tf = &scn.vol[0].tf;
    vr_options opt;
    vr_options_default(&opt);
    opt.ert = 1.0f;          /* early termination would stop a front box's rays only */
    opt.threads = 1;
    part_bricks bricks;
    assert_int_equal(part_bricks_init(&bricks, vol.dim, 8), 0);
    assert_int_equal(part_bricks_add_volume(&bricks, &vol), 0);
    const int ps[] = { 2, 3, 5, 8 };
    double worst = 0;
    for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++) {
        int P = ps[pi];
        part_tree t;
        assert_int_equal(part_kd_volume(&bricks, tf, P, &t, &e), 0);
        for (int eye_case = 0; eye_case < 4; eye_case++) {
            vr_view view;
            vr_view_from_scene(&scn, 0, &view);
            vec3 centre = v3((float)(vol.origin[0] + 0.5 * (vol.dim[0] - 1) * vol.spacing[0]),
                             (float)(vol.origin[1] + 0.5 * (vol.dim[1] - 1) * vol.spacing[1]),
                             (float)(vol.origin[2] + 0.5 * (vol.dim[2] - 1) * vol.spacing[2]));
            if (eye_case >= 1) {
                /* inside the volume, looking across it; case 2 exactly on the root's cut
                 * plane (index cut -> world origin + cut * spacing); case 3 a quarter voxel
                 * past it, between the plane and the next sample layer, where only the
                 * half-way plane convention gives the right order */
                vec3 eye = v3_add(centre, v3(0.13f, -0.21f, 0.17f));
                if (eye_case >= 2) {
                    int a = t.nodes[0].axis;
                    double at = t.nodes[0].cut + (eye_case == 3 ? 0.25 : 0.0);
                    v3_set(&eye, a, (float)(vol.origin[a] + at * vol.spacing[a]));
                }
                view.cam.eye = eye;
                view.cam.center = v3_add(eye, v3(-0.6f, 0.3f, -0.7f));
            }
            double eye_idx[3];
            part_world_to_index(vol.origin, vol.spacing, view.cam.eye, eye_idx);
            /* the float eye sits within rounding of the plane, on either side of it or on
             * it: the order is computed from that rounded index, as a run computes it, and
             * must composite correctly whichever side the rounding picked */
            if (eye_case == 2) {
                double off = eye_idx[t.nodes[0].axis] - t.nodes[0].cut;
                assert_true(fabs(off) < 1e-3);
                print_message("P=%d eye on the cut plane: index off the plane by %g\n", P, off);
            }
            int order[MAXP];
            part_order(&t, eye_idx, order);
            image ref;
            assert_int_equal(vr_render(&vol, NULL, NULL, tf, &view, &opt, NULL, &ref, &e), 0);
            image full_ref;
            assert_int_equal(image_init(&full_ref, scn.width, scn.height, IMG_RGBAF), 0);
            if (ref.width > 0) image_blit(&full_ref, &ref);
            for (int r = 0; r < P; r++) {
                const int *bx = t.box[r];
                assert_int_equal(vr_render(&vol, bx, bx + 3, tf, &view, &opt, NULL, &pieces[r], &e), 0);
            }
            for (int si = 0; si < comp_strategy_count(); si++) {
                strat = comp_strategy_at(si);
                body_op = COMP_OVER;
                body_order = order;
                comm_local_world *w;
                assert_int_equal(comm_local_create(P, 10.0, &w), 0);
                int rcs[MAXP];
                memset(out, 0, sizeof out);
                assert_int_equal(comm_local_run(w, body, NULL, rcs), 0);
                comm_local_destroy(w);
                for (int r = 0; r < P; r++) assert_int_equal(rcs[r], 0);
                double d = 0;
                for (size_t i = 0; i < 4 * (size_t)scn.width * scn.height; i++) {
                    double x = fabs((double)out[0].rgbaf[i] - full_ref.rgbaf[i]);
                    if (!(x <= d)) d = x;
                }
                if (d > worst) worst = d;
                if (d > 1e-5)
                    print_message("%s P=%d eye case %d: max diff %g\n", strat->name, P, eye_case, d);
                assert_true(d <= 1e-5);
                for (int r = 0; r < P; r++) image_fini(&out[r]);
            }
            body_order = NULL;
            body_op = COMP_DEPTH;
            for (int r = 0; r < P; r++) image_fini(&pieces[r]);
            image_fini(&ref);
            image_fini(&full_ref);
        }
        part_tree_fini(&t);
    }
    print_message("volume sort-last: largest difference from the whole render %g\n", worst);
    part_bricks_fini(&bricks);
    volume_fini(&vol);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_mesh_scene_bit_identical),
    cmocka_unit_test(test_volume_scene_matches),
};
MURAL_TEST_MAIN("sortlast", tests)
