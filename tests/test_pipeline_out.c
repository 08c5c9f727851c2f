/* Tests for the output side of the parallel pipeline (issue 13): the launcher's writer pool
 * (tools/lib/framewriter.h), its trace file (tools/lib/trace.h), the timing tails of run
 * messages and the master's clock offsets (render/run/proto.h, render/run/trace.h), and the
 * fast path of image_flatten (core/image.h) against the per-pixel formula. */
#include "tools/lib/framewriter.h"
#include "tools/lib/trace.h"
#include "tools/lib/imgfile.h"
#include "render/run/proto.h"
#include "render/run/trace.h"
#include "core/image.h"
#include "core/mem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tests/test_main.h"

static void fill_image(image *im, int w, int h, unsigned seed)
{
    assert_int_equal(image_init(im, w, h, IMG_RGBA8), 0);
    for (int i = 0; i < w * h * 4; i++) {
        seed = seed * 1103515245u + 12345u;
        im->rgba8[i] = (uint8_t)(seed >> 16);
    }
}

typedef struct seen { int n, frames[64]; } seen;

static void on_done(void *ud, int frame, double t0, double t1, int thread)
{
    seen *s = ud;
    assert_true(t1 >= t0);
    assert_true(thread >= 0 && thread < 3);
    if (s->n < 64) s->frames[s->n++] = frame;    /* the pool's own threads: few, serialised below */
}

static void test_writer_writes_every_frame(void **state)
{
    (void)state;
    char dir[] = "/tmp/mural-fw-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char pat[128];
    snprintf(pat, sizeof pat, "%s/sub/%%03d.png", dir);
    frame_writer *w;
    mural_error e = { 0, "" };
    seen s = { 0, { 0 } };
    /* one thread, so on_done needs no lock; a queue of 1 makes fw_put wait */
    assert_int_equal(fw_open(pat, 1, 1, 1, on_done, &s, &w, &e), 0);
    image keep[6];
    for (int f = 0; f < 6; f++) {
        image im;
        fill_image(&im, 17 + f, 9, (unsigned)f);
        fill_image(&keep[f], 17 + f, 9, (unsigned)f);
        assert_int_equal(fw_put(w, f, &im, &e), 0);
        assert_null(im.rgba8);                    /* taken over */
    }
    assert_int_equal(fw_close(w, &e), 0);
    assert_int_equal(s.n, 6);
    for (int f = 0; f < 6; f++) {
        char path[160];
        snprintf(path, sizeof path, "%s/sub/%03d.png", dir, f);
        image back;
        assert_int_equal(imgfile_read(path, &back, &e), 0);
        assert_int_equal(back.width, 17 + f);
        assert_memory_equal(back.rgba8, keep[f].rgba8, (size_t)(17 + f) * 9 * 4);
        image_fini(&back);
        image_fini(&keep[f]);
        unlink(path);
    }
    snprintf(pat, sizeof pat, "%s/sub", dir);
    rmdir(pat);
    rmdir(dir);
}

static void test_writer_reports_errors(void **state)
{
    (void)state;
    frame_writer *w;
    mural_error e = { 0, "" };
    assert_int_equal(fw_open("/proc/no-such-dir/%d.ppm", -1, 2, 2, NULL, NULL, &w, &e), 0);
    image im;
    fill_image(&im, 4, 4, 1);
    int rc = fw_put(w, 0, &im, &e);
    image_fini(&im);                              /* no-op when taken */
    fill_image(&im, 4, 4, 2);
    if (rc == 0) rc = fw_put(w, 1, &im, &e);
    image_fini(&im);
    int rc2 = fw_close(w, &e);
    assert_true(rc2 == MURAL_EIO);
    assert_true(e.msg[0] != '\0');
    /* bad parameters */
    assert_int_equal(fw_open("x%d.png", 1, 0, 1, NULL, NULL, &w, &e), MURAL_EINVAL);
    assert_int_equal(fw_open("x.png", 1, 1, 1, NULL, NULL, &w, &e), MURAL_EINVAL);
    assert_int_equal(fw_open("x%d.png", 10, 1, 1, NULL, NULL, &w, &e), MURAL_EINVAL);
}

static void test_trace_file(void **state)
{
    (void)state;
    char path[] = "/tmp/mural-trace-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    mural_error e = { 0, "" };
    mural_trace *t = mural_trace_open(path, 100.0, &e);
    assert_non_null(t);
    mural_trace_add(t, 3, 7, "render", 100.5, 100.75);
    mural_trace_add(t, 0, 7, "decode", 101.0, 101.001);
    mural_trace_add(t, 1000, 7, "write", 101.0, 100.0);   /* t1 < t0: dropped */
    mural_trace_add(NULL, 1, 1, "x", 1, 2);               /* NULL: nothing */
    assert_int_equal(mural_trace_close(t, &e), 0);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char buf[4096];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = '\0';
    fclose(f);
    unlink(path);
    assert_non_null(strstr(buf, "\"traceEvents\""));
    assert_non_null(strstr(buf, "\"name\": \"node 3\""));
    assert_non_null(strstr(buf, "\"name\": \"master (launcher)\""));
    assert_non_null(strstr(buf, "\"ts\": 500000.0, \"dur\": 250000.0"));
    assert_null(strstr(buf, "\"write\""));
    assert_null(mural_trace_open("/proc/no-such-dir/t.json", 0, &e));
}

