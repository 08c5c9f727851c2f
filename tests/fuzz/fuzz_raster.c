/* libFuzzer target for the software rasterizer: the input is a flags byte followed by raw
 * float triangles (9 floats each, any bit pattern: NaN, infinities, 1e38 ...).  Checks, for
 * every input: no crash; depth in [0,1]; a pixel at depth 1.0 is exactly the clear pixel and a
 * drawn one has alpha 255; a tile chosen by the input is bit-identical to the full frame. */
#include "render/raster/raster.h"
#include "render/scene/scenes.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 4) return 0;
    uint8_t flags = data[0], tx = data[1], ty = data[2], tw = data[3];
    data += 4;
    size -= 4;
    size_t ntris = size / 36;
    if (ntris == 0 || ntris > 256) return 0;
    static scene s;
    scenes_get("sphere", &s);
    s.width = 40;
    s.height = 30;
    s.cam.ortho = flags & 1;
    s.cam.ortho_height = 3;
    s.mesh[0].cull_back = (flags >> 1) & 1;
    s.mesh[0].shading = (flags >> 2) & 1 ? SHADE_GOURAUD : SHADE_FLAT;
    mesh m;
    if (mesh_init(&m, 3 * ntris, ntris, 1, 0)) return 0;
    memcpy(m.pos, data, ntris * 36);
    for (size_t i = 0; i < 3 * ntris; i++) {
        m.tri[i] = (uint32_t)i;
    }
    for (size_t i = 0; i < 3 * m.nverts; i++) m.nrm[i] = (i % 3 == 2) ? 1.0f : 0.0f;
    renderer_input in = { &s, &m, NULL, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    raster_opts o = { 8, 64, 0 };
    raster *r;
    mural_error e = { 0 };
    if (raster_create(&in, &o, &r, &e)) { mesh_fini(&m); return 0; }
    img_rect full = { 0, 0, s.width, s.height };
    img_rect t = { tx % s.width, ty % s.height, 1 + tw % 16, 1 + (tw >> 4) };
    if (t.x + t.w > s.width) t.w = s.width - t.x;
    if (t.y + t.h > s.height) t.h = s.height - t.y;
    image a, b;
    if (raster_render(r, &s.cam, s.width, s.height, full, &a, &e)) abort();
    if (raster_render(r, &s.cam, s.width, s.height, t, &b, &e)) abort();
    for (int i = 0; i < s.width * s.height; i++) {
        float d = a.depth[i];
        const uint8_t *p = a.rgba8 + 4 * i;
        if (!(d >= 0.0f && d <= 1.0f)) abort();
        if (d == 1.0f && (p[0] | p[1] | p[2] | p[3])) abort();
        if (d < 1.0f && p[3] != 255) abort();
    }
    for (int y = 0; y < t.h; y++)
        for (int x = 0; x < t.w; x++) {
            size_t ia = (size_t)(y + t.y) * (size_t)s.width + (size_t)(x + t.x);
            size_t ib = (size_t)y * (size_t)t.w + (size_t)x;
            if (memcmp(a.rgba8 + 4 * ia, b.rgba8 + 4 * ib, 4) ||
                memcmp(&a.depth[ia], &b.depth[ib], sizeof(float)))
                abort();
        }
    image_fini(&a);
    image_fini(&b);
    raster_destroy(r);
    mesh_fini(&m);
    return 0;
}
