/* Volume storage. */
#include "core/volume.h"
#include "core/err.h"
#include "core/mem.h"

#include <string.h>

size_t volume_type_size(vol_type t)
{
    return t == VOL_U8 ? 1 : t == VOL_U16 ? 2 : t == VOL_F32 ? 4 : 0;
}

int volume_init(volume *v, const int dim[3], const int lo[3], const int hi[3], vol_type t)
{
    memset(v, 0, sizeof *v);
    size_t es = volume_type_size(t);
    if (!es) return MURAL_EINVAL;
    long long n = (long long)es;
    for (int a = 0; a < 3; a++) {
        if (dim[a] < 1 || dim[a] > VOLUME_MAX_DIM) return MURAL_ERANGE;
        if (lo[a] < 0 || hi[a] > dim[a] || lo[a] >= hi[a]) return MURAL_EINVAL;
        n *= hi[a] - lo[a];
        if (n > VOLUME_MAX_BYTES) return MURAL_ERANGE;
    }
    v->data = mem_calloc((size_t)n, 1);
    if (!v->data) return MURAL_ENOMEM;
    for (int a = 0; a < 3; a++) {
        v->dim[a] = dim[a]; v->lo[a] = lo[a]; v->hi[a] = hi[a];
        v->spacing[a] = 1.0; v->origin[a] = 0.0;
    }
    v->type = t;
    return 0;
}

void volume_fini(volume *v)
{
    if (!v) return;
    mem_free(v->data);
    memset(v, 0, sizeof *v);
}

size_t volume_bytes(const volume *v)
{
    if (!v->data) return 0;
    return volume_type_size(v->type) * (size_t)(v->hi[0] - v->lo[0]) *
           (size_t)(v->hi[1] - v->lo[1]) * (size_t)(v->hi[2] - v->lo[2]);
}

static size_t vindex(const volume *v, int i, int j, int k)
{
    size_t nx = (size_t)(v->hi[0] - v->lo[0]), ny = (size_t)(v->hi[1] - v->lo[1]);
    return ((size_t)(k - v->lo[2]) * ny + (size_t)(j - v->lo[1])) * nx + (size_t)(i - v->lo[0]);
}

float volume_get(const volume *v, int i, int j, int k)
{
    size_t ix = vindex(v, i, j, k);
    switch (v->type) {
    case VOL_U8: return ((const uint8_t *)v->data)[ix];
    case VOL_U16: return ((const uint16_t *)v->data)[ix];
    case VOL_F32: return ((const float *)v->data)[ix];
    }
    return 0.0f;
}

void volume_set(volume *v, int i, int j, int k, float value)
{
    size_t ix = vindex(v, i, j, k);
    switch (v->type) {
    case VOL_U8: ((uint8_t *)v->data)[ix] = (uint8_t)value; break;
    case VOL_U16: ((uint16_t *)v->data)[ix] = (uint16_t)value; break;
    case VOL_F32: ((float *)v->data)[ix] = value; break;
    }
}
