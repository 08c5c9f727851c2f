/* The view page's request parser (net/http.h). */
#include "net/http.h"

#include <stdio.h>
#include <string.h>
#include <strings.h>

/* The end of the header (the blank line) within len bytes: the offset just after it, or 0. */
static size_t header_end(const char *b, size_t len)
{
    for (size_t i = 0; i + 1 < len; i++) {
        if (b[i] == '\n' && b[i + 1] == '\n') return i + 2;
        if (i + 3 < len && b[i] == '\r' && b[i + 1] == '\n' && b[i + 2] == '\r' && b[i + 3] == '\n')
            return i + 4;
    }
    return 0;
}

static int parse_size(const char *s, size_t n, size_t *out)
{
    size_t v = 0, k = 0;
    while (k < n && (s[k] == ' ' || s[k] == '\t')) k++;
    if (k == n) return -1;
    for (; k < n && s[k] >= '0' && s[k] <= '9'; k++) {
        v = v * 10 + (size_t)(s[k] - '0');
        if (v > HTTP_MAX) return -1;
    }
    while (k < n && (s[k] == ' ' || s[k] == '\t' || s[k] == '\r')) k++;
    if (k != n) return -1;
    *out = v;
    return 0;
}

int http_parse(const char *buf, size_t len, http_req *r, mural_error *e)
{
    memset(r, 0, sizeof *r);
    size_t hend = header_end(buf, len);
    if (!hend) {
        if (len >= HTTP_MAX) return err_set(e, MURAL_ERANGE, "expected a header under %d bytes", HTTP_MAX);
        return 1;
    }
    /* request line: METHOD SP TARGET SP HTTP/x.y */
    const char *p = buf, *end = buf + hend;
    const char *nl = memchr(p, '\n', (size_t)(end - p));
    size_t ll = (size_t)(nl - p);
    if (ll > HTTP_LINE_MAX) return err_set(e, MURAL_ERANGE, "expected a request line under %d bytes", HTTP_LINE_MAX);
    const char *sp1 = memchr(p, ' ', ll);
    if (!sp1) return err_set(e, MURAL_EFORMAT, "expected METHOD TARGET HTTP/1.x");
    const char *sp2 = memchr(sp1 + 1, ' ', (size_t)(nl - sp1 - 1));
    if (!sp2 || (size_t)(nl - sp2) < 9 || strncmp(sp2 + 1, "HTTP/1.", 7))
        return err_set(e, MURAL_EFORMAT, "expected METHOD TARGET HTTP/1.x");
    size_t ml = (size_t)(sp1 - p);
    if (ml == 3 && !strncmp(p, "GET", 3)) snprintf(r->method, sizeof r->method, "GET");
    else if (ml == 4 && !strncmp(p, "POST", 4)) snprintf(r->method, sizeof r->method, "POST");
    else return err_set(e, MURAL_EUNSUP, "expected GET or POST");
    const char *t = sp1 + 1;
    size_t tl = (size_t)(sp2 - t);
    if (!tl || t[0] != '/') return err_set(e, MURAL_EFORMAT, "expected a target starting with '/'");
    for (size_t i = 0; i < tl; i++)
        if ((unsigned char)t[i] <= ' ' || (unsigned char)t[i] >= 127)
            return err_set(e, MURAL_EFORMAT, "expected a target of printable ASCII");
    const char *q = memchr(t, '?', tl);
    size_t pl = q ? (size_t)(q - t) : tl;
    size_t qlen = q ? tl - pl - 1 : 0;
    if (pl >= sizeof r->path || qlen >= sizeof r->query)
        return err_set(e, MURAL_ERANGE, "expected a shorter target");
    memcpy(r->path, t, pl);
    if (q) memcpy(r->query, q + 1, qlen);
    /* header lines */
    int have_len = 0;
    for (p = nl + 1; p < end;) {
        nl = memchr(p, '\n', (size_t)(end - p));
        if (!nl) break;
        ll = (size_t)(nl - p);
        if (ll > HTTP_LINE_MAX) return err_set(e, MURAL_ERANGE, "expected header lines under %d bytes", HTTP_LINE_MAX);
        if (ll == 0 || (ll == 1 && p[0] == '\r')) break;
        const char *colon = memchr(p, ':', ll);
        if (!colon) return err_set(e, MURAL_EFORMAT, "expected NAME: VALUE header lines");
        size_t nlen = (size_t)(colon - p);
        const char *v = colon + 1;
        size_t vl = (size_t)(nl - v);
        if (nlen == 14 && !strncasecmp(p, "Content-Length", 14)) {
            if (have_len || parse_size(v, vl, &r->content_length) != 0)
                return err_set(e, MURAL_EFORMAT, "expected one Content-Length of at most %d", HTTP_MAX);
            have_len = 1;
        } else if (nlen == 17 && !strncasecmp(p, "Transfer-Encoding", 17)) {
            return err_set(e, MURAL_EUNSUP, "expected no Transfer-Encoding");
        }
        p = nl + 1;
    }
    if (r->content_length > HTTP_MAX - hend)
        return err_set(e, MURAL_ERANGE, "expected a body under %zu bytes", (size_t)HTTP_MAX - hend);
    if (len - hend < r->content_length) return 1;
    r->body = buf + hend;
    r->body_len = r->content_length;
    return 0;
}

static int hexval(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

int http_query_get(const char *query, const char *key, char *out, size_t cap)
{
    size_t kl = strlen(key);
    for (const char *p = query; p && *p;) {
        const char *amp = strchr(p, '&');
        size_t n = amp ? (size_t)(amp - p) : strlen(p);
        if (n > kl && p[kl] == '=' && !strncmp(p, key, kl)) {
            size_t o = 0;
            for (size_t i = kl + 1; i < n; i++) {
                char c = p[i];
                if (c == '+') c = ' ';
                else if (c == '%') {
                    int h = i + 2 < n ? hexval(p[i + 1]) : -1, l = i + 2 < n ? hexval(p[i + 2]) : -1;
                    if (h < 0 || l < 0) return MURAL_EFORMAT;
                    c = (char)(h * 16 + l);
                    i += 2;
                }
                if (o + 1 >= cap) return MURAL_ERANGE;
                out[o++] = c;
            }
            out[o] = 0;
            return 0;
        }
        p = amp ? amp + 1 : NULL;
    }
    return MURAL_ENOENT;
}
