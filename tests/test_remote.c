/* mural up / down (tools/lib/remote.h): the remote command survives the remote shell's
 * quoting, the per-port results are read back from the script's lines, and a host that gave
 * no line fails with ssh's own words; sshrun feeds stdin and collects output. */
#include "tools/lib/remote.h"
#include "tools/lib/sshrun.h"

#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "core/mem.h"
#include "tests/test_main.h"

/* Runs cmd (which starts "sh -c") with "sh -c" replaced by a function printing arguments
 * 4, 5, 6 and 7 (prefix, run directory, bind, first port) separated by '|'. */
static void args_seen(const char *cmd, char *out, size_t cap)
{
    assert_int_equal(strncmp(cmd, "sh -c ", 6), 0);
    size_t n = strlen(cmd) + 128;
    char *t = mem_alloc(n);
    assert_non_null(t);
    snprintf(t, n, "f() { printf '%%s|%%s|%%s|%%s' \"$4\" \"$5\" \"$6\" \"$7\"; }; f %s", cmd + 6);
    char *argv[] = { (char *)"/bin/sh", (char *)"-c", t, NULL };
    sshrun_job j;
    memset(&j, 0, sizeof j);
    j.argv = argv;
    mural_error e = { 0 };
    assert_int_equal(sshrun_all(&j, 1, 10.0, &e), 0);
    assert_int_equal(j.status, 0);
    assert_true(j.outlen < cap);
    memcpy(out, j.out, j.outlen + 1);
    mem_free(t);
}

static void test_command_quoting(void **state)
{
    (void)state;
    remote_opts o = { "ssh", "/opt/it's here/$HOME \"x\"", "/run dir/`id`", "", 60 };
    int ports[] = { 7421, 7500 };
    char *c = remote_command(REMOTE_UP, &o, ports, 2);
    assert_non_null(c);
    char seen[512];
    args_seen(c, seen, sizeof seen);
    assert_string_equal(seen, "/opt/it's here/$HOME \"x\"|/run dir/`id`||7421");
    assert_non_null(strstr(c, "'7500'"));
    mem_free(c);
}

static void test_parse_lines(void **state)
{
    (void)state;
    int ports[] = { 7421, 7422, 7423 };
    remote_result r[3];
    remote_parse("motd line\nmural-remote: 7422 running 77\nmural-remote: 7421 started 1234 /r/m.log\r\n"
                 "mural-remote: 7423 failed murald: port 7423: Address already in use\n",
                 1, 0, ports, 3, r);
    assert_int_equal(r[0].state, REMOTE_STARTED);
    assert_int_equal(r[0].pid, 1234);
    assert_string_equal(r[0].why, "/r/m.log");
    assert_int_equal(r[1].state, REMOTE_RUNNING);
    assert_int_equal(r[1].pid, 77);
    assert_string_equal(r[1].why, "");
    assert_int_equal(r[2].state, REMOTE_FAILED);
    assert_string_equal(r[2].why, "murald: port 7423: Address already in use");
    assert_string_equal(remote_state_name(r[1].state), "already running");

    /* the script's "*" line covers every port without a line of its own */
    remote_parse("mural-remote: 7421 stopped 5\nmural-remote: * not-running no run directory\n",
                 0, 0, ports, 3, r);
    assert_int_equal(r[0].state, REMOTE_STOPPED);
    assert_int_equal(r[0].pid, 5);
    assert_int_equal(r[2].state, REMOTE_NOT_RUNNING);
    assert_string_equal(r[2].why, "no run directory");
}

static void test_parse_ssh_failures(void **state)
{
    (void)state;
    int ports[] = { 7421, 7422 };
    remote_result r[2];
    remote_parse("ssh: connect to host n1 port 22: Connection refused\r\n", 255, 0, ports, 2, r);
    for (int i = 0; i < 2; i++) {
        assert_int_equal(r[i].state, REMOTE_FAILED);
        assert_string_equal(r[i].why, "ssh: connect to host n1 port 22: Connection refused");
    }
    remote_parse("mural-remote: 7421 started 9\n", 255, 0, ports, 2, r);   /* cut off */
    assert_int_equal(r[0].state, REMOTE_STARTED);
    assert_int_equal(r[1].state, REMOTE_FAILED);
    assert_non_null(strstr(r[1].why, "exited 255"));
    remote_parse("", -1, 1, ports, 2, r);
    assert_non_null(strstr(r[0].why, "timeout"));
    /* lines that are not the script's, or of an unknown state, are no results */
    remote_parse("mural-remote: 7421 exploded 1\nmural-remote:7421 started 3\n", 1, 0, ports, 1, r);
    assert_int_equal(r[0].state, REMOTE_FAILED);
}

static void test_sshrun_stdin_and_timeout(void **state)
{
    (void)state;
    signal(SIGPIPE, SIG_IGN);
    char *cat[] = { (char *)"sh", (char *)"-c", (char *)"cat; echo err >&2; exit 3", NULL };
    char *slow[] = { (char *)"sh", (char *)"-c", (char *)"sleep 30", NULL };
    char *none[] = { (char *)"/nonexistent/prog", NULL };
    static sshrun_job j[3];
    memset(j, 0, sizeof j);
    j[0].argv = cat;
    j[0].in = "secret-bytes";
    j[0].inlen = 12;
    j[1].argv = slow;
    j[2].argv = none;
    mural_error e = { 0 };
    assert_int_equal(sshrun_all(j, 3, 1.0, &e), 0);
    assert_string_equal(j[0].out, "secret-byteserr\n");
    assert_int_equal(j[0].status, 3);
    assert_int_equal(j[0].timed_out, 0);
    assert_int_equal(j[1].timed_out, 1);
    assert_int_equal(j[2].status, 127);
    assert_non_null(strstr(j[2].out, "cannot run /nonexistent/prog"));
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_command_quoting),
        cmocka_unit_test(test_parse_lines),
        cmocka_unit_test(test_parse_ssh_failures),
        cmocka_unit_test(test_sshrun_stdin_and_timeout),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("remote", tests, NULL, NULL);
}
