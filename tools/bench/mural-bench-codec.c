/* mural-bench-codec: throughput and ratio of the image codecs against baselines measured in
 * the same run (memcpy of the same bytes, zlib level 1 on the same raw bytes).
 *
 * Two 1024x1024 RGBA8 images: "sparse", about 70% background with shaded shapes the way a
 * renderer leaves them (several disks with radial gradients, a gradient bar, a ring), and
 * "dense", every pixel active with random colour.  Throughput is MB/s of raw image bytes
 * (4 MiB per image) for both encoding and decoding; ratio is raw / encoded.  Each figure is
 * the best of REPS repetitions, each repetition long enough to time (the machine is shared).
 * Usage: mural-bench-codec [reps]  (default 7).  Not a test: it never fails on a slow figure. */
#include "core/clock.h"
#include "tools/lib/benchtime.h"
#include "core/image.h"
#include "core/mem.h"
#include "core/rle.h"
#include "core/zstage.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define W 1024
#define H 1024
#define RAW ((size_t)W * H * 4)

static int reps = 7;
static volatile uint8_t sink;


static void put(image *im, int x, int y, double r, double g, double b)
{
    uint8_t *p = im->rgba8 + 4 * ((size_t)y * W + (size_t)x);
    p[0] = (uint8_t)(255 * r); p[1] = (uint8_t)(255 * g); p[2] = (uint8_t)(255 * b); p[3] = 255;
}

static void disk(image *im, double cx, double cy, double rad, double r, double g, double b)
{
    for (int y = (int)(cy - rad); y <= (int)(cy + rad); y++)
        for (int x = (int)(cx - rad); x <= (int)(cx + rad); x++) {
            if (x < 0 || y < 0 || x >= W || y >= H) continue;
            double d = hypot(x + 0.5 - cx, y + 0.5 - cy) / rad;
            if (d > 1) continue;
            double s = 0.35 + 0.65 * (1 - d * d);
            put(im, x, y, r * s, g * s, b * s);
        }
}

static void make_sparse(image *im)
{
    disk(im, 300, 280, 165, 0.9, 0.5, 0.2);
    disk(im, 700, 620, 195, 0.2, 0.6, 0.9);
    disk(im, 820, 200, 80, 0.7, 0.9, 0.3);
    disk(im, 200, 800, 100, 0.9, 0.9, 0.9);
    for (int y = 930; y < 990; y++)                          /* a horizontal gradient bar */
        for (int x = 60; x < 960; x++) put(im, x, y, x / 1024.0, 0.3, 1 - x / 1024.0);
    for (int y = 0; y < H; y++)                              /* a thin ring */
        for (int x = 0; x < W; x++) {
            double d = hypot(x - 512.0, y - 512.0);
            if (d > 470 && d < 474) put(im, x, y, 1, 1, 0.2);
        }
}

static void make_dense(image *im)
{
    for (size_t i = 0; i < (size_t)W * H; i++) {
        uint32_t v = bench_rand();
        uint8_t *p = im->rgba8 + 4 * i;
        p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = 255;
    }
}

/* One codec's buffers: src is the raw image, out its encoding (len bytes), back a decode. */
typedef struct ctx {
    const image *im;
    image       *dst;
    uint8_t     *src, *out, *back;
    size_t       cap, len;
} ctx;

static void do_memcpy(void *p)    { ctx *c = p; memcpy(c->out, c->src, RAW); sink ^= c->out[RAW / 3]; }
static void do_encode(void *p)
{
    ctx *c = p;
    if (rle_encode(c->im, RLE_RGBA8, c->out, c->cap, &c->len, NULL)) abort();
}
static void do_decode(void *p)
{
    ctx *c = p;
    if (rle_decode_into(c->dst, c->out, c->len, 0, NULL)) abort();
}
static void do_zlib1(void *p)
{
    ctx *c = p;
    if (zstage_encode(c->src, RAW, 1, c->out, c->cap, &c->len, NULL)) abort();
}
static void do_unzlib(void *p)
{
    ctx *c = p;
    size_t n;
    if (zstage_decode(c->out, c->len, c->back, RAW, &n, NULL)) abort();
}
static void do_bytes(void *p)
{
    ctx *c = p;
    if (rle_bytes_encode(c->src, RAW, c->out, c->cap, &c->len)) abort();
}
static void do_unbytes(void *p)
{
    ctx *c = p;
    size_t n;
    if (rle_bytes_decode(c->out, c->len, c->back, RAW, &n, NULL)) abort();
}

