/* Handshakes and the keys they yield.  The MACs bind both nonces and a direction label, so
 * neither a replayed nor a reflected transcript verifies (doc/protocol.md explains the
 * argument); the keys are derived on both ends (net/seal.h) and never sent. */
#include "net/auth.h"

#include <errno.h>

#include "core/clock.h"
#include <fcntl.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "net/frame.h"
#include "net/hmac.h"
#include "net/link.h"
#include "net/seal.h"
#include "net/wire.h"

int auth_load_secret(const char *path, uint8_t *buf, size_t cap, size_t *len, mural_error *e)
{
    /* not through a symlink, and O_NONBLOCK so a FIFO cannot hang us before fstat refuses it */
    int fd = open(path, O_RDONLY | O_NOCTTY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0 && errno == ELOOP)
        return err_set(e, MURAL_EAUTH, "%s: is a symbolic link (refused)", path);
    if (fd < 0) return err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) < 0 || !S_ISREG(st.st_mode)) {
        close(fd);
        return err_set(e, MURAL_EAUTH, "%s: not a regular file", path);
    }
    if (st.st_mode & 077) {
        close(fd);
        return err_set(e, MURAL_EAUTH, "%s: mode %03o is readable by group or others; "
                       "chmod 600 it", path, (unsigned)(st.st_mode & 0777));
    }
    if (st.st_uid != geteuid()) {
        close(fd);
        return err_set(e, MURAL_EAUTH, "%s: not owned by this user", path);
    }
    size_t n = 0;
    for (;;) {
        if (n == cap) { close(fd); return err_set(e, MURAL_EFORMAT, "%s: secret too long", path); }
        ssize_t r = read(fd, buf + n, cap - n);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) { close(fd); return err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno)); }
        if (r == 0) break;
        n += (size_t)r;
    }
    close(fd);
    if (n && buf[n - 1] == '\n') n--;
    if (n < AUTH_SECRET_MIN)
        return err_set(e, MURAL_EFORMAT, "%s: secret of %zu bytes, need at least %d", path, n,
                       AUTH_SECRET_MIN);
    *len = n;
    return 0;
}

int auth_random(void *p, size_t n, mural_error *e)
{
    int fd = open("/dev/urandom", O_RDONLY);
    if (fd < 0) return err_set(e, MURAL_EIO, "/dev/urandom: %s", strerror(errno));
    size_t got = 0;
    while (got < n) {
        ssize_t r = read(fd, (char *)p + got, n - got);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) { close(fd); return err_set(e, MURAL_EIO, "/dev/urandom: short read"); }
        got += (size_t)r;
    }
    close(fd);
    return 0;
}

static void mac2(const uint8_t *key, size_t kl, const char *label, const uint8_t *a,
                 const uint8_t *b, uint8_t out[32])
{
    hmac_ctx c;
    hmac_init(&c, key, kl);
    hmac_update(&c, label, strlen(label));
    hmac_update(&c, a, AUTH_NONCE);
    hmac_update(&c, b, AUTH_NONCE);
    hmac_final(&c, out);
}

/* The control key of a launcher-daemon connection: both handshake nonces and the secret. */
static void control_key(const uint8_t *key, size_t klen, const uint8_t nc[AUTH_NONCE],
                        const uint8_t ns[AUTH_NONCE], uint8_t out[SEAL_KEY])
{
    uint8_t salt[2 * AUTH_NONCE];
    memcpy(salt, nc, AUTH_NONCE);
    memcpy(salt + AUTH_NONCE, ns, AUTH_NONCE);
    seal_kdf(key, klen, salt, sizeof salt, "mural-control", NULL, 0, out);
}

void auth_session_root(const uint8_t *secret, size_t slen, const uint8_t nonce[AUTH_SESSION_NONCE],
                       uint8_t root[SEAL_KEY])
{
    seal_kdf(secret, slen, nonce, AUTH_SESSION_NONCE, "mural-session-root", NULL, 0, root);
}

