/* Error codes and error detail for every Mural library.
 *
 * Functions return int: 0 on success or a negative MURAL_E* code.  Results come back through
 * out-parameters.  Where the caller needs to know *where* input was bad (file, line, byte
 * offset) and *what* was expected, the function also takes a mural_error* (may be NULL) and
 * fills its msg with one line such as "bunny.ply:12: expected 3 vertex indices, got 2".
 * No library code prints, exits or aborts on bad input. */
#ifndef MURAL_CORE_ERR_H
#define MURAL_CORE_ERR_H

enum {
    MURAL_OK        =   0,
    MURAL_EINVAL    =  -1,  /* bad argument (a programmer's or user's value out of range) */
    MURAL_ENOMEM    =  -2,  /* allocation failed */
    MURAL_EIO       =  -3,  /* read/write/open failed (errno is in the message) */
    MURAL_EFORMAT   =  -4,  /* malformed input: the message says where and what was expected */
    MURAL_ETRUNC    =  -5,  /* input ended early */
    MURAL_ERANGE    =  -6,  /* a size or count is absurd or would overflow */
    MURAL_EUNSUP    =  -7,  /* valid but not supported (e.g. a PLY property type we skip) */
    MURAL_EAGAIN    =  -8,  /* not an error: no progress possible now, call again */
    MURAL_ETIMEDOUT =  -9,  /* a wait ran out */
    MURAL_ECLOSED   = -10,  /* the peer closed the connection */
    MURAL_EAUTH     = -11,  /* authentication failed */
    MURAL_EPROTO    = -12,  /* a peer broke the wire protocol */
    MURAL_ENOENT    = -13,  /* no such thing (file, task, group, scene name) */
    MURAL_EPEER     = -14,  /* a peer task or host died */
    MURAL_ESYS      = -15,  /* some other system call failed (errno is in the message) */
    MURAL_ELIMIT    = -16,  /* a configured limit was reached (connections, tasks, ...) */
    MURAL_ECODES    =  17   /* number of codes, for tables */
};

/* Detail for one failed call.  Caller-owned; zero-initialise or err_clear() it. */
typedef struct mural_error {
    int  code;          /* last code set, 0 if none */
    char msg[384];      /* one line, no trailing newline */
} mural_error;

/* Static, never-NULL text for a code ("malformed input"); unknown codes give "unknown error". */
const char *err_str(int code);

/* Records code and a printf-style message in e (if e is not NULL) and returns code, so a
 * failing function can end with `return err_set(e, MURAL_EFORMAT, "%s:%d: ...", ...)`. */
int err_set(mural_error *e, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Prefixes e->msg with "prefix: " (e.g. a file name added by an outer layer).  e may be NULL. */
void err_prefix(mural_error *e, const char *prefix);

/* Resets e to no error.  e may be NULL. */
void err_clear(mural_error *e);

/* Text for e: its msg if set, else err_str(code).  Never NULL. */
const char *err_text(const mural_error *e, int code);

/* Defensive branches that "cannot happen" (sqlite's ALWAYS/NEVER): in debug builds they
 * assert, in release builds they just evaluate the condition so the branch handles it. */
#ifdef MURAL_DEBUG
#include <assert.h>
#define ALWAYS(x) ((x) ? 1 : (assert(0), 0))
#define NEVER(x)  ((x) ? (assert(0), 1) : 0)
#else
#define ALWAYS(x) (x)
#define NEVER(x)  (x)
#endif

#endif
