/* The view page's HTTP request parser (net/http.h): complete and partial requests, bounds,
 * refused methods and encodings, the query decoder. */
#include <stdio.h>
#include <string.h>

#include "net/http.h"
#include "tests/test_main.h"

static int parse(const char *s, http_req *r)
{
    mural_error e = { 0, "" };
    return http_parse(s, strlen(s), r, &e);
}

static void test_requests(void **st)
{
    (void)st;
    http_req r;
    assert_int_equal(parse("GET /frame?t=ab&n=2 HTTP/1.1\r\nHost: x\r\n\r\n", &r), 0);
    assert_string_equal(r.method, "GET");
    assert_string_equal(r.path, "/frame");
    assert_string_equal(r.query, "t=ab&n=2");
    assert_int_equal(r.body_len, 0);
    const char *post = "POST /cmd?t=z HTTP/1.0\ncontent-length: 12\n\nrender frameEXTRA";
    assert_int_equal(parse(post, &r), 0);
    assert_int_equal(r.body_len, 12);
    assert_memory_equal(r.body, "render frame", 12);
    assert_int_equal(parse("GET / HTTP/1.1\r\nHost: x\r\n", &r), 1);              /* more */
    assert_int_equal(parse("POST / HTTP/1.1\r\nContent-Length: 5\r\n\r\nab", &r), 1);
    assert_int_equal(parse("PUT / HTTP/1.1\r\n\r\n", &r), MURAL_EUNSUP);
    assert_int_equal(parse("GET / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n", &r), MURAL_EUNSUP);
    assert_int_equal(parse("GET x HTTP/1.1\r\n\r\n", &r), MURAL_EFORMAT);
    assert_int_equal(parse("GET / FTP/1.1\r\n\r\n", &r), MURAL_EFORMAT);
    assert_int_equal(parse("GET /\r\n\r\n", &r), MURAL_EFORMAT);
    assert_int_equal(parse("GET / HTTP/1.1\r\nbroken\r\n\r\n", &r), MURAL_EFORMAT);
    assert_int_equal(parse("POST / HTTP/1.1\r\nContent-Length: 1e3\r\n\r\n", &r), MURAL_EFORMAT);
    assert_int_equal(parse("POST / HTTP/1.1\r\nContent-Length: 99999999\r\n\r\n", &r), MURAL_EFORMAT);
    assert_int_equal(parse("POST / HTTP/1.1\r\nContent-Length: 65530\r\n\r\n", &r), MURAL_ERANGE);
    assert_int_equal(parse("GET / HTTP/1.1\r\nContent-Length: 1\r\nContent-Length: 1\r\n\r\nx", &r),
                     MURAL_EFORMAT);
    /* a header that never ends is refused at the bound, not waited for */
    static char big[HTTP_MAX + 10];
    memset(big, 'a', sizeof big);
    memcpy(big, "GET / HTTP/1.1\r\nX: ", 19);
    mural_error e = { 0, "" };
    assert_int_equal(http_parse(big, sizeof big, &r, &e), MURAL_ERANGE);
}

static void test_query(void **st)
{
    (void)st;
    char v[16];
    assert_int_equal(http_query_get("a=1&t=x%2By+z&b", "t", v, sizeof v), 0);
    assert_string_equal(v, "x+y z");
    assert_int_equal(http_query_get("tt=1&t=", "t", v, sizeof v), 0);
    assert_string_equal(v, "");
    assert_int_equal(http_query_get("a=1", "t", v, sizeof v), MURAL_ENOENT);
    assert_int_equal(http_query_get("t=%zz", "t", v, sizeof v), MURAL_EFORMAT);
    assert_int_equal(http_query_get("t=%4", "t", v, sizeof v), MURAL_EFORMAT);
    assert_int_equal(http_query_get("t=0123456789abcdefXYZ", "t", v, sizeof v), MURAL_ERANGE);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = { cmocka_unit_test(test_requests), cmocka_unit_test(test_query) };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("http", tests, NULL, NULL);
}
