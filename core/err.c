/* Error strings (one table, sqlite3ErrStr style) and the per-call error detail. */
#include "core/err.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static const char *const err_table[MURAL_ECODES] = {
    "ok",
    "invalid argument",
    "out of memory",
    "input/output error",
    "malformed input",
    "input truncated",
    "size out of range",
    "unsupported",
    "try again",
    "timed out",
    "connection closed",
    "authentication failed",
    "protocol error",
    "not found",
    "peer died",
    "system call failed",
    "limit reached",
};

const char *err_str(int code)
{
    if (code > 0 || -code >= MURAL_ECODES) return "unknown error";
    return err_table[-code];
}

int err_set(mural_error *e, int code, const char *fmt, ...)
{
    if (e) {
        va_list ap;
        va_start(ap, fmt);
        e->code = code;
        vsnprintf(e->msg, sizeof e->msg, fmt, ap);
        va_end(ap);
    }
    return code;
}

void err_prefix(mural_error *e, const char *prefix)
{
    if (!e || !prefix) return;
    char tmp[sizeof e->msg];
    const char *old = e->msg[0] ? e->msg : err_str(e->code);
    size_t np = strlen(prefix), no = strlen(old);
    if (np > sizeof tmp - 3) np = sizeof tmp - 3;
    if (no > sizeof tmp - 3 - np) no = sizeof tmp - 3 - np;
    memcpy(tmp, prefix, np);
    memcpy(tmp + np, ": ", 2);
    memcpy(tmp + np + 2, old, no);
    tmp[np + 2 + no] = '\0';
    memcpy(e->msg, tmp, sizeof tmp);
}

void err_clear(mural_error *e)
{
    if (!e) return;
    e->code = 0;
    e->msg[0] = '\0';
}

const char *err_text(const mural_error *e, int code)
{
    if (e && e->msg[0]) return e->msg;
    return err_str(code);
}
