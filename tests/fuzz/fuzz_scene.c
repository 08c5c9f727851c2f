/* libFuzzer target for scene parsing: any byte string must give 0 or a negative MURAL_E*
 * code, never a crash; on success the scene must satisfy the documented invariants (image
 * size allowed, counts within limits, a usable camera, at least one frame, unit lights). */
#include "core/image.h"
#include "core/scene.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The documented invariants of a parsed scene; abort() when one fails. */
static void check(const scene *s)
{
    if (image_check_size(s->width, s->height) != 0 || camera_check(&s->cam) != 0) abort();
    if (s->nmeshes < 0 || s->nmeshes > SCENE_MAX_MESHES || s->nvolumes < 0 ||
        s->nvolumes > SCENE_MAX_VOLUMES || s->nlights < 0 || s->nlights > SCENE_MAX_LIGHTS)
        abort();
    if (s->path.frames < 1) abort();
    for (int i = 0; i < s->nlights; i++)
        if (fabsf(v3_len(s->light[i].dir) - 1.0f) > 1e-3f) abort();
    for (int i = 0; i < s->nvolumes; i++)
        if (s->vol[i].tf.n < 2 || !(s->vol[i].tf.hi > s->vol[i].tf.lo)) abort();
    camera c = scene_camera(s, s->path.frames - 1);
    (void)c;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static scene s;
    mural_error e = { 0 };
    int r = scene_parse((const char *)data, size, "fuzz.scene", &s, &e);
    if (r > 0 || r < -MURAL_ECODES) abort();
    if (r != 0) {
        if (strncmp(e.msg, "fuzz.scene", 10) != 0) abort();
        return 0;
    }
    check(&s);
    /* the same lines again after the scene, as the command line's scene lines are applied */
    r = scene_apply(&s, (const char *)data, size, "opt", &e);
    if (r > 0 || r < -MURAL_ECODES) abort();
    if (r == 0) check(&s);
    else if (strncmp(e.msg, "opt", 3) != 0) abort();
    return 0;
}
