/* The secret file rules, the launcher/daemon handshake over a socket pair (server in a forked
 * child), the peer MAC's dependence on every input, and the daemon's program-name filter. */
#include "net/auth.h"
#include "net/seal.h"
#include "net/daemon.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/test_main.h"

static void write_file(const char *path, const char *text, mode_t mode)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    chmod(path, mode);
}

static void test_auth_secret_file(void **state)
{
    (void)state;
    char path[] = "/tmp/mural-test-secret-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    uint8_t buf[AUTH_SECRET_MAX];
    size_t n = 0;
    mural_error e = { 0 };
    write_file(path, "0123456789abcdef0123\n", 0600);
    assert_int_equal(auth_load_secret(path, buf, sizeof buf, &n, &e), 0);
    assert_int_equal(n, 20);                       /* newline dropped */
    assert_memory_equal(buf, "0123456789abcdef0123", 20);
    write_file(path, "0123456789abcdef0123\n", 0640);
    assert_int_equal(auth_load_secret(path, buf, sizeof buf, &n, &e), MURAL_EAUTH);
    assert_non_null(strstr(e.msg, "group or others"));
    write_file(path, "0123456789abcdef0123\n", 0604);
    assert_int_equal(auth_load_secret(path, buf, sizeof buf, &n, &e), MURAL_EAUTH);
    write_file(path, "short\n", 0600);
    assert_int_equal(auth_load_secret(path, buf, sizeof buf, &n, &e), MURAL_EFORMAT);
    write_file(path, "0123456789abcdef0123456789", 0600);
    assert_int_equal(auth_load_secret(path, buf, 20, &n, &e), MURAL_EFORMAT);
    unlink(path);
    assert_int_equal(auth_load_secret(path, buf, sizeof buf, &n, &e), MURAL_EIO);
    assert_int_equal(auth_load_secret("/tmp", buf, sizeof buf, &n, &e), MURAL_EAUTH);
}

/* Runs the handshake with the given keys; returns client rc, *srv gets the server's rc;
 * keys[0] and keys[1] get the client's and the server's control key. */
static uint8_t keys[2][SEAL_KEY];
static int handshake(const char *ck, const char *sk, int *srv, char *name, size_t cap)
{
    int kp[2];
    assert_int_equal(pipe(kp), 0);
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        close(sv[0]);
        close(kp[0]);
        uint8_t k[SEAL_KEY] = { 0 };
        int rc = auth_server(sv[1], (const uint8_t *)sk, strlen(sk), "node7", 5, NULL, 0, k, NULL);
        ssize_t w = write(kp[1], k, sizeof k);
        _exit(rc == 0 && w == (ssize_t)sizeof k ? 0 : rc ? -rc : 99);
    }
    close(sv[1]);
    close(kp[1]);
    mural_error e = { 0 };
    memset(keys, 0, sizeof keys);
    int rc = auth_client(sv[0], (const uint8_t *)ck, strlen(ck), "tester", 5, name, cap, keys[0], &e);
    close(sv[0]);
    assert_true(read(kp[0], keys[1], SEAL_KEY) >= 0);
    close(kp[0]);
    int st;
    waitpid(pid, &st, 0);
    *srv = WIFEXITED(st) ? -WEXITSTATUS(st) : -999;
    return rc;
}

static void test_auth_handshake(void **state)
{
    (void)state;
    int srv;
    char name[64] = "";
    assert_int_equal(handshake("cluster-secret-123", "cluster-secret-123", &srv, name, sizeof name), 0);
    assert_int_equal(srv, 0);
    assert_string_equal(name, "node7");
    /* Both ends derived the same control key, and a second handshake (fresh nonces) another. */
    uint8_t first[SEAL_KEY], zero[SEAL_KEY] = { 0 };
    assert_memory_equal(keys[0], keys[1], SEAL_KEY);
    assert_memory_not_equal(keys[0], zero, SEAL_KEY);
    memcpy(first, keys[0], SEAL_KEY);
    assert_int_equal(handshake("cluster-secret-123", "cluster-secret-123", &srv, NULL, 0), 0);
    assert_memory_equal(keys[0], keys[1], SEAL_KEY);
    assert_memory_not_equal(keys[0], first, SEAL_KEY);
    /* The client detects the daemon's wrong key first and gives up; the daemon sees EOF. */
    assert_int_equal(handshake("cluster-secret-123", "cluster-secret-124", &srv, NULL, 0), MURAL_EAUTH);
    assert_true(srv != 0);
}

