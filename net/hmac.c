/* HMAC over SHA-256: H((K ^ opad) || H((K ^ ipad) || m)), with K zero-padded to the block size
 * (or replaced by its digest when longer than a block).  The keyed inner and outer states are
 * precomputed in hmac_init. */
#include "net/hmac.h"

#include <string.h>

void hmac_init(hmac_ctx *c, const void *key, size_t keylen)
{
    uint8_t k[SHA256_BLOCK] = { 0 }, pad[SHA256_BLOCK];
    if (keylen > SHA256_BLOCK) sha256(key, keylen, k);
    else if (keylen) memcpy(k, key, keylen);
    for (int i = 0; i < SHA256_BLOCK; i++) pad[i] = k[i] ^ 0x36;
    sha256_init(&c->inner);
    sha256_update(&c->inner, pad, sizeof pad);
    for (int i = 0; i < SHA256_BLOCK; i++) pad[i] = k[i] ^ 0x5c;
    sha256_init(&c->outer);
    sha256_update(&c->outer, pad, sizeof pad);
    memset(k, 0, sizeof k);
}

void hmac_update(hmac_ctx *c, const void *p, size_t n) { sha256_update(&c->inner, p, n); }

void hmac_final(hmac_ctx *c, uint8_t out[SHA256_DIGEST])
{
    uint8_t ih[SHA256_DIGEST];
    sha256_final(&c->inner, ih);
    sha256_update(&c->outer, ih, sizeof ih);
    sha256_final(&c->outer, out);
}

void hmac_sha256(const void *key, size_t keylen, const void *msg, size_t n,
                 uint8_t out[SHA256_DIGEST])
{
    hmac_ctx c;
    hmac_init(&c, key, keylen);
    hmac_update(&c, msg, n);
    hmac_final(&c, out);
}

int hmac_equal(const void *a, const void *b, size_t n)
{
    const volatile uint8_t *x = a, *y = b;
    uint8_t d = 0;
    for (size_t i = 0; i < n; i++) d |= x[i] ^ y[i];
    return d == 0;
}
