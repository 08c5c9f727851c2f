/* Hostfile parser: splits lines, strips comments, then reads the host field and key=value
 * options.  Every error names the line. */
#include "net/hostfile.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/mem.h"
#include "net/daemon.h"

static int parse_int(const char *s, size_t n, long lo, long hi, long *out)
{
    if (n == 0 || n > 9) return -1;
    long v = 0;
    for (size_t i = 0; i < n; i++) {
        if (s[i] < '0' || s[i] > '9') return -1;
        v = v * 10 + (s[i] - '0');
    }
    if (v < lo || v > hi) return -1;
    *out = v;
    return 0;
}

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }

static int parse_line(const char *s, size_t n, const char *what, int lineno, hostfile_entry *h,
                      mural_error *e)
{
    size_t i = 0;
    while (i < n && is_space(s[i])) i++;
    size_t start = i;
    while (i < n && !is_space(s[i])) i++;
    const char *tok = s + start;
    size_t tl = i - start;
    const char *colon = memchr(tok, ':', tl);
    size_t nl = colon ? (size_t)(colon - tok) : tl;
    if (nl == 0 || nl >= sizeof h->name)
        return err_set(e, MURAL_EFORMAT, "%s:%d: expected a host name", what, lineno);
    memcpy(h->name, tok, nl);
    h->name[nl] = 0;
    h->port = DAEMON_PORT;
    h->slots = 1;
    long v;
    if (colon) {
        if (parse_int(colon + 1, tl - nl - 1, 1, 65535, &v))
            return err_set(e, MURAL_EFORMAT, "%s:%d: bad port '%.*s'", what, lineno,
                           (int)(tl - nl - 1), colon + 1);
        h->port = (int)v;
    }
    for (;;) {
        while (i < n && is_space(s[i])) i++;
        if (i >= n) break;
        start = i;
        while (i < n && !is_space(s[i])) i++;
        tok = s + start;
        tl = i - start;
        if (tl > 6 && !memcmp(tok, "slots=", 6)) {
            if (parse_int(tok + 6, tl - 6, 1, HOSTFILE_MAX_SLOTS, &v))
                return err_set(e, MURAL_EFORMAT, "%s:%d: slots must be 1..%d, got '%.*s'", what,
                               lineno, HOSTFILE_MAX_SLOTS, (int)(tl - 6), tok + 6);
            h->slots = (int)v;
        } else {
            return err_set(e, MURAL_EFORMAT, "%s:%d: unknown option '%.*s' (expected slots=N)",
                           what, lineno, (int)tl, tok);
        }
    }
    return 0;
}

int hostfile_parse(const char *text, size_t n, const char *what, hostfile *hf, mural_error *e)
{
    hostfile_entry *hosts = NULL;
    int nh = 0, cap = 0, lineno = 0, rc = 0;
    size_t pos = 0;
    while (pos < n) {
        const char *line = text + pos;
        const char *nlp = memchr(line, '\n', n - pos);
        size_t len = nlp ? (size_t)(nlp - line) : n - pos;
        pos += len + 1;
        lineno++;
        const char *hash = memchr(line, '#', len);
        if (hash) len = (size_t)(hash - line);
        if (memchr(line, 0, len)) { rc = err_set(e, MURAL_EFORMAT, "%s:%d: NUL byte", what, lineno); break; }
        size_t k = 0;
        while (k < len && is_space(line[k])) k++;
        if (k == len) continue;
        if (nh == HOSTFILE_MAX_HOSTS) {
            rc = err_set(e, MURAL_ERANGE, "%s:%d: more than %d hosts", what, lineno, HOSTFILE_MAX_HOSTS);
            break;
        }
        if (nh == cap) {
            cap = cap ? cap * 2 : 8;
            hostfile_entry *nhp = mem_realloc(hosts, (size_t)cap * sizeof *nhp);
            if (!nhp) { rc = err_set(e, MURAL_ENOMEM, "%s: out of memory", what); break; }
            hosts = nhp;
        }
        if ((rc = parse_line(line, len, what, lineno, &hosts[nh], e)) != 0) break;
        nh++;
    }
    if (!rc && nh == 0) rc = err_set(e, MURAL_ENOENT, "%s: no hosts listed", what);
    if (rc) { mem_free(hosts); return rc; }
    hf->hosts = hosts;
    hf->n = nh;
    return 0;
}

int hostfile_load(const char *path, hostfile *hf, mural_error *e)
{
    FILE *f = fopen(path, "rb");
    if (!f) return err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno));
    size_t cap = 1 << 20;
    char *buf = mem_alloc(cap);
    if (!buf) { fclose(f); return err_set(e, MURAL_ENOMEM, "%s: out of memory", path); }
    size_t n = fread(buf, 1, cap, f);
    int toolong = n == cap;
    fclose(f);
    int rc = toolong ? err_set(e, MURAL_ERANGE, "%s: larger than 1 MiB", path)
                     : hostfile_parse(buf, n, path, hf, e);
    mem_free(buf);
    return rc;
}

void hostfile_free(hostfile *hf)
{
    if (!hf) return;
    mem_free(hf->hosts);
    hf->hosts = NULL;
    hf->n = 0;
}
