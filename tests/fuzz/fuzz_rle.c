/* Fuzz target for the RLE decoders: the active-pixel RLE (whole-image decode, decode over a
 * fixed frame, the run iterator), the byte RLE and the zlib stage (whose output is fed to
 * the active-pixel decoder again).  Anything the decoder accepts must re-encode and decode
 * to the same pixels; a mismatch traps.  Sizes are capped so that a stream declaring a huge
 * all-background image is refused instead of allocating gigabytes. */
#include "core/image.h"
#include "core/mem.h"
#include "core/rle.h"
#include "core/zstage.h"

#include <stdint.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAX_PIXELS (1L << 18)

static void check_reencode(const image *im, int format)
{
    size_t bound, len;
    if (rle_bound(format, im->width, im->height, &bound)) __builtin_trap();
    uint8_t *buf = mem_alloc(bound);
    if (!buf) return;
    if (rle_encode(im, format, buf, bound, &len, NULL)) __builtin_trap();
    image back;
    if (rle_decode(buf, len, MAX_PIXELS, &back, NULL)) __builtin_trap();
    size_t n = (size_t)im->width * (size_t)im->height;
    if ((im->rgba8 && memcmp(im->rgba8, back.rgba8, 4 * n)) ||
        (im->depth && memcmp(im->depth, back.depth, 4 * n)) ||
        (im->rgbaf && memcmp(im->rgbaf, back.rgbaf, 16 * n)))
        __builtin_trap();
    image_fini(&back);
    mem_free(buf);
}

static void active_pixel(const uint8_t *data, size_t size)
{
    image im;
    mural_error e = { 0 };
    if (rle_decode(data, size, MAX_PIXELS, &im, &e) == 0) {
        rle_header h;
        if (rle_header_decode(data, size, &h, NULL) || im.width != h.width || im.height != h.height)
            __builtin_trap();
        check_reencode(&im, h.format);
        image_fini(&im);
    }
    /* over a 64x64 frame at (-8,-8) holding every plane */
    static image frame;
    if (!frame.rgba8 && image_init(&frame, 64, 64, IMG_RGBA8 | IMG_RGBAF | IMG_DEPTH)) return;
    frame.x = frame.y = -8;
    rle_decode_into(&frame, data, size, 0, NULL);
    rle_decode_into(&frame, data, size, RLE_KEEP_BACKGROUND, NULL);
    /* the iterator: touch every stored byte it hands out */
    rle_iter it;
    rle_run run;
    if (rle_iter_init(&it, data, size, NULL) == 0) {
        volatile uint8_t sink = 0;
        size_t ps = rle_pixel_size(it.hdr.format);
        while (rle_iter_next(&it, &run, NULL) == 1)
            if (run.active) sink ^= run.pixels[(size_t)run.active * ps - 1];
        (void)sink;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    active_pixel(data, size);

    static uint8_t out[1 << 17];
    size_t len;
    if (rle_bytes_decode(data, size, out, sizeof out, &len, NULL) == 0) {
        /* re-encode: must fit the bound and decode to the same bytes */
        size_t cap = rle_bytes_bound(len), len2, len3;
        uint8_t *enc = mem_alloc(cap ? cap : 1), *dec = mem_alloc(len ? len : 1);
        if (enc && dec) {
            if (rle_bytes_encode(out, len, enc, cap, &len2)) __builtin_trap();
            if (rle_bytes_decode(enc, len2, dec, len, &len3, NULL) || len3 != len ||
                memcmp(dec, out, len))
                __builtin_trap();
        }
        mem_free(enc);
        mem_free(dec);
    }

    void *z;
    if (zstage_decode_alloc(data, size, 1 << 22, &z, &len, NULL) == 0) {
        active_pixel(z, len);
        mem_free(z);
    }
    return 0;
}
