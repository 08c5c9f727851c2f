/* Sort-last of a real scene inside one process: the built-in "mesh" scene's meshes are cut
 * by the kd tree (render/partition/), each rank rasterises only its triangles
 * (render/raster/), crops the result to its screen bounding rectangle, and every
 * compositing strategy over the in-process communicator must give a frame bit-identical
 * to the rasteriser drawing the whole scene, for P = 2, 3, 5 and 8.  This is the
 * network-free half of issue 6's mesh test. */
#include "core/camera.h"
#include "core/err.h"
#include "core/image.h"
#include "core/mem.h"
#include "core/mesh.h"
#include "core/scene.h"
#include "net/comm.h"
#include "net/comm_local.h"
#include "render/compose/compose.h"
#include "render/load.h"
#include "render/partition/partition.h"
#include "render/renderer.h"
#include "render/scenes.h"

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
    renderer_input in = { &scn, ms, NULL, NULL };
    void *st;
    mural_error e = { 0 };
    int rc = r->prepare(&in, &st, &e);
    if (rc) return rc;
    camera cam = scene_camera(&scn, 0);
    rc = r->render(st, &cam, scn.width, scn.height, tile, img, &e);
    r->destroy(st);
    return rc;
}

static int body(comm *c, void *arg)
{
    (void)arg;
    int r = comm_rank(c);
    comp_params p = { COMP_DEPTH, scn.width, scn.height, 0, NULL, 0, 0, 0, COMP_WIRE_RLE };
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

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_mesh_scene_bit_identical),
};
MURAL_TEST_MAIN("sortlast", tests)
