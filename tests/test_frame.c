/* Frame header encoding (exact bytes per doc/protocol.md) and validation of malformed headers:
 * wrong magic, version, unknown type, flags, oversize payloads for each limit class; a frame
 * arriving one byte at a time through net/link.h, and one cut short. */
#include "net/frame.h"
#include "net/link.h"

#include <pthread.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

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

/* ---- the link layer, one byte at a time (issue 14 item 2) ---- */

typedef struct dribble { int fd; const uint8_t *p; size_t n; int close_after; } dribble;

static void *dribble_main(void *arg)
{
    dribble *d = arg;
    struct timespec ts = { 0, 300000 };            /* 0.3 ms between bytes */
    for (size_t i = 0; i < d->n; i++) {
        if (write(d->fd, d->p + i, 1) != 1) break;
        nanosleep(&ts, NULL);
    }
    if (d->close_after) close(d->fd);
    return NULL;
}

static void test_link_one_byte_at_a_time(void **state)
{
    (void)state;
    uint8_t pay[150], frame[FRAME_HDR + 150], got[256];
    for (int i = 0; i < 150; i++) pay[i] = (uint8_t)(i * 37 + 5);
    frame_hdr h, r;
    frame_make(&h, FRAME_MSG, 77, 0x10002, 0x30004, sizeof pay);
    frame_encode(&h, frame);
    memcpy(frame + FRAME_HDR, pay, sizeof pay);
    /* whole frame, byte by byte: exactly the frame */
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
    dribble d = { sv[0], frame, sizeof frame, 0 };
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, dribble_main, &d), 0);
    mural_error e = { 0 };
    assert_int_equal(link_recv(sv[1], &r, got, sizeof got, 20, &e), 0);
    pthread_join(t, NULL);
    assert_int_equal(r.type, FRAME_MSG);
    assert_int_equal(r.tag, 77);
    assert_int_equal(r.src, 0x10002);
    assert_int_equal(r.dst, 0x30004);
    assert_int_equal(r.len, sizeof pay);
    assert_memory_equal(got, pay, sizeof pay);
    close(sv[0]);
    close(sv[1]);
    /* cut inside the header and inside the payload: an error, never a partial frame */
    const size_t cuts[] = { 1, FRAME_HDR - 1, FRAME_HDR + 1, FRAME_HDR + 149 };
    for (int c = 0; c < 4; c++) {
        assert_int_equal(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
        dribble dc = { sv[0], frame, cuts[c], 1 };
        assert_int_equal(pthread_create(&t, NULL, dribble_main, &dc), 0);
        memset(&r, 0, sizeof r);
        int rc = link_recv(sv[1], &r, got, sizeof got, 20, &e);
        pthread_join(t, NULL);
        if (rc != MURAL_ECLOSED)
            fail_msg("cut at %zu: link_recv gave %d (%s), want MURAL_ECLOSED", cuts[c], rc,
                     e.msg);
        close(sv[1]);
    }
    /* a peer that stops sending mid-frame: the timeout, not a hang */
    assert_int_equal(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
    assert_int_equal(write(sv[0], frame, FRAME_HDR + 10), FRAME_HDR + 10);
    assert_int_equal(link_recv(sv[1], &r, got, sizeof got, 0.2, &e), MURAL_ETIMEDOUT);
    close(sv[0]);
    close(sv[1]);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_link_one_byte_at_a_time),
        cmocka_unit_test(test_frame_encode_exact),
        cmocka_unit_test(test_frame_malformed),
        cmocka_unit_test(test_frame_limits),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("frame", tests, NULL, NULL);
}
