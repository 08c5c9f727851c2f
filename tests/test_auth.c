/* The secret file rules, the launcher/daemon handshake over a socket pair (server in a forked
 * child), the peer MAC's dependence on every input, and the daemon's program-name filter. */
#include "net/auth.h"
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

/* Runs the handshake with the given keys; returns client rc, *srv gets the server's rc. */
static int handshake(const char *ck, const char *sk, int *srv, char *name, size_t cap)
{
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        close(sv[0]);
        int rc = auth_server(sv[1], (const uint8_t *)sk, strlen(sk), "node7", 5, NULL, 0, NULL);
        _exit(rc == 0 ? 0 : -rc);
    }
    close(sv[1]);
    mural_error e = { 0 };
    int rc = auth_client(sv[0], (const uint8_t *)ck, strlen(ck), "tester", 5, name, cap, &e);
    close(sv[0]);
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
    /* The client detects the daemon's wrong key first and gives up; the daemon sees EOF. */
    assert_int_equal(handshake("cluster-secret-123", "cluster-secret-124", &srv, NULL, 0), MURAL_EAUTH);
    assert_true(srv != 0);
}

static void test_auth_peer_mac(void **state)
{
    (void)state;
    uint8_t n1[AUTH_PEER_NONCE] = { 1 }, n2[AUTH_PEER_NONCE] = { 2 }, a[32], b[32];
    auth_peer_mac((const uint8_t *)"k", 1, n1, 0x10001, 1, a);
    auth_peer_mac((const uint8_t *)"k", 1, n1, 0x10001, 1, b);
    assert_memory_equal(a, b, 32);
    auth_peer_mac((const uint8_t *)"k", 1, n2, 0x10001, 1, b);
    assert_memory_not_equal(a, b, 32);
    auth_peer_mac((const uint8_t *)"k", 1, n1, 0x10002, 1, b);
    assert_memory_not_equal(a, b, 32);
    auth_peer_mac((const uint8_t *)"k", 1, n1, 1, 0x10001, b);   /* direction matters */
    assert_memory_not_equal(a, b, 32);
    auth_peer_mac((const uint8_t *)"j", 1, n1, 0x10001, 1, b);
    assert_memory_not_equal(a, b, 32);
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
        cmocka_unit_test(test_auth_peer_mac),
        cmocka_unit_test(test_daemon_program_names),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("auth", tests, NULL, NULL);
}
