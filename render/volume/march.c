/* The fast float marching loops: one specialised instance per sample type and shading
 * option (the trilinear and gradient code of sample_inl.h inlined, no function pointer per
 * sample; pre-integrated ones with shading as a flag), and the generic instance that calls
 * the samplers through the job's function pointers.  The loop itself is march_tmpl.h, the
 * three instances of a sample type march_type.h; every instance gives bit-identical pixels
 * (test_volume_paths). */
#include "render/volume/sample_inl.h"

#include <math.h>

#define VR_NAME march_generic
#define VR_SAMPLE(g, u0, u1, u2) j->sf(g, u0, u1, u2)
#define VR_SAMPLE_IN(g, u0, u1, u2) j->sf(g, u0, u1, u2)
#define VR_GRAD(g, u, out) j->gf(g, u, out)
#define VR_SHADE(j) (j)->shade
#define VR_PREINT(j) (j)->preint
#include "render/volume/march_tmpl.h"
#undef VR_PREINT
#undef VR_NAME
#undef VR_SAMPLE
#undef VR_SAMPLE_IN
#undef VR_GRAD
#undef VR_SHADE

/* The three instances of one sample type (march_type.h): plain, shaded, pre-integrated. */
#define VR_SAMPLE(g, u0, u1, u2) VR_TRI(g, u0, u1, u2)
#define VR_SAMPLE_IN(g, u0, u1, u2) VR_TRI_IN(g, u0, u1, u2)

#define VR_TYPE u8
#include "render/volume/march_type.h"
#undef VR_TYPE

#define VR_TYPE u16
#include "render/volume/march_type.h"
#undef VR_TYPE

#define VR_TYPE f32
#include "render/volume/march_type.h"
#undef VR_TYPE

vr_march_fn vr_march_pick(const vr_job *j)
{
    if (j->generic) return march_generic;
    int sh = j->shade != 0;
    if (j->preint) {
        switch (j->g.type) {
        case VOL_U8: return march_u8_preint;
        case VOL_U16: return march_u16_preint;
        case VOL_F32: return march_f32_preint;
        default: return march_generic;
        }
    }
    switch (j->g.type) {
    case VOL_U8: return sh ? march_u8_shaded : march_u8;
    case VOL_U16: return sh ? march_u16_shaded : march_u16;
    case VOL_F32: return sh ? march_f32_shaded : march_f32;
    default: return march_generic;
    }
}