static void test_auth_peer_proof(void **state)
{
    (void)state;
    const uint8_t *k = (const uint8_t *)"k";
    uint8_t n1[AUTH_PEER_NONCE] = { 1 }, n2[AUTH_PEER_NONCE] = { 2 }, a[32], b[32];
    auth_peer_proof(k, 1, 0, n1, n2, 0x10001, 1, "10.0.0.1", 4000, a);
    auth_peer_proof(k, 1, 0, n1, n2, 0x10001, 1, "10.0.0.1", 4000, b);
    assert_memory_equal(a, b, 32);
    /* Every input counts: the role (so a PAUTH cannot be reflected as PACK), each nonce,
     * each tid and its side, the address, the key. */
    auth_peer_proof(k, 1, 1, n1, n2, 0x10001, 1, "10.0.0.1", 4000, b);
    assert_memory_not_equal(a, b, 32);
    auth_peer_proof(k, 1, 0, n2, n2, 0x10001, 1, "10.0.0.1", 4000, b);
    assert_memory_not_equal(a, b, 32);
    auth_peer_proof(k, 1, 0, n1, n1, 0x10001, 1, "10.0.0.1", 4000, b);
    assert_memory_not_equal(a, b, 32);
    auth_peer_proof(k, 1, 0, n1, n2, 0x10002, 1, "10.0.0.1", 4000, b);
    assert_memory_not_equal(a, b, 32);
    auth_peer_proof(k, 1, 0, n1, n2, 1, 0x10001, "10.0.0.1", 4000, b);
    assert_memory_not_equal(a, b, 32);
    auth_peer_proof(k, 1, 0, n1, n2, 0x10001, 1, "10.0.0.2", 4000, b);
    assert_memory_not_equal(a, b, 32);
    auth_peer_proof(k, 1, 0, n1, n2, 0x10001, 1, "10.0.0.1", 4001, b);
    assert_memory_not_equal(a, b, 32);
    auth_peer_proof((const uint8_t *)"j", 1, 0, n1, n2, 0x10001, 1, "10.0.0.1", 4000, b);
    assert_memory_not_equal(a, b, 32);
    /* Connection keys: the same for both ends' inputs, different per tids or nonces. */
    auth_peer_key(k, 1, n1, n2, 0x10001, 0x20001, a);
    auth_peer_key(k, 1, n1, n2, 0x10001, 0x20001, b);
    assert_memory_equal(a, b, 32);
    auth_peer_key(k, 1, n1, n2, 0x20001, 0x10001, b);
    assert_memory_not_equal(a, b, 32);
    auth_peer_key(k, 1, n2, n1, 0x10001, 0x20001, b);
    assert_memory_not_equal(a, b, 32);
    /* Session keys: the peer key is common to the session, the own key per task; neither is
     * the root, and another session nonce gives other keys. */
    uint8_t nonce[AUTH_SESSION_NONCE] = { 9 }, root[32], root2[32], peer[32], own1[32], own2[32];
    auth_session_root((const uint8_t *)"secret-secret-secret", 20, nonce, root);
    auth_task_keys(root, 0x10001, peer, own1);
    auth_task_keys(root, 0x10002, a, own2);
    assert_memory_equal(peer, a, 32);
    assert_memory_not_equal(own1, own2, 32);
    assert_memory_not_equal(peer, own1, 32);
    assert_memory_not_equal(peer, root, 32);
    nonce[0] = 10;
    auth_session_root((const uint8_t *)"secret-secret-secret", 20, nonce, root2);
    assert_memory_not_equal(root, root2, 32);
}

/* Sealed frames: both ends agree; a changed byte, a replay, a reordering, a reflection or a
 * stripped seal fails; a big MSG is covered over its header only. */
