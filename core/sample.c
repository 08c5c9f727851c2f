/* Stored sample types and their conversion at load (core/sample.h). */
#include "core/sample.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

static const struct { size_t size; vol_type vt; const char *name; } info[SMP_COUNT] = {
    [SMP_U8]  = { 1, VOL_U8,  "uint8" },  [SMP_I8]  = { 1, VOL_F32, "int8" },
    [SMP_U16] = { 2, VOL_U16, "uint16" }, [SMP_I16] = { 2, VOL_F32, "int16" },
    [SMP_U32] = { 4, VOL_F32, "uint32" }, [SMP_I32] = { 4, VOL_F32, "int32" },
    [SMP_F32] = { 4, VOL_F32, "float" },  [SMP_F64] = { 8, VOL_F32, "double" },
};

static int valid(sample_type t) { return t > SMP_NONE && t < SMP_COUNT; }

size_t sample_size(sample_type t) { return valid(t) ? info[t].size : 0; }
vol_type sample_vol_type(sample_type t) { return valid(t) ? info[t].vt : (vol_type)0; }
const char *sample_name(sample_type t) { return valid(t) ? info[t].name : "?"; }

static int host_big(void)
{
    const uint16_t one = 1;
    unsigned char b[2];
    memcpy(b, &one, 2);
    return b[0] == 0;
}

/* Sample i of the packed stored array, as its bytes in host order. */
static void get(const unsigned char *buf, size_t i, size_t es, int swap, unsigned char *out)
{
    const unsigned char *p = buf + i * es;
    for (size_t b = 0; b < es; b++) out[b] = swap ? p[es - 1 - b] : p[b];
}

static float to_float(sample_type t, const unsigned char *b)
{
    switch (t) {
    case SMP_I8: { int8_t x; memcpy(&x, b, 1); return (float)x; }
    case SMP_I16: { int16_t x; memcpy(&x, b, 2); return (float)x; }
    case SMP_U32: { uint32_t x; memcpy(&x, b, 4); return (float)x; }
    case SMP_I32: { int32_t x; memcpy(&x, b, 4); return (float)x; }
    case SMP_F32: { float x; memcpy(&x, b, 4); return x; }
    case SMP_F64: {
        double x;
        memcpy(&x, b, 8);
        if (x > FLT_MAX) return INFINITY;     /* a C cast would be undefined */
        if (x < -FLT_MAX) return -INFINITY;
        return (float)x;                                      /* NaN stays NaN */
    }
    default: return 0.0f;
    }
}

void sample_convert(void *buf, size_t n, sample_type t, int big_endian)
{
    if (!valid(t) || n == 0) return;
    unsigned char *p = buf, tmp[8];
    const size_t es = info[t].size;
    const int swap = es > 1 && (big_endian != 0) != host_big();
    if (info[t].vt != VOL_F32 || t == SMP_F32) {   /* kept as stored: byte order only */
        if (!swap) return;
        for (size_t i = 0; i < n; i++) {
            get(p, i, es, 1, tmp);
            memcpy(p + i * es, tmp, es);
        }
        return;
    }
    if (es <= 4) {   /* widening (or same size): back to front so no unread input is overwritten */
        for (size_t i = n; i-- > 0;) {
            get(p, i, es, swap, tmp);
            float f = to_float(t, tmp);
            memcpy(p + i * 4, &f, 4);
        }
        return;
    }
    for (size_t i = 0; i < n; i++) {   /* narrowing (double): front to back */
        get(p, i, es, swap, tmp);
        float f = to_float(t, tmp);
        memcpy(p + i * 4, &f, 4);
    }
}
