/* Hostfile parsing: defaults, ports, slots, comments, and errors with their line numbers. */
#include "net/hostfile.h"

#include <string.h>

#include "tests/test_main.h"

static void test_hostfile_ok(void **state)
{
    (void)state;
    const char *t = "# cluster\n\n127.0.0.1:7500 slots=4\n  node2   # default port\n"
                    "127.0.0.3:9000\tslots=2 \r\nlast";
    hostfile hf;
    mural_error e = { 0 };
    assert_int_equal(hostfile_parse(t, strlen(t), "hosts", &hf, &e), 0);
    assert_int_equal(hf.n, 4);
    assert_string_equal(hf.hosts[0].name, "127.0.0.1");
    assert_int_equal(hf.hosts[0].port, 7500);
    assert_int_equal(hf.hosts[0].slots, 4);
    assert_string_equal(hf.hosts[1].name, "node2");
    assert_int_equal(hf.hosts[1].port, 7421);
    assert_int_equal(hf.hosts[1].slots, 1);
    assert_int_equal(hf.hosts[2].port, 9000);
    assert_int_equal(hf.hosts[2].slots, 2);
    assert_string_equal(hf.hosts[3].name, "last");
    hostfile_free(&hf);
    hostfile_free(&hf);
}

static void expect_err(const char *t, int code, const char *where)
{
    hostfile hf = { 0 };
    mural_error e = { 0 };
    assert_int_equal(hostfile_parse(t, strlen(t), "h", &hf, &e), code);
    if (where && !strstr(e.msg, where)) fail_msg("'%s' not in '%s'", where, e.msg);
    assert_null(hf.hosts);
}

static void test_hostfile_errors(void **state)
{
    (void)state;
    expect_err("a\nb:70000\n", MURAL_EFORMAT, "h:2: bad port");
    expect_err("a:\n", MURAL_EFORMAT, "h:1: bad port");
    expect_err("a:12x\n", MURAL_EFORMAT, "h:1");
    expect_err("\n\na slots=0\n", MURAL_EFORMAT, "h:3: slots");
    expect_err("a slots=\n", MURAL_EFORMAT, "h:1");
    expect_err("a cpus=3\n", MURAL_EFORMAT, "unknown option 'cpus=3'");
    expect_err(":7000\n", MURAL_EFORMAT, "h:1: expected a host name");
    expect_err("# nothing\n   \n", MURAL_ENOENT, "no hosts");
    expect_err("", MURAL_ENOENT, NULL);
    char big[256 * 3 + 1];
    for (int i = 0; i < 256; i++) memcpy(big + 3 * i, "hx\n", 3);
    big[sizeof big - 1] = 0;
    expect_err(big, MURAL_ERANGE, "more than 255");
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hostfile_ok),
        cmocka_unit_test(test_hostfile_errors),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("hostfile", tests, NULL, NULL);
}