static void test_seal(void **state)
{
    (void)state;
    uint8_t ck[SEAL_KEY] = { 5 }, h1[FRAME_HDR], h2[FRAME_HDR], m1[SEAL_MAC], m2[SEAL_MAC];
    seal a, b;
    seal_start(&a, ck, 1);
    seal_start(&b, ck, 0);
    frame_hdr h;
    frame_make(&h, FRAME_KILL, 0, 1, 0, 8);
    h.flags = seal_flags(FRAME_KILL, 8);
    assert_int_equal(h.flags, FRAME_F_SEALED);
    assert_true(seal_flags_ok(&h));
    frame_encode(&h, h1);
    uint8_t pay[8] = { 0, 1, 0, 1, 0, 0, 0, 9 };
    seal_mac(&a.tx, h1, pay, 4, pay + 4, 4, m1);          /* two pieces == one of both */
    seal_mac(&a.tx, h1, pay, 8, NULL, 0, m2);             /* the next one differs: sequence */
    assert_memory_not_equal(m1, m2, SEAL_MAC);
    seal c = b;
    assert_true(seal_check(&b.rx, h1, pay, 8, m1));
    assert_true(seal_check(&b.rx, h1, pay, 8, m2));
    assert_false(seal_check(&b.rx, h1, pay, 8, m2));      /* replayed */
    seal d = c;
    assert_false(seal_check(&d.rx, h1, pay, 8, m2));      /* reordered */
    d = c;
    pay[7] = 8;
    assert_false(seal_check(&d.rx, h1, pay, 8, m1));      /* tampered payload */
    pay[7] = 9;
    d = c;
    uint8_t m3[SEAL_MAC];
    seal_mac(&d.tx, h1, pay, 8, NULL, 0, m3);             /* reflected back to its sender */
    seal e = a;
    e.rx.seq = 0;
    assert_false(seal_check(&e.rx, h1, pay, 8, m1));
    /* Flags: unsealed, or HDRONLY on a small or non-MSG frame, are not acceptable. */
    h.flags = 0;
    assert_false(seal_flags_ok(&h));
    h.flags = FRAME_F_SEALED | FRAME_F_HDRONLY;
    assert_false(seal_flags_ok(&h));
    frame_make(&h, FRAME_MSG, 3, 0x10001, 0x10002, SEAL_FULL_MAX + 1);
    h.flags = seal_flags(FRAME_MSG, SEAL_FULL_MAX + 1);
    assert_int_equal(h.flags, FRAME_F_SEALED | FRAME_F_HDRONLY);
    assert_true(seal_flags_ok(&h));
    h.flags = FRAME_F_SEALED;                              /* must say HDRONLY: no downgrade games */
    assert_false(seal_flags_ok(&h));
    h.flags = seal_flags(FRAME_MSG, SEAL_FULL_MAX + 1);
    frame_encode(&h, h2);
    seal_start(&a, ck, 1);
    seal_start(&b, ck, 0);
    seal_mac(&a.tx, h2, "xyz", 3, NULL, 0, m1);
    assert_true(seal_check(&b.rx, h2, "abc", 3, m1));     /* the payload is not covered */
    h2[11] ^= 1;                                           /* but the header (tag) is */
    seal_start(&b, ck, 0);
    assert_false(seal_check(&b.rx, h2, "abc", 3, m1));
}

static void test_daemon_program_names(void **state)
{
    (void)state;
    assert_true(daemon_program_ok("mural-node"));
    assert_true(daemon_program_ok("a..b"));
    assert_false(daemon_program_ok(""));
    assert_false(daemon_program_ok(NULL));
    assert_false(daemon_program_ok(".."));
    assert_false(daemon_program_ok("."));
    assert_false(daemon_program_ok(".hidden"));
    assert_false(daemon_program_ok("../bin/sh"));
    assert_false(daemon_program_ok("/bin/sh"));
    assert_false(daemon_program_ok("sub/prog"));
    char longname[300];
    memset(longname, 'x', sizeof longname - 1);
    longname[sizeof longname - 1] = 0;
    assert_false(daemon_program_ok(longname));
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_auth_secret_file),
        cmocka_unit_test(test_auth_handshake),
        cmocka_unit_test(test_auth_peer_proof),
        cmocka_unit_test(test_seal),
        cmocka_unit_test(test_daemon_program_names),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("auth", tests, NULL, NULL);
}