static double mbs(double sec) { return (double)RAW / sec / 1e6; }

/* The other two formats on the sparse image: depth and float planes derived from it. */
typedef struct fctx { image *im, *dst; int format; uint8_t *out; size_t cap, len; } fctx;
static void do_fenc(void *p)
{
    fctx *c = p;
    if (rle_encode(c->im, c->format, c->out, c->cap, &c->len, NULL)) abort();
}
static void do_fdec(void *p)
{
    fctx *c = p;
    if (rle_decode_into(c->dst, c->out, c->len, 0, NULL)) abort();
}

static void run_format(const image *src, int format, const char *label)
{
    size_t n = (size_t)W * H, ps = rle_pixel_size(format), bound;
    image im, dst;
    if (image_init(&im, W, H, rle_format_planes(format)) ||
        image_init(&dst, W, H, rle_format_planes(format)))
        abort();
    for (size_t i = 0; i < n; i++) {
        const uint8_t *p = src->rgba8 + 4 * i;
        if (!(p[0] | p[1] | p[2] | p[3])) continue;
        if (im.rgba8) memcpy(im.rgba8 + 4 * i, p, 4);
        if (im.depth) im.depth[i] = 0.25f + p[0] / 512.0f;
        if (im.rgbaf)
            for (int k = 0; k < 4; k++) im.rgbaf[4 * i + k] = p[k] / 255.0f * p[3] / 255.0f;
    }
    rle_bound(format, W, H, &bound);
    fctx c = { &im, &dst, format, mem_alloc(bound), bound, 0 };
    if (!c.out) abort();
    do_fenc(&c);
    bench_job jobs[2] = { { do_fenc, &c, 0 }, { do_fdec, &c, 0 } };
    bench_best_times(jobs, 2, reps);
    double te = jobs[0].best, td = jobs[1].best;
    double raw = (double)(n * ps);
    printf("  %-22s %12.0f %12.0f %9.2f   (raw %zu bytes/pixel)\n", label, raw / te / 1e6,
           raw / td / 1e6, raw / (double)c.len, ps);
    mem_free(c.out);
    image_fini(&im);
    image_fini(&dst);
}

