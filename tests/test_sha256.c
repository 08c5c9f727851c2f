/* SHA-256 against the FIPS 180-2 example vectors and HMAC-SHA256 against every test case of
 * RFC 4231 (expected values copied from those documents, not from this code). */
#include "net/hmac.h"
#include "net/sha256.h"

#include <stdio.h>
#include <string.h>

#include "tests/test_main.h"

static void hex(const uint8_t *d, size_t n, char *out)
{
    for (size_t i = 0; i < n; i++) sprintf(out + 2 * i, "%02x", d[i]);
}

static void check_sha(const void *p, size_t n, const char *want)
{
    uint8_t d[32];
    char h[65];
    sha256(p, n, d);
    hex(d, 32, h);
    assert_string_equal(h, want);
}

static void test_sha256_nist(void **state)
{
    (void)state;
    check_sha("abc", 3, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    check_sha("", 0, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    const char *m448 = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    check_sha(m448, strlen(m448),
              "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

static void test_sha256_million_a(void **state)
{
    (void)state;
    /* Fed in uneven pieces so buffering across block boundaries is exercised. */
    char a[1024];
    memset(a, 'a', sizeof a);
    sha256_ctx c;
    sha256_init(&c);
    size_t left = 1000000;
    for (size_t step = 1; left; step = step % 997 + 13) {
        size_t n = step < left ? step : left;
        sha256_update(&c, a, n);
        left -= n;
    }
    uint8_t d[32];
    char h[65];
    sha256_final(&c, d);
    hex(d, 32, h);
    assert_string_equal(h, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

static void check_hmac(const uint8_t *key, size_t kl, const void *msg, size_t ml, const char *want)
{
    uint8_t d[32];
    char h[65];
    hmac_sha256(key, kl, msg, ml, d);
    hex(d, 32, h);
    assert_memory_equal(h, want, strlen(want));   /* case 5 compares a 128-bit truncation */
}

static void test_hmac_rfc4231(void **state)
{
    (void)state;
    uint8_t k[131], m[50];
    memset(k, 0x0b, 20);
    check_hmac(k, 20, "Hi There", 8,
               "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
    check_hmac((const uint8_t *)"Jefe", 4, "what do ya want for nothing?", 28,
               "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
    memset(k, 0xaa, 20);
    memset(m, 0xdd, 50);
    check_hmac(k, 20, m, 50, "773ea91e36800e46854db8ebd09181a72959098b3ef8c122d9635514ced565fe");
    for (int i = 0; i < 25; i++) k[i] = (uint8_t)(i + 1);
    memset(m, 0xcd, 50);
    check_hmac(k, 25, m, 50, "82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b");
    memset(k, 0x0c, 20);
    check_hmac(k, 20, "Test With Truncation", 20, "a3b6167473100ee06e0c796c2955552b");
    memset(k, 0xaa, 131);
    const char *m6 = "Test Using Larger Than Block-Size Key - Hash Key First";
    check_hmac(k, 131, m6, strlen(m6),
               "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");
    const char *m7 = "This is a test using a larger than block-size key and a larger than "
                     "block-size data. The key needs to be hashed before being used by the "
                     "HMAC algorithm.";
    check_hmac(k, 131, m7, strlen(m7),
               "9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2");
}

static void test_hmac_incremental_and_equal(void **state)
{
    (void)state;
    const char *msg = "what do ya want for nothing?";
    uint8_t one[32], two[32];
    hmac_sha256("Jefe", 4, msg, strlen(msg), one);
    hmac_ctx c;
    hmac_init(&c, "Jefe", 4);
    hmac_update(&c, msg, 7);
    hmac_update(&c, msg + 7, strlen(msg) - 7);
    hmac_final(&c, two);
    assert_true(hmac_equal(one, two, 32));
    two[31] ^= 1;
    assert_false(hmac_equal(one, two, 32));
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sha256_nist),
        cmocka_unit_test(test_sha256_million_a),
        cmocka_unit_test(test_hmac_rfc4231),
        cmocka_unit_test(test_hmac_incremental_and_equal),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("sha256", tests, NULL, NULL);
}