void auth_task_keys(const uint8_t root[SEAL_KEY], uint32_t tid, uint8_t peer[SEAL_KEY],
                    uint8_t own[SEAL_KEY])
{
    uint8_t t[4];
    wire_be32_store(t, tid);
    if (peer) seal_kdf(root, SEAL_KEY, NULL, 0, "mural-session-peers", NULL, 0, peer);
    if (own) seal_kdf(root, SEAL_KEY, NULL, 0, "mural-task", t, sizeof t, own);
}

static void peer_ctx(uint8_t *ctx, const uint8_t na[AUTH_PEER_NONCE],
                     const uint8_t nc[AUTH_PEER_NONCE], uint32_t c, uint32_t a)
{
    memcpy(ctx, na, AUTH_PEER_NONCE);
    memcpy(ctx + AUTH_PEER_NONCE, nc, AUTH_PEER_NONCE);
    wire_be32_store(ctx + 2 * AUTH_PEER_NONCE, c);
    wire_be32_store(ctx + 2 * AUTH_PEER_NONCE + 4, a);
}

void auth_peer_proof(const uint8_t *key, size_t klen, int acceptor,
                     const uint8_t na[AUTH_PEER_NONCE], const uint8_t nc[AUTH_PEER_NONCE],
                     uint32_t c, uint32_t a, const char *ip, uint32_t port, uint8_t out[32])
{
    uint8_t ctx[2 * AUTH_PEER_NONCE + 12];
    peer_ctx(ctx, na, nc, c, a);
    wire_be32_store(ctx + 2 * AUTH_PEER_NONCE + 8, port);
    const char *label = acceptor ? "mural-peer-acceptor" : "mural-peer-connector";
    hmac_ctx h;
    hmac_init(&h, key, klen);
    hmac_update(&h, label, strlen(label) + 1);
    hmac_update(&h, ctx, sizeof ctx);
    hmac_update(&h, ip, strlen(ip));
    hmac_final(&h, out);
}

void auth_peer_key(const uint8_t *key, size_t klen, const uint8_t na[AUTH_PEER_NONCE],
                   const uint8_t nc[AUTH_PEER_NONCE], uint32_t c, uint32_t a,
                   uint8_t out[SEAL_KEY])
{
    uint8_t ctx[2 * AUTH_PEER_NONCE + 8];
    peer_ctx(ctx, na, nc, c, a);
    seal_kdf(key, klen, NULL, 0, "mural-peer-connection", ctx, sizeof ctx, out);
}

static void copy_name(wire_reader *r, char *dst, size_t cap)
{
    if (!dst || !cap) return;
    if (wire_get_str(r, dst, cap, NULL) != 0) dst[0] = 0;
}

int auth_client(int fd, const uint8_t *key, size_t klen, const char *name, double timeout,
                char *server, size_t cap, uint8_t conn_key[SEAL_KEY], mural_error *e)
{
    uint8_t nc[AUTH_NONCE], buf[FRAME_MAX_AUTH], mac[32];
    int rc = auth_random(nc, sizeof nc, e);
    if (rc) return rc;
    wire_buf b;
    wire_buf_init(&b);
    wire_put_u32(&b, FRAME_VERSION);
    wire_put_raw(&b, nc, sizeof nc);
    wire_put_str(&b, name ? name : "");
    if (b.err || b.len > FRAME_MAX_AUTH) { wire_buf_fini(&b); return err_set(e, MURAL_EINVAL, "client name too long"); }
    rc = link_send(fd, FRAME_HELLO, 0, 0, 0, b.data, b.len, timeout, e);
    wire_buf_fini(&b);
    if (rc) return rc;
    frame_hdr h;
    if ((rc = link_recv(fd, &h, buf, sizeof buf, timeout, e)) != 0) return rc;
    if (h.type == FRAME_REFUSE) {
        char why[256] = "";
        wire_reader r;
        wire_reader_init(&r, buf, h.len);
        copy_name(&r, why, sizeof why);
        return err_set(e, MURAL_EAUTH, "daemon refused: %s", why);
    }
    if (h.type != FRAME_CHALLENGE || h.len != 2 * AUTH_NONCE)
        return err_set(e, MURAL_EPROTO, "handshake: expected CHALLENGE, got %s",
                       frame_type_name(h.type));
    uint8_t nonce_s[AUTH_NONCE];
    memcpy(nonce_s, buf, AUTH_NONCE);
    mac2(key, klen, "mural-server", nc, buf, mac);
    if (!hmac_equal(mac, buf + AUTH_NONCE, 32))
        return err_set(e, MURAL_EAUTH, "daemon does not know the cluster secret");
    mac2(key, klen, "mural-client", buf, nc, mac);
    if ((rc = link_send(fd, FRAME_AUTH, 0, 0, 0, mac, 32, timeout, e)) != 0) return rc;
    if ((rc = link_recv(fd, &h, buf, sizeof buf, timeout, e)) != 0) return rc;
    wire_reader r;
    wire_reader_init(&r, buf, h.len);
    if (h.type == FRAME_REFUSE) {
        char why[256] = "";
        copy_name(&r, why, sizeof why);
        return err_set(e, MURAL_EAUTH, "daemon refused: %s", why);
    }
    if (h.type != FRAME_WELCOME)
        return err_set(e, MURAL_EPROTO, "handshake: expected WELCOME, got %s",
                       frame_type_name(h.type));
    copy_name(&r, server, cap);
    uint8_t ns[AUTH_NONCE];
    memcpy(ns, nonce_s, AUTH_NONCE);
    if (conn_key) control_key(key, klen, nc, ns, conn_key);
    return 0;
}

