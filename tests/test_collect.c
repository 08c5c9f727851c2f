/* Tests for the collector's frame assembler (render/run/assemble.h). */
#include "render/run/assemble.h"
#include "core/image.h"
#include "core/mem.h"

#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"

/* A 3x2 grid of uneven tiles over a 10x7 frame. */
static int grid(img_rect *r)
{
    int xs[4] = { 0, 4, 7, 10 }, ys[3] = { 0, 3, 7 }, n = 0;
    for (int j = 0; j < 2; j++)
        for (int i = 0; i < 3; i++) {
            img_rect t = { xs[i], ys[j], xs[i + 1] - xs[i], ys[j + 1] - ys[j] };
            r[n++] = t;
        }
    return n;
}

/* Piece i of frame f filled with a value that depends on the pixel's frame position. */
static void make_piece(image *im, img_rect r, int f)
{
    assert_int_equal(image_init(im, r.w, r.h, IMG_RGBA8 | IMG_DEPTH), 0);
    im->x = r.x; im->y = r.y;
    for (int y = 0; y < r.h; y++)
        for (int x = 0; x < r.w; x++) {
            size_t i = (size_t)y * (size_t)r.w + (size_t)x;
            im->rgba8[4 * i] = (uint8_t)(r.x + x);
            im->rgba8[4 * i + 1] = (uint8_t)(r.y + y);
            im->rgba8[4 * i + 2] = (uint8_t)f;
            im->rgba8[4 * i + 3] = 255;
            im->depth[i] = 0.25f;
        }
}

static void test_assemble_out_of_order(void **state)
{
    (void)state;
    collector *c;
    img_rect r[6];
    int n = grid(r);
    assert_int_equal(collect_create(10, 7, IMG_RGBA8 | IMG_DEPTH, 2, &c), 0);
    assert_int_equal(collect_begin(c, 5, r, n, NULL), 0);
    assert_int_equal(collect_begin(c, 6, r, n, NULL), 0);
    mural_error e = { 0 };
    assert_int_equal(collect_begin(c, 7, r, n, &e), MURAL_ELIMIT);
    int order[6] = { 4, 0, 5, 2, 1, 3 };
    for (int k = 0; k < 6; k++) {
        for (int f = 5; f <= 6; f++) {
            image p;
            make_piece(&p, r[order[k]], f);
            assert_int_equal(collect_add(c, f, order[k], &p, NULL), 0);
            image_fini(&p);
        }
        assert_int_equal(collect_complete(c, 5), k == 5);
        image tmp;
        if (k < 5) assert_int_equal(collect_take(c, 5, &tmp), MURAL_EAGAIN);
    }
    int missing[6];
    assert_int_equal(collect_missing(c, 6, missing, 6), 0);
    for (int f = 6; f >= 5; f--) {
        image out;
        assert_int_equal(collect_take(c, f, &out), 0);
        for (int y = 0; y < 7; y++)
            for (int x = 0; x < 10; x++) {
                const uint8_t *p = out.rgba8 + 4 * (y * 10 + x);
                assert_int_equal(p[0], x);
                assert_int_equal(p[1], y);
                assert_int_equal(p[2], f);
                assert_true(out.depth[y * 10 + x] == 0.25f);
            }
        image_fini(&out);
    }
    assert_int_equal(collect_complete(c, 5), MURAL_ENOENT);
    assert_int_equal(collect_get_stats(c).frames, 2);
    collect_destroy(c);
}

static void test_bad_pieces_rejected(void **state)
{
    (void)state;
    collector *c;
    img_rect r[6];
    int n = grid(r);
    mural_error e = { 0 };
    assert_int_equal(collect_create(10, 7, IMG_RGBA8 | IMG_DEPTH, 1, &c), 0);
    assert_int_equal(collect_begin(c, 0, r, n, NULL), 0);
    image p;
    make_piece(&p, r[1], 0);
    assert_int_equal(collect_add(c, 1, 1, &p, &e), MURAL_ENOENT);       /* unknown frame */
    assert_int_equal(collect_add(c, 0, 6, &p, &e), MURAL_EINVAL);       /* no such piece */
    assert_int_equal(collect_add(c, 0, 2, &p, &e), MURAL_EINVAL);       /* wrong rectangle */
    assert_non_null(strstr(e.msg, "expected"));
    p.x += 1;
    assert_int_equal(collect_add(c, 0, 1, &p, &e), MURAL_EINVAL);       /* shifted */
    p.x -= 1;
    image q;
    assert_int_equal(image_init(&q, r[1].w, r[1].h, IMG_RGBA8), 0);    /* missing depth */
    q.x = r[1].x; q.y = r[1].y;
    assert_int_equal(collect_add(c, 0, 1, &q, &e), MURAL_EINVAL);
    image_fini(&q);
    int missing[6];
    assert_int_equal(collect_missing(c, 0, missing, 6), 6);             /* nothing stored */
    assert_int_equal(collect_add(c, 0, 1, &p, NULL), 0);
    assert_int_equal(collect_add(c, 0, 1, &p, NULL), 1);                /* duplicate ignored */
    assert_int_equal(collect_missing(c, 0, missing, 6), 5);
    assert_int_equal(missing[0], 0);
    assert_int_equal(missing[1], 2);
    collect_stats st = collect_get_stats(c);
    assert_int_equal(st.duplicates, 1);
    assert_int_equal(st.rejected, 5);
    image_fini(&p);
    assert_int_equal(collect_drop(c, 0), 0);
    assert_int_equal(collect_drop(c, 0), MURAL_ENOENT);
    collect_destroy(c);
}

static void test_tiling_checked(void **state)
{
    (void)state;
    mural_error e = { 0 };
    img_rect gap[2] = { { 0, 0, 5, 4 }, { 6, 0, 4, 4 } };
    assert_int_equal(collect_check_tiling(10, 4, gap, 2, &e), MURAL_EINVAL);
    img_rect over[2] = { { 0, 0, 6, 4 }, { 5, 0, 5, 4 } };
    assert_int_equal(collect_check_tiling(10, 4, over, 2, &e), MURAL_EINVAL);
    assert_non_null(strstr(e.msg, "overlaps"));
    img_rect out[1] = { { 0, 0, 11, 4 } };
    assert_int_equal(collect_check_tiling(10, 4, out, 1, &e), MURAL_EINVAL);
    img_rect neg[2] = { { -1, 0, 1, 4 }, { 0, 0, 10, 4 } };
    assert_int_equal(collect_check_tiling(10, 4, neg, 2, &e), MURAL_EINVAL);
    img_rect ok[2] = { { 0, 0, 10, 1 }, { 0, 1, 10, 3 } };
    assert_int_equal(collect_check_tiling(10, 4, ok, 2, &e), 0);
    collector *c;
    assert_int_equal(collect_create(0, 4, IMG_RGBA8, 1, &c), MURAL_ERANGE);
    assert_int_equal(collect_create(10, 4, IMG_RGBA8, 0, &c), MURAL_EINVAL);
    assert_int_equal(collect_create(10, 4, IMG_RGBA8, 1, &c), 0);
    mem_fail_after(0);
    assert_int_equal(collect_begin(c, 0, ok, 2, &e), MURAL_ENOMEM);
    mem_fail_after(-1);
    assert_int_equal(collect_begin(c, 0, ok, 2, &e), 0);
    collect_destroy(c);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_assemble_out_of_order),
        cmocka_unit_test(test_bad_pieces_rejected),
        cmocka_unit_test(test_tiling_checked),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("collect", tests, NULL, NULL);
}
