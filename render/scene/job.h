/* A render job: one node's renderer with the data it draws loaded and prepared.  This is
 * what mural-render, the sort-first nodes and the sort-last nodes share: pick the renderer,
 * load the scene's data (all of it, or a sort-last node's share), start the thread pool,
 * prepare, then render tiles of frames; and the one way a finished frame becomes output
 * pixels (job_finish), so every path writes exactly the same bytes.
 *
 * A job is used by one thread at a time. */
#ifndef MURAL_RENDER_SCENE_JOB_H
#define MURAL_RENDER_SCENE_JOB_H

#include <stddef.h>

#include "core/err.h"
#include "core/image.h"
#include "core/mesh.h"
#include "core/scene.h"
#include "render/partition/partition.h"
#include "render/renderer.h"

typedef struct job job;

typedef struct job_opts {
    const char *renderer;  /* "raster", "osmesa", "volume", "mixed"; NULL: volume for
                            * scenes with a volume and no mesh, mixed for scenes with both,
                            * raster otherwise */
    int         threads;   /* threads inside the node; 0 = one per core */
    /* Sort-last share of a volume scene: sample box [box_lo, box_hi) of volume 0 (the node
     * loads it plus the ghost layer, and renders only it).  has_box 0 = whole volume. */
    int         has_box;
    int         box_lo[3], box_hi[3];
    /* Sort-last share of a mesh scene, loaded already (render/scene/meshshare.h): s->nmeshes
     * meshes in an array from mem_alloc; job_open takes them over (frees them with the job,
     * or at once when it fails).  NULL = load the scene's meshes whole. */
    mesh       *meshes;
    /* Sort-last share of a mixed scene (renderer "mixed", doc/sort-last.md "Mixed scenes"):
     * the world region mesh fragments are clipped to (renderer_input.has_clip), and
     * no_volume = 1 when the share has no volume content (no volume is loaded; the surfaces
     * are drawn alone). */
    int         has_clip;
    double      clip_lo[3], clip_hi[3];
    int         no_volume;
    /* Sort-last share of a tetrahedral scene (doc/irregular.md): the kd tree of
     * tr_partition over the whole mesh and this node's leaf.  The job loads the mesh, keeps
     * the leaf's share (tr_share: own cells and ghosts), frees the rest, and renders rays
     * clipped to the leaf's region; a sampled scene with `step 0` gets the whole mesh's
     * automatic step, so every box samples the same lattice.  NULL = the whole mesh. */
    const part_tree *tet_tree;
    int         tet_leaf;
} job_opts;

/* Loads and prepares.  s is copied.  Errors: MURAL_ENOENT (unknown renderer), MURAL_EUNSUP
 * (renderer not built or cannot draw the scene), the loaders' codes (message names the
 * file), MURAL_ENOMEM. */
int  job_open(const scene *s, const job_opts *o, job **out, mural_error *e);
void job_close(job *j);                      /* accepts NULL */

/* Renders `tile` (frame coordinates) of frame `frame` of the scene's camera path into *out
 * (caller image_fini()s it), planes job_planes(j).  With scene.aa = n > 1 the tile is rendered
 * at n x n times the resolution (a frame of n width x n height, in bands of rows) and
 * box-filtered (core/aa.h), so a tile's pixels still equal those of the whole frame; aa 1 is
 * the plain render, bit for bit.  Errors: the renderer's; MURAL_ERANGE when the supersampled
 * frame is over the core/image.h limits. */
int  job_render(job *j, int frame, img_rect tile, image *out, mural_error *e);

/* Points the job at scene s, which must name the same data (the same meshes and volumes, by
 * path and folder, in the same order): what a session does between renders.  The loaded data
 * is kept; s is copied; when anything but the camera, its path, the image size and the
 * background changed (a transfer function, lights, volume knobs, mesh colours), the renderer
 * is prepared again over the same data (bricks re-classified, nothing read from disk).
 * OUT: *reprepared (may be NULL) 1 if it was.  Errors: MURAL_EINVAL (other data: use a new
 * job), the renderer's prepare (the job is then unusable: close it). */
int  job_retarget(job *j, const scene *s, int *reprepared, mural_error *e);
/* 1 if scenes a and b name the same data (job_retarget's condition). */
int  job_same_data(const scene *a, const scene *b);

const scene    *job_scene(const job *j);
const renderer *job_renderer(const job *j);
unsigned        job_planes(const job *j);     /* IMG_RGBA8|IMG_DEPTH or IMG_RGBAF */
size_t          job_data_bytes(const job *j); /* bytes of scene data the node holds (NULL: 0) */
size_t          job_triangles(const job *j);  /* triangles held (meshes; NULL: 0) */
/* The meshes held (job_nmeshes of them), for cost estimates. */
int             job_nmeshes(const job *j);
const mesh     *job_meshes(const job *j);

/* Turns a full frame in renderer planes into the output RGBA8 image *out (new; caller
 * image_fini()s it): RGBA8 planes are flattened over the scene background, premultiplied
 * float is converted over it.  raw = 1 keeps straight RGBA with a transparent background.
 * Errors: MURAL_EINVAL, MURAL_ENOMEM. */
int  job_finish(const scene *s, const image *in, int raw, image *out, mural_error *e);
/* job_finish that may take over in's pixels instead of copying them (RGBA8 frames: the plane
 * is flattened in place and moved to *out); *in is finalised either way. */
int  job_finish_move(const scene *s, image *in, int raw, image *out, mural_error *e);

/* 1 if every pixel of the finished RGBA8 frame im (job_finish's output with the same raw)
 * is the background an uncovered pixel becomes: an empty frame (nothing of the data in view,
 * or a transfer function that makes all of it transparent).  0 otherwise, or if im has no
 * RGBA8 plane. */
int  job_frame_empty(const scene *s, int raw, const image *im);
/* Loads the tetrahedral mesh of s->vol[i] (a `tetmesh PATH` line), the path resolved
 * against the scene's folder.  Errors: tetmesh_load's. */
int  job_load_tet(const scene *s, int i, tetmesh *out, mural_error *e);

/* The default renderer name for a scene (see job_opts.renderer). */
const char *job_default_renderer(const scene *s);

#endif
