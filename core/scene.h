/* The scene: what one frame sequence renders.  Loaded from a small text file (format in
 * doc/scene-format.md) or built in code (render/scene/scenes.c has the built-in scenes).
 *
 * It names meshes and volumes by path (relative paths are relative to the scene file's
 * folder) and does not load them: each node loads what it needs (all of a mesh for
 * sort-first, its share for sort-last), through core/ply.h, core/obj.h, core/nrrd.h. */
#ifndef MURAL_CORE_SCENE_H
#define MURAL_CORE_SCENE_H

#include <stddef.h>

#include "core/camera.h"
#include "core/err.h"
#include "core/tf.h"
#include "core/vmath.h"

#define SCENE_MAX_MESHES  16
#define SCENE_MAX_VOLUMES 4
#define SCENE_MAX_LIGHTS  8
#define SCENE_PATH_MAX    512
#define SCENE_FILE_MAX    (1024 * 1024)   /* larger scene files are refused */

enum { SHADE_FLAT = 0, SHADE_GOURAUD = 1 };

/* scene.fit: what a scene file left to render/scene/fit.h (bits set by scene_parse for the
 * lines it did NOT have).  Without an `eye` line the camera is fitted to the data; the other
 * bits say which of center / near / far it may change too. */
enum { SCENE_FIT_EYE = 1, SCENE_FIT_CENTER = 2, SCENE_FIT_NEAR = 4, SCENE_FIT_FAR = 8 };

typedef struct scene_light {
    vec3  dir;        /* direction TOWARDS the light, world space, unit length */
    vec3  color;      /* intensity per channel */
} scene_light;

typedef struct scene_mesh {
    char  path[SCENE_PATH_MAX];   /* .ply or .obj; or "builtin:NAME" for generated meshes */
    mat4  xform;                  /* model -> world */
    float color[4];               /* straight RGBA used when the mesh has no vertex colours */
    int   shading;                /* SHADE_FLAT or SHADE_GOURAUD */
    int   cull_back;              /* 1: drop back faces */
} scene_mesh;

typedef struct scene_volume {
    char  path[SCENE_PATH_MAX];   /* .nrrd or .nhdr; or "builtin:NAME" */
    tf1d  tf;
    float step;                   /* sample distance in world units; 0 = half the min spacing */
    float step_auto_db;           /* > 0 ("step auto DB"): the renderer picks the largest step
                                     whose estimated PSNR is at least this; step is ignored */
    int   shade;                  /* 1: gradient (Lambert) shading */
    float ert;                    /* early ray termination threshold in (0, 1]; 1 = off;
                                     0 = the renderer's default */
    int   skip;                   /* 1 (default): empty-space skipping */
    int   brick;                  /* brick side of the skipping grid: 4, 8, 16, 32; 0 = 16 */
    int   reference;              /* 1: the double-precision reference mode */
    int   preint;                 /* 1: pre-integrated transfer function */
    int   nearest;                /* 1 ("sample nearest"): nearest-neighbour sampling;
                                     0 ("sample linear", the default): trilinear */
    int   tet;                    /* 1: a tetrahedral mesh (`tetmesh PATH`: .vtk, .node or
                                     .ele; core/tetmesh.h), not a regular grid */
} scene_volume;

typedef struct scene {
    int          width, height;         /* output image size */
    float        background[4];         /* straight RGBA in [0,1] */
    camera       cam;
    camera_path  path;                  /* frames >= 1 */
    float        ambient;               /* ambient light intensity, 0..1 */
    int          nlights;
    scene_light  light[SCENE_MAX_LIGHTS];
    int          nmeshes;
    scene_mesh   mesh[SCENE_MAX_MESHES];
    int          nvolumes;
    scene_volume vol[SCENE_MAX_VOLUMES];
    char         dir[SCENE_PATH_MAX];   /* folder of the scene file ("" for built-in) */
    int          fit;                   /* SCENE_FIT_* bits; 0 (scene_default, built-in
                                           scenes, a file with an `eye` line): the camera is
                                           used as it is */
    vec3         view_dir;              /* `view DX DY DZ`: direction a fitted camera looks
                                           along, unit length; default (0, 0, -1) */
    int          aa;                    /* supersampling: aa x aa samples per pixel, box
                                           filtered (render/scene/job.h); 0 or 1 = off */
} scene;

/* Fills defaults: 512x512, black opaque background, default camera, one frame, ambient 0.2,
 * one white light from the viewer's upper left, no meshes or volumes, fit 0, view_dir
 * (0,0,-1), aa 1. */
void scene_default(scene *s);
/* Parses scene text; `name` is used in messages ("NAME:LINE: ...").  Errors:
 * MURAL_EFORMAT (with line and what was expected), MURAL_ERANGE, MURAL_EINVAL. */
int  scene_parse(const char *text, size_t len, const char *name, scene *out, mural_error *e);
/* Parses more lines into the finished scene *s as if they followed its last line: property
 * lines apply to its last volume if it has one, else to its last mesh; `tf` points given
 * for that volume replace its transfer function (it needs two or more: the scene's own
 * points are not kept), without them its table stays.  The lines are numbered from 1 in
 * messages ("NAME:LINE: ...").  Errors as scene_parse; on an error *s may be half changed. */
int  scene_apply(scene *s, const char *text, size_t len, const char *name, mural_error *e);
/* Applies one volume property line (a speed knob: "step S", "step auto DB", "ert T",
 * "brick N", "skip on|off", "reference on|off", "preint on|off", "shade on|off",
 * "sample nearest|linear") to every volume of s, as if
 * written under each `volume` line; `name` is used in messages.  Errors as scene_parse; on
 * an error the volumes before the failing one are already changed. */
int  scene_volume_set(scene *s, const char *line, const char *name, mural_error *e);
/* Reads and parses a file; sets out->dir.  Errors as scene_parse plus MURAL_EIO. */
int  scene_load(const char *path, scene *out, mural_error *e);
/* Resolves a path named in the scene against s->dir into buf. 0 or MURAL_ERANGE. */
int  scene_resolve(const scene *s, const char *path, char *buf, size_t bufsize);
/* Camera of frame i. */
camera scene_camera(const scene *s, int frame);

#endif
