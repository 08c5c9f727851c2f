/* Frame header encoding (exact bytes per doc/protocol.md) and validation of malformed headers:
 * wrong magic, version, unknown type, flags, oversize payloads for each limit class. */
#include "net/frame.h"

#include <string.h>

#include "tests/test_main.h"

static void test_frame_encode_exact(void **state)
{
    (void)state;
    frame_hdr h;
    frame_make(&h, FRAME_MSG, -1, 0x00010002u, 0x00020001u, 0x1234);
    uint8_t b[FRAME_HDR];
    frame_encode(&h, b);
    static const uint8_t want[FRAME_HDR] = { 'M', 'U', 'R', 'L', FRAME_VERSION, 34, 0, 0,
                                             0xff, 0xff, 0xff, 0xff, 0, 1, 0, 2, 0, 2, 0, 1,
                                             0, 0, 0x12, 0x34 };
    assert_memory_equal(b, want, FRAME_HDR);
    frame_hdr d;
    assert_int_equal(frame_decode(b, &d, NULL), 0);
    assert_int_equal(d.type, FRAME_MSG);
    assert_int_equal(d.tag, -1);
    assert_int_equal(d.src, 0x00010002u);
    assert_int_equal(d.dst, 0x00020001u);
    assert_int_equal(d.len, 0x1234);
}

static void test_frame_malformed(void **state)
{
    (void)state;
    frame_hdr h, d;
    uint8_t b[FRAME_HDR], bad[FRAME_HDR];
    mural_error e = { 0 };
    frame_make(&h, FRAME_SPAWN, 7, 1, 0, 100);
    frame_encode(&h, b);
    memcpy(bad, b, FRAME_HDR); bad[0] = 'X';
    assert_int_equal(frame_decode(bad, &d, &e), MURAL_EPROTO);
    assert_non_null(strstr(e.msg, "magic"));
    memcpy(bad, b, FRAME_HDR); bad[4] = 1;          /* version 1 (unsealed) is refused */
    assert_int_equal(frame_decode(bad, &d, &e), MURAL_EPROTO);
    assert_non_null(strstr(e.msg, "version"));
    memcpy(bad, b, FRAME_HDR); bad[5] = 99;
    assert_int_equal(frame_decode(bad, &d, NULL), MURAL_EFORMAT);
    memcpy(bad, b, FRAME_HDR); bad[5] = 0;
    assert_int_equal(frame_decode(bad, &d, NULL), MURAL_EFORMAT);
    memcpy(bad, b, FRAME_HDR); bad[7] = 4;          /* an unknown flag */
    assert_int_equal(frame_decode(bad, &d, NULL), MURAL_EFORMAT);
    memcpy(bad, b, FRAME_HDR); bad[7] = FRAME_F_HDRONLY;   /* HDRONLY without SEALED */
    assert_int_equal(frame_decode(bad, &d, NULL), MURAL_EFORMAT);
    memcpy(bad, b, FRAME_HDR); bad[7] = FRAME_F_SEALED | FRAME_F_HDRONLY;
    assert_int_equal(frame_decode(bad, &d, NULL), 0);
    assert_int_equal(d.flags, FRAME_F_SEALED | FRAME_F_HDRONLY);
    memset(bad, 0, FRAME_HDR);
    assert_int_equal(frame_decode(bad, &d, NULL), MURAL_EPROTO);
}

static void test_frame_limits(void **state)
{
    (void)state;
    frame_hdr h, d;
    uint8_t b[FRAME_HDR];
    struct { int type; uint32_t max; } c[] = {
        { FRAME_HELLO, 512 }, { FRAME_PAUTH, 512 }, { FRAME_SPAWN, 65536 },
        { FRAME_OUTPUT, 65536 }, { FRAME_MSG, 256u << 20 },
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        assert_int_equal(frame_max_len(c[i].type), c[i].max);
        frame_make(&h, c[i].type, 0, 0, 0, c[i].max);
        frame_encode(&h, b);
        assert_int_equal(frame_decode(b, &d, NULL), 0);
        frame_make(&h, c[i].type, 0, 0, 0, c[i].max + 1);
        frame_encode(&h, b);
        assert_int_equal(frame_decode(b, &d, NULL), MURAL_ERANGE);
    }
    frame_make(&h, FRAME_MSG, 0, 0, 0, 0xffffffffu);
    frame_encode(&h, b);
    assert_int_equal(frame_decode(b, &d, NULL), MURAL_ERANGE);
    assert_string_equal(frame_type_name(FRAME_EXIT), "EXIT");
    assert_string_equal(frame_type_name(200), "?");
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_encode_exact),
        cmocka_unit_test(test_frame_malformed),
        cmocka_unit_test(test_frame_limits),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("frame", tests, NULL, NULL);
}
