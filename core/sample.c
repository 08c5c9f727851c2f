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

static void swap_bytes(unsigned char *p, size_t es)
{
    for (size_t a = 0, b = es - 1; a < b; a++, b--) {
        unsigned char t = p[a];
        p[a] = p[b];
        p[b] = t;
    }
}

static float f64_to_float(double x)
{
    if (x > FLT_MAX) return INFINITY;     /* a C cast would be undefined */
    if (x < -FLT_MAX) return -INFINITY;
    return (float)x;                      /* NaN stays NaN */
}

/* One loop per type, so the conversion runs at memory speed (int16 CT volumes are common).
 * Widening types go back to front, so no stored sample is overwritten before it is read;
 * double narrows front to back. */
#define WIDEN(T)                                                                          \
    for (size_t i = n; i-- > 0;) {                                                        \
        unsigned char b[sizeof(T)];                                                       \
        memcpy(b, p + i * sizeof(T), sizeof(T));                                          \
        if (swap) swap_bytes(b, sizeof(T));                                               \
        T x;                                                                              \
        memcpy(&x, b, sizeof(T));                                                         \
        float f = (float)x;                                                               \
        memcpy(p + i * 4, &f, 4);                                                         \
    }

void sample_convert(void *buf, size_t n, sample_type t, int big_endian)
{
    if (!valid(t) || n == 0) return;
    unsigned char *p = buf;
    const size_t es = info[t].size;
    const int swap = es > 1 && (big_endian != 0) != host_big();
    switch (t) {
    case SMP_U8: return;
    case SMP_U16:
    case SMP_F32:   /* kept as stored: byte order only */
        if (swap)
            for (size_t i = 0; i < n; i++) swap_bytes(p + i * es, es);
        return;
    case SMP_I8: WIDEN(int8_t) return;
    case SMP_I16: WIDEN(int16_t) return;
    case SMP_U32: WIDEN(uint32_t) return;
    case SMP_I32: WIDEN(int32_t) return;
    case SMP_F64:
        for (size_t i = 0; i < n; i++) {
            unsigned char b[8];
            memcpy(b, p + i * 8, 8);
            if (swap) swap_bytes(b, 8);
            double x;
            memcpy(&x, b, 8);
            float f = f64_to_float(x);
            memcpy(p + i * 4, &f, 4);
        }
        return;
    default: return;
    }
}
