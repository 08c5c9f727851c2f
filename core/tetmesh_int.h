/* Internal to the tetrahedral-mesh loaders (core/tetmesh_*.c): a bounded reader over a file
 * held in memory, with line and byte offset for messages.  The buffer need not end in NUL:
 * every token is copied into a bounded local buffer before it is converted. */
#ifndef MURAL_CORE_TETMESH_INT_H
#define MURAL_CORE_TETMESH_INT_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"

typedef struct tmrd {
    const uint8_t *b;
    size_t         len, pos;
    long           line;       /* 1-based line of pos */
    const char    *name;
    int            comments;   /* 1: '#' starts a comment running to the end of the line */
    mural_error   *e;
} tmrd;

void tmrd_init(tmrd *r, const uint8_t *b, size_t len, const char *name, int comments,
               mural_error *e);
/* Skips white space (and comments when enabled).  Returns 1 if input remains. */
int  tmrd_skip(tmrd *r);
/* Next white-space separated token into buf (NUL-terminated).  0, MURAL_ETRUNC at the end
 * (message names `what`), MURAL_EFORMAT if longer than cap - 1. */
int  tmrd_word(tmrd *r, char *buf, size_t cap, const char *what);
/* Next token as a finite number / as an integer in [lo, hi]. */
int  tmrd_num(tmrd *r, double *out, const char *what);
int  tmrd_int(tmrd *r, long long lo, long long hi, long long *out, const char *what);
/* Moves past the end of the current line (after its '\n'). */
void tmrd_eol(tmrd *r);
/* Sets e to "NAME:LINE (byte OFF): expected WHAT, got GOT" and returns code. */
int  tmrd_fail(tmrd *r, int code, const char *what, const char *got);
/* Bytes left. */
size_t tmrd_left(const tmrd *r);

#endif
