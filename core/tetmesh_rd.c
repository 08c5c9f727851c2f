/* The bounded token reader of the tetrahedral-mesh loaders (core/tetmesh_int.h). */
#include "core/tetmesh_int.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void tmrd_init(tmrd *r, const uint8_t *b, size_t len, const char *name, int comments,
               mural_error *e)
{
    r->b = b;
    r->len = b ? len : 0;
    r->pos = 0;
    r->line = 1;
    r->name = name ? name : "input";
    r->comments = comments;
    r->e = e;
}

size_t tmrd_left(const tmrd *r) { return r->len - r->pos; }

static int is_space(int c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

int tmrd_skip(tmrd *r)
{
    while (r->pos < r->len) {
        int c = r->b[r->pos];
        if (c == '\n') r->line++;
        if (is_space(c)) {
            r->pos++;
        } else if (c == '#' && r->comments) {
            while (r->pos < r->len && r->b[r->pos] != '\n') r->pos++;
        } else {
            return 1;
        }
    }
    return 0;
}

void tmrd_eol(tmrd *r)
{
    while (r->pos < r->len && r->b[r->pos] != '\n') r->pos++;
    if (r->pos < r->len) {
        r->pos++;
        r->line++;
    }
}

int tmrd_fail(tmrd *r, int code, const char *what, const char *got)
{
    return err_set(r->e, code, "%s:%ld (byte %zu): expected %s, got %.60s", r->name, r->line,
                   r->pos, what, got);
}

int tmrd_word(tmrd *r, char *buf, size_t cap, const char *what)
{
    buf[0] = '\0';
    if (!tmrd_skip(r)) return tmrd_fail(r, MURAL_ETRUNC, what, "end of file");
    size_t n = 0, start = r->pos;
    while (r->pos < r->len && !is_space(r->b[r->pos]) &&
           !(r->comments && r->b[r->pos] == '#')) {
        if (n + 1 >= cap) {
            r->pos = start;
            return tmrd_fail(r, MURAL_EFORMAT, what, "a token too long");
        }
        int c = r->b[r->pos++];
        buf[n++] = (char)(c >= 32 && c < 127 ? c : '?');
    }
    buf[n] = '\0';
    return 0;
}

int tmrd_num(tmrd *r, double *out, const char *what)
{
    char buf[72];
    size_t at = r->pos;
    int rc = tmrd_word(r, buf, sizeof buf, what);
    if (rc) return rc;
    char *end;
    errno = 0;
    double v = strtod(buf, &end);
    if (end == buf || *end || !isfinite(v)) {
        r->pos = at;
        tmrd_skip(r);
        return tmrd_fail(r, MURAL_EFORMAT, what, buf);
    }
    *out = v;
    return 0;
}

int tmrd_int(tmrd *r, long long lo, long long hi, long long *out, const char *what)
{
    char buf[72];
    size_t at = r->pos;
    int rc = tmrd_word(r, buf, sizeof buf, what);
    if (rc) return rc;
    char *end;
    errno = 0;
    long long v = strtoll(buf, &end, 10);
    if (end == buf || *end || errno || v < lo || v > hi) {
        r->pos = at;
        tmrd_skip(r);
        return tmrd_fail(r, end == buf || *end ? MURAL_EFORMAT : MURAL_ERANGE, what, buf);
    }
    *out = v;
    return 0;
}