static int refuse(int fd, const char *why, int code, mural_error *e)
{
    wire_buf b;
    wire_buf_init(&b);
    wire_put_str(&b, why);
    if (!b.err) link_send(fd, FRAME_REFUSE, 0, 0, 0, b.data, b.len, 1.0, NULL);
    wire_buf_fini(&b);
    return err_set(e, code, "handshake: %s", why);
}

int auth_server(int fd, const uint8_t *key, size_t klen, const char *name, double timeout,
                char *client, size_t cap, uint8_t conn_key[SEAL_KEY], mural_error *e)
{
    uint8_t buf[FRAME_MAX_AUTH], ns[AUTH_NONCE], nc[AUTH_NONCE], out[2 * AUTH_NONCE];
    frame_hdr h;
    /* One deadline for the whole exchange, so a client trickling bytes cannot stretch it. */
    double end = clock_now() + timeout;
#define LEFT() (end - clock_now() > 0 ? end - clock_now() : 0)
    int rc = link_recv(fd, &h, buf, sizeof buf, LEFT(), e);
    if (rc) return rc;
    if (h.type != FRAME_HELLO) return refuse(fd, "expected HELLO", MURAL_EPROTO, e);
    wire_reader r;
    wire_reader_init(&r, buf, h.len);
    uint32_t ver;
    if (wire_get_u32(&r, &ver, NULL) || wire_get_raw(&r, nc, sizeof nc, NULL))
        return refuse(fd, "malformed HELLO", MURAL_EPROTO, e);
    if (ver != FRAME_VERSION) return refuse(fd, "protocol version mismatch", MURAL_EPROTO, e);
    copy_name(&r, client, cap);
    if ((rc = auth_random(ns, sizeof ns, e)) != 0) return rc;
    memcpy(out, ns, AUTH_NONCE);
    mac2(key, klen, "mural-server", nc, ns, out + AUTH_NONCE);
    if ((rc = link_send(fd, FRAME_CHALLENGE, 0, 0, 0, out, sizeof out, LEFT(), e)) != 0) return rc;
    if ((rc = link_recv(fd, &h, buf, sizeof buf, LEFT(), e)) != 0) return rc;
    if (h.type != FRAME_AUTH || h.len != 32) return refuse(fd, "expected AUTH", MURAL_EPROTO, e);
    uint8_t want[32];
    mac2(key, klen, "mural-client", ns, nc, want);
    if (!hmac_equal(want, buf, 32)) return refuse(fd, "bad credentials", MURAL_EAUTH, e);
    wire_buf b;
    wire_buf_init(&b);
    wire_put_str(&b, name ? name : "");
    rc = b.err ? b.err : link_send(fd, FRAME_WELCOME, 0, 0, 0, b.data, b.len, LEFT(), e);
    wire_buf_fini(&b);
    if (!rc && conn_key) control_key(key, klen, nc, ns, conn_key);
    return rc;
#undef LEFT
}
