/* Key derivation and frame sealing (net/seal.h). */
#include "net/seal.h"

#include <string.h>

#include "net/hmac.h"
#include "net/wire.h"

void seal_kdf(const void *ikm, size_t ikm_len, const void *salt, size_t salt_len,
              const char *info, const void *ctx, size_t ctx_len, uint8_t out[SEAL_KEY])
{
    uint8_t prk[SHA256_DIGEST], one = 1;
    hmac_sha256(salt_len ? salt : "", salt_len, ikm, ikm_len, prk);
    hmac_ctx c;
    hmac_init(&c, prk, sizeof prk);
    hmac_update(&c, info, strlen(info));
    if (ctx_len) hmac_update(&c, ctx, ctx_len);
    hmac_update(&c, &one, 1);
    hmac_final(&c, out);
    memset(prk, 0, sizeof prk);
}

void seal_start(seal *s, const uint8_t conn_key[SEAL_KEY], int initiator)
{
    uint8_t k[SEAL_KEY];
    seal_kdf(conn_key, SEAL_KEY, NULL, 0, initiator ? "mural-seal-i2r" : "mural-seal-r2i",
             NULL, 0, k);
    hmac_init(&s->tx.keyed, k, sizeof k);
    seal_kdf(conn_key, SEAL_KEY, NULL, 0, initiator ? "mural-seal-r2i" : "mural-seal-i2r",
             NULL, 0, k);
    hmac_init(&s->rx.keyed, k, sizeof k);
    memset(k, 0, sizeof k);
    s->tx.seq = s->rx.seq = 0;
    s->on = 1;
}

uint16_t seal_flags(int type, size_t len)
{
    return (uint16_t)(FRAME_F_SEALED | (type == FRAME_MSG && len > SEAL_FULL_MAX ? FRAME_F_HDRONLY : 0));
}

int seal_flags_ok(const frame_hdr *h)
{
    return (h->flags & FRAME_F_SEALED) && h->flags == seal_flags(h->type, h->len);
}

static void mac_of(const seal_dir *d, const uint8_t hdr[FRAME_HDR], const void *p, size_t n,
                   const void *p2, size_t n2, uint8_t out[SEAL_MAC])
{
    uint8_t seq[8];
    wire_be32_store(seq, (uint32_t)(d->seq >> 32));
    wire_be32_store(seq + 4, (uint32_t)d->seq);
    hmac_ctx c = d->keyed;   /* the two key blocks are hashed once per connection */
    hmac_update(&c, seq, sizeof seq);
    hmac_update(&c, hdr, FRAME_HDR);
    if (!(wire_be16_load(hdr + 6) & FRAME_F_HDRONLY)) {
        if (n) hmac_update(&c, p, n);
        if (n2) hmac_update(&c, p2, n2);
    }
    hmac_final(&c, out);
}

void seal_mac(seal_dir *d, const uint8_t hdr[FRAME_HDR], const void *p, size_t n,
              const void *p2, size_t n2, uint8_t out[SEAL_MAC])
{
    mac_of(d, hdr, p, n, p2, n2, out);
    d->seq++;
}

int seal_check(seal_dir *d, const uint8_t hdr[FRAME_HDR], const void *p, size_t n,
               const uint8_t mac[SEAL_MAC])
{
    uint8_t want[SEAL_MAC];
    mac_of(d, hdr, p, n, NULL, 0, want);
    d->seq++;
    return hmac_equal(want, mac, SEAL_MAC);
}
