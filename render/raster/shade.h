/* Per-vertex work shared by the mesh renderers (software rasterizer and OSMesa): model ->
 * clip transform and lighting, so both backends start from bit-identical clip coordinates and
 * colours and differ only in how they rasterize.
 *
 * Lighting model (the simplest the scene asks for): directional lights, Lambert plus ambient,
 *     rgb = base.rgb * (ambient + sum_l max(0, n . l.dir) * l.color), clamped to [0,1],
 * with n the unit world-space normal (model normals through the inverse transpose of the model
 * matrix).  base is the vertex colour when the mesh has colours, else the scene mesh colour.
 * Gouraud shading lights each vertex with its normal (computed area-weighted when the mesh has
 * none); flat shading lights each triangle with its geometric normal (counter-clockwise front,
 * as OpenGL) and the mean of its vertices' base colours.  Alpha is carried but the mesh
 * renderers draw opaque surfaces. */
#ifndef MURAL_RENDER_RASTER_SHADE_H
#define MURAL_RENDER_RASTER_SHADE_H

#include <stddef.h>

#include "core/err.h"
#include "core/mesh.h"
#include "core/scene.h"

typedef struct shade_mesh {
    const scene_mesh *sm;      /* the scene's entry */
    const mesh       *m;       /* the loaded mesh */
    const float      *nrm;     /* vertex normals (the mesh's or own_nrm), NULL for flat */
    float            *own_nrm; /* computed normals owned here, or NULL */
    mat4              model;   /* sm->xform */
    mat4              normal;  /* inverse transpose of model (directions only) */
} shade_mesh;

typedef struct shade_set {
    const scene *scn;
    int          n;
    shade_mesh   mesh[SCENE_MAX_MESHES];
} shade_set;

/* Prepares the meshes of s (meshes[i] for s->mesh[i]): checks every triangle index is in range
 * (positions may be anything, NaN included: the renderers drop such triangles), computes
 * normals for Gouraud meshes that have none, inverts the model matrices.  Keeps pointers to
 * s and meshes.  Errors: MURAL_EFORMAT (bad index, singular model matrix), MURAL_EINVAL,
 * MURAL_ENOMEM; *out is left finalisable either way. */
int  shade_init(shade_set *out, const scene *s, const mesh *meshes, mural_error *e);
void shade_fini(shade_set *ss);                  /* accepts a zeroed set */

/* Vertices [v0, v1) of mesh mi: clip = viewproj * model * pos into clip[4*v], and colour
 * into col[4*v] (lit for Gouraud, base colour for flat).  Thread-safe for disjoint ranges. */
void shade_vertices(const shade_set *ss, int mi, mat4 viewproj, size_t v0, size_t v1,
                    float *clip, float *col);
/* Lit flat colour of triangle t of mesh mi into out[4]. */
void shade_face(const shade_set *ss, int mi, size_t t, float out[4]);
/* Lambert + ambient of base colour with world normal n (need not be unit) into out[4]. */
void shade_light(const scene *s, vec3 n, const float base[4], float out[4]);

#endif