static void run(const char *name, image *im)
{
    size_t n = (size_t)W * H, bg = 0;
    for (size_t i = 0; i < n; i++) bg += !(im->rgba8[4 * i] | im->rgba8[4 * i + 1] |
                                           im->rgba8[4 * i + 2] | im->rgba8[4 * i + 3]);
    image dst;
    if (image_init(&dst, W, H, IMG_RGBA8)) abort();
    size_t bound;
    rle_bound(RLE_RGBA8, W, H, &bound);
    ctx cm = { im, NULL, im->rgba8, mem_alloc(RAW), NULL, RAW, 0 };
    ctx cr = { im, &dst, im->rgba8, mem_alloc(bound), NULL, bound, 0 };
    ctx cz = { im, NULL, im->rgba8, mem_alloc(zstage_bound(RAW)), mem_alloc(RAW), zstage_bound(RAW), 0 };
    ctx cb = { im, NULL, im->rgba8, mem_alloc(rle_bytes_bound(RAW)), mem_alloc(RAW),
               rle_bytes_bound(RAW), 0 };
    if (!cm.out || !cr.out || !cz.out || !cz.back || !cb.out || !cb.back) abort();
    do_encode(&cr); do_zlib1(&cz); do_bytes(&cb);     /* outputs the decoders start from */
    bench_job jobs[7] = { { do_memcpy, &cm, 0 }, { do_encode, &cr, 0 }, { do_decode, &cr, 0 },
                    { do_zlib1, &cz, 0 },  { do_unzlib, &cz, 0 }, { do_bytes, &cb, 0 },
                    { do_unbytes, &cb, 0 } };
    bench_best_times(jobs, 7, reps);
    double t_mem = jobs[0].best, t_enc = jobs[1].best, t_dec = jobs[2].best, t_z1 = jobs[3].best,
           t_unz = jobs[4].best, t_b = jobs[5].best, t_unb = jobs[6].best;
    size_t rle_len = cr.len, z_len = cz.len, b_len = cb.len;
    if (memcmp(dst.rgba8, im->rgba8, RAW) || memcmp(cz.back, im->rgba8, RAW) ||
        memcmp(cb.back, im->rgba8, RAW)) {
        fprintf(stderr, "a round trip differs\n");
        exit(1);
    }
    /* zlib on top of the RLE stream, for the ratio only */
    uint8_t *rz = mem_alloc(zstage_bound(rle_len));
    size_t rz_len;
    if (!rz || zstage_encode(cr.out, rle_len, 1, rz, zstage_bound(rle_len), &rz_len, NULL)) abort();

    printf("\n%s image: 1024x1024 RGBA8, %.1f%% background, best of %d\n", name,
           100.0 * (double)bg / (double)n, reps);
    printf("  %-22s %12s %12s %9s\n", "codec", "encode MB/s", "decode MB/s", "ratio");
    printf("  %-22s %12.0f %12s %9s\n", "memcpy (baseline)", mbs(t_mem), "-", "1.00");
    printf("  %-22s %12.0f %12.0f %9.2f\n", "active-pixel RLE", mbs(t_enc), mbs(t_dec),
           (double)RAW / (double)rle_len);
    printf("  %-22s %12s %12s %9.2f\n", "active RLE + zlib 1", "-", "-", (double)RAW / (double)rz_len);
    printf("  %-22s %12.0f %12.0f %9.2f\n", "zlib level 1 (raw)", mbs(t_z1), mbs(t_unz),
           (double)RAW / (double)z_len);
    printf("  %-22s %12.0f %12.0f %9.2f\n", "byte RLE (PackBits)", mbs(t_b), mbs(t_unb),
           (double)RAW / (double)b_len);
    if (bg) {
        run_format(im, RLE_RGBA8_DEPTH, "active RLE RGBA8+depth");
        run_format(im, RLE_RGBAF, "active RLE RGBA float");
    }
    printf("  ratio RLE-encode / memcpy : %6.2fx   (goal on sparse >= 0.5)\n", t_mem / t_enc);
    printf("  ratio RLE-encode / zlib1  : %6.2fx   (goal on sparse >= 10)\n", t_z1 / t_enc);
    mem_free(rz);
    mem_free(cm.out);
    mem_free(cr.out);
    mem_free(cz.out);
    mem_free(cz.back);
    mem_free(cb.out);
    mem_free(cb.back);
    image_fini(&dst);
}

int main(int argc, char **argv)
{
    if (argc > 1) {
        reps = atoi(argv[1]);
        if (reps < 1 || reps > 1000) { fprintf(stderr, "usage: %s [reps 1..1000]\n", argv[0]); return 2; }
    }
    image sparse, dense;
    if (image_init(&sparse, W, H, IMG_RGBA8) || image_init(&dense, W, H, IMG_RGBA8)) {
        fprintf(stderr, "out of memory\n");
        return 1;
    }
    make_sparse(&sparse);
    make_dense(&dense);
    run("sparse", &sparse);
    run("dense", &dense);
    image_fini(&sparse);
    image_fini(&dense);
    return 0;
}
