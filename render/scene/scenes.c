/* The built-in scenes.  Each starts from scene_default() (core/scene.h) and adds objects. */
#include "render/scene/scenes.h"

#include <stdio.h>
#include <string.h>

static scene_mesh *add_mesh(scene *s, const char *path, mat4 xform, float r, float g, float b,
                            int shading, int cull)
{
    scene_mesh *m = &s->mesh[s->nmeshes++];
    snprintf(m->path, sizeof m->path, "%s", path);
    m->xform = xform;
    m->color[0] = r; m->color[1] = g; m->color[2] = b; m->color[3] = 1.0f;
    m->shading = shading;
    m->cull_back = cull;
    return m;
}

static void scene_mesh_demo(scene *s)
{
    s->background[0] = 0.08f; s->background[1] = 0.09f; s->background[2] = 0.12f;
    s->cam.eye = v3(0.0f, 1.6f, 5.2f);
    s->cam.center = v3(0.0f, 0.1f, 0.0f);
    s->path.frames = 36;
    s->path.start_deg = 0.0f;
    s->path.end_deg = 350.0f;
    s->nlights = 2;
    s->light[1].dir = v3_norm(v3(0.7f, 0.3f, -0.4f));
    s->light[1].color = v3(0.35f, 0.3f, 0.25f);
    add_mesh(s, "builtin:sphere", mat4_mul(mat4_translate(v3(-1.1f, 0.55f, 0.2f)),
                                           mat4_scale(v3(0.6f, 0.6f, 0.6f))),
             0.9f, 0.3f, 0.25f, SHADE_GOURAUD, 1);
    add_mesh(s, "builtin:torus", mat4_mul(mat4_translate(v3(1.0f, 0.6f, 0.0f)),
                                          mat4_mul(mat4_rotate(60.0f, v3(1, 0, 0.3f)),
                                                   mat4_scale(v3(0.6f, 0.6f, 0.6f)))),
             0.3f, 0.55f, 0.95f, SHADE_GOURAUD, 0);
    add_mesh(s, "builtin:cube", mat4_mul(mat4_translate(v3(0.0f, 0.45f, -1.0f)),
                                         mat4_rotate(30.0f, v3(0.2f, 1, 0))),
             0.95f, 0.8f, 0.25f, SHADE_FLAT, 1);
    add_mesh(s, "builtin:terrain", mat4_translate(v3(0.0f, -0.2f, 0.0f)), 1, 1, 1, SHADE_FLAT, 0);
}

static void scene_skewed(scene *s)
{
    add_mesh(s, "builtin:skewed", mat4_identity(), 1, 1, 1, SHADE_GOURAUD, 1);
}

static void scene_sphere(scene *s)
{
    add_mesh(s, "builtin:sphere", mat4_identity(), 0.85f, 0.7f, 0.4f, SHADE_GOURAUD, 1);
}

static void scene_big(scene *s)
{
    s->width = s->height = 1024;
    add_mesh(s, "builtin:big", mat4_identity(), 0.6f, 0.75f, 0.9f, SHADE_GOURAUD, 1);
}

static void scene_vol_demo(scene *s)
{
    s->cam.eye = v3(0.8f, 0.9f, 3.6f);          /* the volume spans [-1,1]^3 */
    s->nvolumes = 1;
    scene_volume *v = &s->vol[0];
    snprintf(v->path, sizeof v->path, "%s", "builtin:blobs");
    /* low values clear, a faint orange shell, bright white cores */
    tf_point pts[5] = { { 0.00f, 0.0f, 0.0f, 0.0f, 0.00f },
                        { 0.20f, 0.9f, 0.4f, 0.1f, 0.00f },
                        { 0.40f, 1.0f, 0.5f, 0.1f, 0.05f },
                        { 0.70f, 1.0f, 0.8f, 0.5f, 0.30f },
                        { 1.00f, 1.0f, 1.0f, 1.0f, 0.80f } };
    tf_from_points(&v->tf, pts, 5, 256, 0.02f);
    v->step = 0.0f;
    v->shade = 1;
}

/* A lit sphere and a torus inside the blobs volume (the volume scene's transfer function,
 * a little thinner so the surfaces show through): the mixed renderer's demo. */
static void scene_mixed(scene *s)
{
    scene_vol_demo(s);
    s->path.frames = 36;
    s->path.end_deg = 350.0f;
    scene_volume *v = &s->vol[0];
    tf_point pts[5] = { { 0.00f, 0.0f, 0.0f, 0.0f, 0.00f },
                        { 0.20f, 0.3f, 0.5f, 1.0f, 0.00f },
                        { 0.40f, 0.4f, 0.6f, 1.0f, 0.03f },
                        { 0.70f, 1.0f, 0.8f, 0.5f, 0.20f },
                        { 1.00f, 1.0f, 1.0f, 1.0f, 0.60f } };
    tf_from_points(&v->tf, pts, 5, 256, 0.02f);
    add_mesh(s, "builtin:sphere", mat4_mul(mat4_translate(v3(-0.35f, -0.1f, 0.2f)),
                                           mat4_scale(v3(0.35f, 0.35f, 0.35f))),
             0.9f, 0.3f, 0.25f, SHADE_GOURAUD, 1);
    add_mesh(s, "builtin:torus", mat4_mul(mat4_translate(v3(0.4f, 0.3f, -0.1f)),
                                          mat4_mul(mat4_rotate(60.0f, v3(1, 0, 0.3f)),
                                                   mat4_scale(v3(0.45f, 0.45f, 0.45f)))),
             0.95f, 0.8f, 0.25f, SHADE_GOURAUD, 0);
}

typedef struct entry { const char *name; void (*fill)(scene *s); } entry;

static const entry table[] = {
    { "mesh", scene_mesh_demo }, { "skewed", scene_skewed }, { "sphere", scene_sphere },
    { "big", scene_big },        { "volume", scene_vol_demo }, { "mixed", scene_mixed },
};

static const char *const names[] = { "mesh", "skewed", "sphere", "big", "volume", "mixed",
                                     NULL };

const char *const *scenes_list(void) { return names; }

int scenes_get(const char *name, scene *out)
{
    for (size_t i = 0; name && i < sizeof table / sizeof table[0]; i++)
        if (strcmp(table[i].name, name) == 0) {
            scene_default(out);
            table[i].fill(out);
            return 0;
        }
    return MURAL_ENOENT;
}

int scenes_is_volume(const scene *s) { return s->nvolumes > 0 && s->nmeshes == 0; }
