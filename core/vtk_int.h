/* Internal to the VTK readers (core/vtk.c, core/vti.c, core/vtk_load.c, core/vtk_stream.c). */
#ifndef MURAL_CORE_VTK_INT_H
#define MURAL_CORE_VTK_INT_H

#include "core/vtk.h"

#include <stdio.h>

/* The sample type of a legacy or XML type name; SMP_NONE if unknown. */
sample_type vtk_type_name(const char *s);
/* Checks dims, spacing, origin and the grid's bytes (the wider of stored and loaded sample)
 * and sets o->type.  line: where the grid was given. */
int vtk_check_grid(vtk_info *o, const char *name, unsigned long line, mural_error *e);

/* ---- forward-only byte readers (core/vtk_stream.c) ---- */

typedef struct rd rd;
struct rd {
    int (*read)(rd *r, unsigned char *dst, size_t n);
    int (*skip)(rd *r, unsigned long long n);
};

typedef struct fsrc {   /* the file from an offset, or base64 text there (b64) */
    rd            r;
    FILE         *f;
    long long     off, size;
    int           b64, npend, ipend;
    unsigned char pend[3];
    unsigned long long out;   /* decoded bytes so far (b64) */
    const char   *name;
    mural_error  *e;
} fsrc;

typedef struct zsrc {   /* VTK zlib blocks over another reader */
    rd                  r;
    rd                 *in;
    unsigned long long  nb, bs, last, *cs;
    unsigned long long  pos;          /* decoded position of the next byte to hand out */
    unsigned long long  have;         /* block held in `block`, or nb if none */
    unsigned long long  next_in;      /* block whose compressed bytes come next from `in` */
    unsigned char      *block, *cbuf;
    size_t              cmax;
    const char         *name;
    mural_error        *e;
} zsrc;

/* The file source's and the base64 source's read and skip (skip checks the file size) */
int vtk_f_read(rd *r, unsigned char *dst, size_t n);
int vtk_f_skip(rd *r, unsigned long long n);
int vtk_b_read(rd *r, unsigned char *dst, size_t n);
int vtk_b_skip(rd *r, unsigned long long n);
/* Starts a new base64 chunk: VTK encodes a compressed array's header and its blocks as two
 * runs, each padded on its own. */
void vtk_b64_chunk(fsrc *s);
/* An unsigned header word of nb bytes in the given byte order. */
unsigned long long vtk_word(const unsigned char *p, int nb, int big);
/* Reads VTK's zlib block header from in and checks it against the grid's bytes (total) and
 * the bytes left (avail) before allocating; z then reads the decoded array. */
int vtk_z_open(zsrc *z, rd *in, int hb, int big, unsigned long long total,
               unsigned long long avail, const char *name, mural_error *e);
void vtk_z_close(zsrc *z);   /* accepts a zeroed zsrc */

#endif
