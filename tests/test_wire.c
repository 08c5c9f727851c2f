/* Pack/unpack round trips for every type, the exact big-endian bytes of each (worked out by
 * hand from the IEEE-754 and two's complement definitions), and truncated or inconsistent
 * input rejected with the right code. */
#include "net/wire.h"

#include <math.h>
#include <string.h>

#include "core/mem.h"
#include "tests/test_main.h"

static void test_wire_bytes_exact(void **state)
{
    (void)state;
    wire_buf b;
    wire_buf_init(&b);
    wire_put_i32(&b, -2);            /* ff ff ff fe */
    wire_put_u32(&b, 0x01020304u);   /* 01 02 03 04 */
    wire_put_float(&b, 1.0f);        /* 3f 80 00 00 */
    wire_put_double(&b, -2.0);       /* c0 00 00 00 00 00 00 00 */
    wire_put_i64(&b, 1);             /* 00 .. 01 */
    wire_put_str(&b, "hi");          /* 00 00 00 02 'h' 'i' */
    assert_int_equal(b.err, 0);
    static const uint8_t want[] = { 0xff, 0xff, 0xff, 0xfe, 1, 2, 3, 4, 0x3f, 0x80, 0, 0,
                                    0xc0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1,
                                    0, 0, 0, 2, 'h', 'i' };
    assert_int_equal(b.len, sizeof want);
    assert_memory_equal(b.data, want, sizeof want);
    wire_buf_fini(&b);
}

static void test_wire_round_trip(void **state)
{
    (void)state;
    wire_buf b;
    wire_buf_init(&b);
    uint8_t blob[1000];
    for (int i = 0; i < 1000; i++) blob[i] = (uint8_t)(i * 7);
    wire_put_i32(&b, INT32_MIN);
    wire_put_i32(&b, INT32_MAX);
    wire_put_u32(&b, UINT32_MAX);
    wire_put_i64(&b, INT64_MIN);
    wire_put_i64(&b, -1234567890123LL);
    wire_put_float(&b, -3.25e-7f);
    wire_put_double(&b, 3.14159265358979323846);
    wire_put_double(&b, INFINITY);
    wire_put_u8(&b, 200);
    wire_put_u16(&b, 65000);
    wire_put_bytes(&b, blob, sizeof blob);
    wire_put_str(&b, "");
    wire_put_str(&b, "mural");
    assert_int_equal(b.err, 0);

    wire_reader r;
    wire_reader_init(&r, b.data, b.len);
    int32_t i32; uint32_t u32; int64_t i64; float f; double d; uint8_t u8; uint16_t u16;
    uint8_t back[1000]; size_t n; char s[16];
    assert_int_equal(wire_get_i32(&r, &i32, NULL), 0); assert_int_equal(i32, INT32_MIN);
    assert_int_equal(wire_get_i32(&r, &i32, NULL), 0); assert_int_equal(i32, INT32_MAX);
    assert_int_equal(wire_get_u32(&r, &u32, NULL), 0); assert_true(u32 == UINT32_MAX);
    assert_int_equal(wire_get_i64(&r, &i64, NULL), 0); assert_true(i64 == INT64_MIN);
    assert_int_equal(wire_get_i64(&r, &i64, NULL), 0); assert_true(i64 == -1234567890123LL);
    assert_int_equal(wire_get_float(&r, &f, NULL), 0); assert_true(f == -3.25e-7f);
    assert_int_equal(wire_get_double(&r, &d, NULL), 0); assert_true(d == 3.14159265358979323846);
    assert_int_equal(wire_get_double(&r, &d, NULL), 0); assert_true(isinf(d) && d > 0);
    assert_int_equal(wire_get_u8(&r, &u8, NULL), 0); assert_int_equal(u8, 200);
    assert_int_equal(wire_get_u16(&r, &u16, NULL), 0); assert_int_equal(u16, 65000);
    assert_int_equal(wire_get_bytes(&r, back, sizeof back, &n, NULL), 0);
    assert_int_equal(n, 1000);
    assert_memory_equal(back, blob, 1000);
    assert_int_equal(wire_get_str(&r, s, sizeof s, NULL), 0); assert_string_equal(s, "");
    assert_int_equal(wire_get_str(&r, s, sizeof s, NULL), 0); assert_string_equal(s, "mural");
    assert_int_equal(wire_remaining(&r), 0);
    mural_error e = { 0 };
    assert_int_equal(wire_get_u8(&r, &u8, &e), MURAL_ETRUNC);
    assert_non_null(strstr(e.msg, "byte"));
    wire_buf_fini(&b);
}

static void test_wire_truncated_and_bad(void **state)
{
    (void)state;
    static const uint8_t three[] = { 1, 2, 3 };
    wire_reader r;
    int32_t v;
    wire_reader_init(&r, three, 3);
    assert_int_equal(wire_get_i32(&r, &v, NULL), MURAL_ETRUNC);
    assert_int_equal(r.pos, 0);                       /* nothing consumed */
    /* Length field larger than what follows. */
    static const uint8_t lie[] = { 0, 0, 0, 9, 'a', 'b' };
    const void *p; size_t n; char s[32];
    wire_reader_init(&r, lie, sizeof lie);
    assert_int_equal(wire_get_bytes_ref(&r, &p, &n, NULL), MURAL_ETRUNC);
    assert_int_equal(r.pos, 0);
    /* Huge length (4 GiB - 1) must not wrap. */
    static const uint8_t huge[] = { 0xff, 0xff, 0xff, 0xff, 'x' };
    wire_reader_init(&r, huge, sizeof huge);
    assert_int_equal(wire_get_str(&r, s, sizeof s, NULL), MURAL_ETRUNC);
    /* String too long for the destination, and one with an embedded NUL. */
    static const uint8_t longs[] = { 0, 0, 0, 4, 'a', 'b', 'c', 'd' };
    wire_reader_init(&r, longs, sizeof longs);
    assert_int_equal(wire_get_str(&r, s, 4, NULL), MURAL_EFORMAT);
    assert_int_equal(wire_get_str(&r, s, 5, NULL), 0);
    static const uint8_t nul[] = { 0, 0, 0, 3, 'a', 0, 'c' };
    wire_reader_init(&r, nul, sizeof nul);
    assert_int_equal(wire_get_str(&r, s, sizeof s, NULL), MURAL_EFORMAT);
    uint8_t small[2];
    wire_reader_init(&r, longs, sizeof longs);
    assert_int_equal(wire_get_bytes(&r, small, 2, &n, NULL), MURAL_EFORMAT);
}

static void test_wire_oom_sticky(void **state)
{
    (void)state;
    wire_buf b;
    wire_buf_init(&b);
    mem_fail_after(0);
    assert_int_equal(wire_put_i32(&b, 1), MURAL_ENOMEM);
    mem_fail_after(-1);
    assert_int_equal(wire_put_i32(&b, 1), MURAL_ENOMEM);   /* sticky */
    wire_buf_reset(&b);
    assert_int_equal(wire_put_i32(&b, 1), 0);
    assert_int_equal(wire_buf_reserve(&b, WIRE_MAX_BUF), MURAL_ERANGE);
    wire_buf_fini(&b);
    wire_buf_fini(&b);   /* finalising twice is harmless */
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wire_bytes_exact),
        cmocka_unit_test(test_wire_round_trip),
        cmocka_unit_test(test_wire_truncated_and_bad),
        cmocka_unit_test(test_wire_oom_sticky),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("wire", tests, NULL, NULL);
}
