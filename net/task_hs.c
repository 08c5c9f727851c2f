/* The proofs of a peer connection's handshake (doc/protocol.md, "Peer connections"): which
 * key a connection is proven with, the connector's PAUTH, the acceptor's check of it and its
 * PACK, the connector's check of that, and the keying of the connection's seal.  Who may
 * connect at all (the launcher admits only tids it spawned) is the transport's call
 * (task_conn.c).  Below it: net/auth and net/seal only. */
#include "net/task_int.h"

#include <string.h>

#include "net/hmac.h"

/* The key a peer connection between connector c and acceptor a is proven with: the task's
 * own key when one end is the launcher (so no other task can pose as either), else the
 * session's peer key.  The launcher derives a task's own key from the session root. */
static void peer_key(const vm *v, uint32_t c, uint32_t a, uint8_t key[SEAL_KEY])
{
    if (c != VM_LAUNCHER_TID && a != VM_LAUNCHER_TID) memcpy(key, v->key, SEAL_KEY);
    else if (v->launcher) auth_task_keys(v->root, c == VM_LAUNCHER_TID ? a : c, NULL, key);
    else memcpy(key, v->own, SEAL_KEY);
}

/* Keys the connection's seal from the handshake (both ends derive the same key). */
static void keyed(vconn *c, const uint8_t key[SEAL_KEY], uint32_t conn, uint32_t acc, int initiator)
{
    uint8_t ck[SEAL_KEY];
    auth_peer_key(key, SEAL_KEY, c->na, c->nc, conn, acc, ck);
    seal_start(&c->sl, ck, initiator);
    memset(ck, 0, sizeof ck);
}

int vmh_check_pauth(const vm *v, vconn *c, const frame_hdr *h, const uint8_t *p, char ip[64],
                    uint32_t *port, uint8_t pack[32])
{
    wire_reader r;
    wire_reader_init(&r, p, h->len);
    uint8_t mac[32], want[32], key[SEAL_KEY];
    uint32_t from = h->src;
    if (h->type != FRAME_PAUTH || wire_get_raw(&r, c->nc, sizeof c->nc, NULL) ||
        wire_get_raw(&r, mac, 32, NULL) || wire_get_u32(&r, port, NULL) ||
        wire_get_str(&r, ip, 64, NULL) || from == 0 || from == v->tid)
        return MURAL_EPROTO;
    if (!v->launcher && from == VM_LAUNCHER_TID) return MURAL_EAUTH;   /* it never dials a task */
    peer_key(v, from, v->tid, key);
    auth_peer_proof(key, SEAL_KEY, 0, c->na, c->nc, from, v->tid, ip, *port, want);
    int ok = hmac_equal(mac, want, 32);
    if (ok) {
        auth_peer_proof(key, SEAL_KEY, 1, c->na, c->nc, from, v->tid, ip, *port, pack);
        keyed(c, key, from, v->tid, 0);
    }
    memset(key, 0, sizeof key);
    return ok ? 0 : MURAL_EAUTH;
}

int vmh_make_pauth(vm *v, vconn *c, const uint8_t na[AUTH_PEER_NONCE], wire_buf *b)
{
    memcpy(c->na, na, AUTH_PEER_NONCE);
    int rc = auth_random(c->nc, sizeof c->nc, &v->err);
    if (rc) return rc;
    uint8_t mac[32], key[SEAL_KEY];
    peer_key(v, v->tid, c->peer, key);
    auth_peer_proof(key, SEAL_KEY, 0, c->na, c->nc, v->tid, c->peer, v->myip,
                    (uint32_t)v->myport, mac);
    memset(key, 0, sizeof key);
    wire_put_raw(b, c->nc, sizeof c->nc);
    wire_put_raw(b, mac, 32);
    wire_put_u32(b, (uint32_t)v->myport);
    wire_put_str(b, v->myip);
    return b->err;
}

int vmh_check_pack(vm *v, vconn *c, const frame_hdr *h, const uint8_t *p)
{
    if (h->type != FRAME_PACK || h->len != 32) return MURAL_EPROTO;
    uint8_t want[32], key[SEAL_KEY];
    peer_key(v, v->tid, c->peer, key);
    auth_peer_proof(key, SEAL_KEY, 1, c->na, c->nc, v->tid, c->peer, v->myip,
                    (uint32_t)v->myport, want);
    int ok = hmac_equal(want, p, 32);
    if (ok) keyed(c, key, v->tid, c->peer, 1);
    memset(key, 0, sizeof key);
    return ok ? 0 : vm_set_err(v, MURAL_EAUTH, "t%x did not prove its identity", c->peer);
}
