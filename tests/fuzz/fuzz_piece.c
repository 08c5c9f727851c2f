/* Fuzz target for the compositing piece decoder (render/compose/piece.c): any input is
 * parsed as a depth piece and as an over piece against a 256 x 256 frame (plain or
 * zlib-compressed, corpus seeds *-zlib); what is accepted must lie inside the frame and
 * survive re-encoding with both codecs, plain and through comp_piece_compress, bit for bit. */
#include "core/image.h"
#include "core/mem.h"
#include "render/compose/compose_int.h"

#include <stdint.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void roundtrip(const image *im, int op)
{
    size_t n = (size_t)im->width * (size_t)im->height;
    img_rect frame = { 0, 0, 256, 256 };
    for (int k = 0; k < 4; k++) {
        int codec = k % 2 ? COMP_WIRE_RAW : COMP_WIRE_RLE;
        void *buf;
        size_t len;
        if (comp_piece_encode(im, image_rect(im), op, codec, &buf, &len)) return;   /* ENOMEM */
        if (k >= 2 && comp_piece_compress(&buf, &len, 1)) {
            mem_free(buf);
            return;
        }
        image back;
        if (comp_piece_decode(buf, len, op, frame, 0, &back, NULL)) __builtin_trap();
        if (back.width != im->width || back.height != im->height || back.x != im->x ||
            back.y != im->y)
            __builtin_trap();
        if ((op == COMP_DEPTH && (memcmp(im->rgba8, back.rgba8, 4 * n) ||
                                  memcmp(im->depth, back.depth, 4 * n))) ||
            (op == COMP_OVER && memcmp(im->rgbaf, back.rgbaf, 16 * n)))
            __builtin_trap();
        image_fini(&back);
        mem_free(buf);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    img_rect frame = { 0, 0, 256, 256 };
    for (int op = COMP_DEPTH; op <= COMP_OVER; op++) {
        image im;
        mural_error e = { 0 };
        if (comp_piece_decode(data, size, op, frame, 1, &im, &e) != 0) {
            if (im.width != 0) __builtin_trap();      /* rejected: nothing handed out */
            continue;
        }
        if (im.width > 0) {
            if (im.x < 0 || im.y < 0 || im.x + im.width > 256 || im.y + im.height > 256)
                __builtin_trap();
            roundtrip(&im, op);
        }
        image_fini(&im);
    }
    return 0;
}
