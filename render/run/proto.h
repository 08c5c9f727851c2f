/* The run layer's messages (all with tag RUN_TAG; the first byte is the type), packed with
 * net/wire.h in network byte order.  Layouts: doc/protocol.md, section "Run messages".  These
 * are internal to render/run/. */
#ifndef MURAL_RENDER_RUN_PROTO_H
#define MURAL_RENDER_RUN_PROTO_H

#include "net/wire.h"
#include "render/run/run.h"

enum {
    M_SETUP = 1,   /* master -> all: params, scene source */
    M_READY = 2,   /* worker -> master: data bytes held, triangles */
    M_ASSIGN = 3,  /* master -> node: frame, n, n x (task, rect) */
    M_LAYOUT = 4,  /* master -> collector: frame, n, n x rect */
    M_PIECE = 5,   /* node -> collector: frame, piece, render cpu, encode cpu, stream */
    M_TDONE = 6,   /* node -> master: frame, task, render cpu, encode cpu, bytes */
    M_GOT = 7,     /* collector -> master: frame, piece */
    M_FRAME = 8,   /* collector -> master: frame, RLE(+zlib) RGBA8 stream */
    M_BAD = 9,     /* collector -> master: frame, piece, sender, reason */
    M_QUIT = 10,   /* master -> all */
    M_ERROR = 11,  /* any -> master: text */
    M_SLDONE = 12, /* sort-last node -> master: frame, render cpu, compose cpu, bytes sent,
                    * data bytes held, pixels rendered */
    M_SLPART = 13, /* master -> sort-last volume node: the kd tree (render/run/sl_part.c) */
    M_SLGO = 14,   /* master -> sort-last nodes: every worker is ready, start the frames */
    M_SLREPART = 15, /* master -> surviving sort-last nodes: epoch, frame, ranks, partition */
    M_SLPING = 16, /* master -> sort-last node: id; a stalled run asks who still answers */
    M_SLPONG = 17  /* sort-last node -> master: the id of the M_SLPING it answers */
};

/* Starts a message of `type` in b (reset first). */
int  proto_begin(wire_buf *b, int type);
/* Sends b to dest with RUN_TAG; fails with b's sticky packing error if any. */
int  proto_send(comm *c, int dest, const wire_buf *b);
/* Sends a message that is only a type byte. */
int  proto_send_type(comm *c, int dest, int type);
/* Sends M_ERROR with the text of e (or err_str(code)). */
void proto_send_error(comm *c, int dest, int code, const mural_error *e);
/* Opens a received message: *type and a reader positioned after it.  MURAL_EPROTO if empty. */
int  proto_open(const void *buf, size_t len, wire_reader *r, int *type);

/* Setup: params and source.  The parsed source's text points into buf. */
int  proto_pack_setup(wire_buf *b, const run_params *p, const run_source *s);
int  proto_unpack_setup(wire_reader *r, run_params *p, run_source *s, mural_error *e);

int  proto_put_rect(wire_buf *b, img_rect r);
int  proto_get_rect(wire_reader *r, img_rect *out, mural_error *e);

/* Encodes a piece image as active-pixel RLE (format from its planes: RGBA8 or RGBAF; depth
 * is dropped), then the zlib stage if level >= 0, appended to b as flags u8 + bytes. */
int  proto_put_image(wire_buf *b, const image *im, int zlib_level, mural_error *e);
/* Decodes what proto_put_image appended (the rest of the reader) into a new image of at
 * most max_pixels pixels.  Errors: MURAL_EFORMAT, MURAL_ETRUNC, MURAL_ERANGE, MURAL_ENOMEM. */
int  proto_get_image(wire_reader *r, long max_pixels, image *out, mural_error *e);

/* Timing tail, appended after a message's fields (readers of the older layout ignore it):
 * u8 n, then n f64 times on the sender's clock_now() (stage boundaries; the last one is the
 * moment of sending, which the master uses to align the sender's clock with its own). */
#define PROTO_TIMES_MAX 16
int  proto_put_times(wire_buf *b, const double *t, int n);
/* Reads a timing tail into t[0..max) (zeros where absent); returns how many came (0 when
 * the message has none or it is malformed). */
int  proto_get_times(wire_reader *r, double *t, int max);

#endif
