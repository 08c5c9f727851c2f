/* Vertex transform and Lambert lighting shared by the mesh renderers.  Plain float code in a
 * fixed order: two renderers (or two tiles) calling it get the same bits. */
#include "render/raster/shade.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

static float clamp01(float v) { return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f; }

void shade_light(const scene *s, vec3 n, const float base[4], float out[4])
{
    n = v3_norm(n);
    float amb = s->ambient;
    vec3 k = v3(amb, amb, amb);
    for (int i = 0; i < s->nlights && i < SCENE_MAX_LIGHTS; i++) {
        float d = v3_dot(n, s->light[i].dir);
        if (d > 0.0f) k = v3_add(k, v3_scale(s->light[i].color, d));
    }
    out[0] = clamp01(base[0] * k.x);
    out[1] = clamp01(base[1] * k.y);
    out[2] = clamp01(base[2] * k.z);
    out[3] = clamp01(base[3]);
}

static void base_color(const shade_mesh *sm, size_t v, float out[4])
{
    if (sm->m->col) {
        for (int k = 0; k < 4; k++) out[k] = sm->m->col[4 * v + k] / 255.0f;
    } else {
        for (int k = 0; k < 4; k++) out[k] = clamp01(sm->sm->color[k]);
    }
}

int shade_init(shade_set *out, const scene *s, const mesh *meshes, mural_error *e)
{
    memset(out, 0, sizeof *out);
    out->scn = s;
    if (!s || s->nmeshes < 0 || s->nmeshes > SCENE_MAX_MESHES)
        return err_set(e, MURAL_EINVAL, "shade: bad scene");
    if (s->nmeshes > 0 && !meshes) return err_set(e, MURAL_EINVAL, "shade: meshes not loaded");
    for (int i = 0; i < s->nmeshes; i++) {
        shade_mesh *sm = &out->mesh[i];
        const mesh *m = &meshes[i];
        out->n = i + 1;
        sm->sm = &s->mesh[i];
        sm->m = m;
        if (m->nverts > MESH_MAX_VERTS || m->ntris > MESH_MAX_TRIS)
            return err_set(e, MURAL_ERANGE, "mesh %d: too large", i);
        if ((m->nverts && !m->pos) || (m->ntris && !m->tri))
            return err_set(e, MURAL_EINVAL, "mesh %d: missing arrays", i);
        for (size_t t = 0; t < 3 * m->ntris; t++)
            if (m->tri[t] >= m->nverts)
                return err_set(e, MURAL_EFORMAT, "mesh %d: triangle %zu: vertex index %u >= %zu",
                               i, t / 3, (unsigned)m->tri[t], m->nverts);
        sm->model = sm->sm->xform;
        mat4 inv;
        if (mat4_invert(sm->model, &inv))
            return err_set(e, MURAL_EFORMAT, "mesh %d: model matrix is singular", i);
        sm->normal = mat4_transpose(inv);
        if (sm->sm->shading == SHADE_GOURAUD) {
            if (m->nrm) {
                sm->nrm = m->nrm;
            } else {
                /* mesh_compute_normals works on a mesh; borrow the arrays of a shallow copy */
                mesh tmp = *m;
                tmp.nrm = NULL;
                if (mesh_compute_normals(&tmp)) return err_set(e, MURAL_ENOMEM, "normals");
                sm->own_nrm = tmp.nrm;
                sm->nrm = tmp.nrm;
            }
        }
    }
    return 0;
}

void shade_fini(shade_set *ss)
{
    if (!ss) return;
    for (int i = 0; i < ss->n && i < SCENE_MAX_MESHES; i++) mem_free(ss->mesh[i].own_nrm);
    memset(ss, 0, sizeof *ss);
}

void shade_vertices(const shade_set *ss, int mi, mat4 viewproj, size_t v0, size_t v1,
                    float *clip, float *col)
{
    const shade_mesh *sm = &ss->mesh[mi];
    mat4 mvp = mat4_mul(viewproj, sm->model);
    const float *p = sm->m->pos;
    for (size_t v = v0; v < v1; v++) {
        vec4 c = mat4_mul_v4(mvp, v4(p[3 * v], p[3 * v + 1], p[3 * v + 2], 1.0f));
        clip[4 * v] = c.x;
        clip[4 * v + 1] = c.y;
        clip[4 * v + 2] = c.z;
        clip[4 * v + 3] = c.w;
        float base[4];
        base_color(sm, v, base);
        if (sm->nrm) {
            vec3 n = mat4_mul_dir(sm->normal, v3(sm->nrm[3 * v], sm->nrm[3 * v + 1],
                                                 sm->nrm[3 * v + 2]));
            shade_light(ss->scn, n, base, col + 4 * v);
        } else {
            memcpy(col + 4 * v, base, sizeof base);
        }
    }
}

void shade_face(const shade_set *ss, int mi, size_t t, float out[4])
{
    const shade_mesh *sm = &ss->mesh[mi];
    const uint32_t *ix = sm->m->tri + 3 * t;
    const float *p = sm->m->pos;
    vec3 a = v3(p[3 * ix[0]], p[3 * ix[0] + 1], p[3 * ix[0] + 2]);
    vec3 b = v3(p[3 * ix[1]], p[3 * ix[1] + 1], p[3 * ix[1] + 2]);
    vec3 c = v3(p[3 * ix[2]], p[3 * ix[2] + 1], p[3 * ix[2] + 2]);
    vec3 n = mat4_mul_dir(sm->normal, v3_cross(v3_sub(b, a), v3_sub(c, a)));
    float base[4] = { 0, 0, 0, 0 };
    for (int k = 0; k < 3; k++) {
        float bc[4];
        base_color(sm, ix[k], bc);
        for (int j = 0; j < 4; j++) base[j] += bc[j];
    }
    for (int j = 0; j < 4; j++) base[j] /= 3.0f;
    shade_light(ss->scn, n, base, out);
}