static void test_times_tail(void **state)
{
    (void)state;
    wire_buf b;
    wire_buf_init(&b);
    double t[3] = { 1.5, 2.25, 3.0 }, got[4];
    proto_begin(&b, M_TDONE);
    wire_put_i32(&b, 9);
    assert_int_equal(proto_put_times(&b, t, 3), 0);
    wire_reader r;
    int type;
    int32_t v;
    assert_int_equal(proto_open(b.data, b.len, &r, &type), 0);
    assert_int_equal(wire_get_i32(&r, &v, NULL), 0);
    assert_int_equal(proto_get_times(&r, got, 4), 3);
    assert_true(got[0] == 1.5 && got[1] == 2.25 && got[2] == 3.0 && got[3] == 0.0);
    /* no tail (an older sender), a truncated one, a bad value: 0 and zeros */
    assert_int_equal(proto_get_times(&r, got, 4), 0);
    assert_true(got[0] == 0.0);
    wire_reader cut;
    wire_reader_init(&cut, b.data, b.len - 4);
    wire_get_u8(&cut, (uint8_t *)&type, NULL);
    wire_get_i32(&cut, &v, NULL);
    assert_int_equal(proto_get_times(&cut, got, 4), 0);
    double bad[1] = { -1.0 };
    proto_begin(&b, M_GOT);
    proto_put_times(&b, bad, 1);
    assert_int_equal(proto_open(b.data, b.len, &r, &type), 0);
    assert_int_equal(proto_get_times(&r, got, 1), 0);
    assert_int_equal(proto_put_times(&b, t, PROTO_TIMES_MAX + 1), MURAL_EINVAL);
    wire_buf_fini(&b);
}

static void test_clock_offsets(void **state)
{
    (void)state;
    run_trace t;
    assert_int_equal(rtrace_init(&t, 4, 1), 0);
    /* rank 2's clock runs 10 s behind the master's; delays 0.003, 0.001, 0.002 */
    rtrace_clock(&t, 2, 5.0, 15.003);
    rtrace_clock(&t, 2, 6.0, 16.001);
    rtrace_clock(&t, 2, 7.0, 17.002);
    assert_true(fabs(rtrace_to_master(&t, 2, 8.0) - 18.001) < 1e-9);
    assert_true(rtrace_to_master(&t, 3, 8.0) == 8.0);        /* unknown: unchanged */
    rtrace_add(&t, 2, 1, "render", 8.0, 8.5);
    rtrace_add(&t, 2, 1, "wait", 0.0, 1.0);                  /* not measured: skipped */
    assert_int_equal((int)t.n, 1);
    rtrace_fini(&t);
}

/* The formula image_flatten applies to every pixel (its slow path), written out here. */
static uint8_t ref_u8(float v)
{
    if (!(v > 0.0f)) return 0;
    if (v >= 1.0f) return 255;
    return (uint8_t)lrintf(v * 255.0f);
}

static void test_flatten_fast_path(void **state)
{
    (void)state;
    const float bgs[3][4] = { { 0, 0, 0, 1 }, { 0.1f, 0.1f, 0.15f, 1 }, { 0.3f, 0.7f, 0.2f, 0.5f } };
    for (int bi = 0; bi < 3; bi++) {
        const float *bg = bgs[bi];
        image im;
        fill_image(&im, 256, 8, 77u + (unsigned)bi);
        /* every value in every channel, opaque (alpha 255) and empty (0,0,0,0) pixels */
        for (int x = 0; x < 256; x++) {
            uint8_t *p = im.rgba8 + 4 * x;
            p[0] = (uint8_t)x; p[1] = (uint8_t)(255 - x); p[2] = (uint8_t)(x * 7); p[3] = 255;
            memset(im.rgba8 + 4 * (256 + x), 0, 4);
        }
        image ref;
        assert_int_equal(image_init(&ref, 256, 8, IMG_RGBA8), 0);
        memcpy(ref.rgba8, im.rgba8, 256 * 8 * 4);
        for (int i = 0; i < 256 * 8; i++) {
            uint8_t *p = ref.rgba8 + 4 * i;
            float a = p[3] / 255.0f, t = 1.0f - a, oa = a + bg[3] * t;
            for (int k = 0; k < 3; k++) {
                float pre = (p[k] / 255.0f) * a + bg[k] * bg[3] * t;
                p[k] = ref_u8(oa > 0.0f ? pre / oa : 0.0f);
            }
            p[3] = ref_u8(oa);
        }
        image_flatten(&im, bg);
        assert_memory_equal(im.rgba8, ref.rgba8, 256 * 8 * 4);
        image_fini(&im);
        image_fini(&ref);
    }
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_writer_writes_every_frame),
        cmocka_unit_test(test_writer_reports_errors),
        cmocka_unit_test(test_trace_file),
        cmocka_unit_test(test_times_tail),
        cmocka_unit_test(test_clock_offsets),
        cmocka_unit_test(test_flatten_fast_path),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("pipeline_out", tests, NULL, NULL);
}
