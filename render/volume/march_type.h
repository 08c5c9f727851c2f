/* The marching instances of one sample type, included by march.c with VR_TYPE set to u8,
 * u16 or f32: march_T (plain), march_T_shaded and march_T_preint (shading a flag), each an
 * instance of march_tmpl.h over vr_tri_T_f / vr_tri_T_in / vr_grad_T of sample_inl.h.  No
 * include guard: it is meant to be included once per type. */
#define VR_CAT_(a, b) a##b
#define VR_CAT(a, b) VR_CAT_(a, b)
#define VR_TRI VR_CAT(VR_CAT(vr_tri_, VR_TYPE), _f)
#define VR_TRI_IN VR_CAT(VR_CAT(vr_tri_, VR_TYPE), _in)
#define VR_GRAD(g, u, out) VR_CAT(vr_grad_, VR_TYPE)(g, u, out)

#define VR_NAME VR_CAT(march_, VR_TYPE)
#define VR_SHADE(j) 0
#define VR_PREINT(j) 0
#include "render/volume/march_tmpl.h"
#undef VR_NAME
#undef VR_SHADE

#define VR_NAME VR_CAT(VR_CAT(march_, VR_TYPE), _shaded)
#define VR_SHADE(j) 1
#include "render/volume/march_tmpl.h"
#undef VR_NAME
#undef VR_SHADE
#undef VR_PREINT

#define VR_NAME VR_CAT(VR_CAT(march_, VR_TYPE), _preint)
#define VR_SHADE(j) (j)->shade
#define VR_PREINT(j) 1
#include "render/volume/march_tmpl.h"
#undef VR_NAME
#undef VR_SHADE
#undef VR_PREINT

#undef VR_TRI
#undef VR_TRI_IN
#undef VR_GRAD
#undef VR_CAT
#undef VR_CAT_
