/* Internal interface between the files of the volume ray caster (the .c files of render/volume/):
 * sampling, bricks, rays and the two marching loops (fast float and double reference).
 * Nothing here is part of the public API (render/volume/volume.h). */
#ifndef MURAL_RENDER_VOLUME_VR_INTERNAL_H
#define MURAL_RENDER_VOLUME_VR_INTERNAL_H

#include "render/volume/volume.h"

#if defined(__GNUC__)
#define VR_HIDDEN __attribute__((visibility("hidden")))
#else
#define VR_HIDDEN
/* entry.c: renderer_volume's render() for a state from its prepare(), with the opaque
 * depth zlim (tile-sized window depth, NULL: none) limiting every ray (mixed.c). */
VR_HIDDEN int vr_entry_render(void *state, const camera *cam, int width, int height,
                              img_rect tile, const float *zlim, image *out, mural_error *e);

#endif

#define VR_TAB_N 4096            /* entries of the step-corrected transfer table */
#define VR_PI_N 256              /* entries per side of the pre-integrated table */
#define VR_BRICK_DEFAULT 16      /* cells per brick side (doc/volume.md: 16 beat 8 on the liver) */

/* A read-only view of the samples a volume holds, with its geometry in float and double. */
typedef struct vr_grid {
    const void *data;
    vol_type    type;
    int         dim[3];          /* full grid */
    int         hlo[3], hhi[3];  /* held samples */
    long        sy, sz;          /* strides of j and k in samples */
    long        stride[3];       /* 1, sy, sz */
    long        off[3];          /* offset of the +1 neighbour per axis; 0 on an axis
                                    holding a single sample layer */
    double      org[3], sp[3], inv[3];
    float       orgf[3], invf[3];
    float       maxu[3];         /* dim - 1, the largest voxel coordinate */
} vr_grid;

typedef float  (*vr_sample_f)(const vr_grid *g, float u, float v, float w);
typedef double (*vr_sample_d)(const vr_grid *g, double u, double v, double w);

/* sample.c: value at voxel coordinates (u,v,w) (clamped to the grid, cell clamped to the
 * held box), one function per sample type. */
VR_HIDDEN void        vr_grid_init(vr_grid *g, const volume *v);
VR_HIDDEN vr_sample_f vr_sampler_f(vol_type t);
VR_HIDDEN vr_sample_d vr_sampler_d(vol_type t);
/* The nearest sample to (u,v,w) (coordinates clamped to the grid, rounded half up, the
 * index clamped to the held box), per sample type. */
VR_HIDDEN vr_sample_f vr_nearest_f(vol_type t);
VR_HIDDEN vr_sample_d vr_nearest_d(vol_type t);
/* World-space gradient by central differences half a voxel apart (a fused float version
 * per sample type, falling back to six lookups with s near the held box's edges). */
typedef void (*vr_gradient_fn)(const vr_grid *g, const float u[3], float out[3]);
VR_HIDDEN vr_gradient_fn vr_gradient_f(vol_type t);
VR_HIDDEN void vr_gradient_d(const vr_grid *g, vr_sample_d s, const double u[3], double out[3]);

/* bricks.c */
struct vr_bricks {
    int          b, shift;       /* cells per brick side, log2(b) */
    int          nb[3];          /* bricks per axis */
    int          hlo[3], hhi[3]; /* held box of the volume it was built for */
    const void  *data;           /* ... and its data, to check it is used with that volume */
    float       *mn, *mx;        /* per brick, x fastest */
};
/* Flags per brick: VR_BRICK_EMPTY = transparent under tf widened by `slop` on both ends of
 * each range; else VR_BRICK_INTERIOR when the brick's cells, widened by one on every side,
 * lie inside the held box and below its top sample layer (no sampler clamp can act there),
 * else 0.  *out allocated with mem_alloc (caller frees). */
#define VR_BRICK_EMPTY 1
#define VR_BRICK_INTERIOR 2
VR_HIDDEN int vr_bricks_empty(const vr_bricks *b, const tf1d *tf, float slop,
                              unsigned char **out);

/* rays.c: camera set up once per frame. */
typedef struct vr_cam {
    int    ortho;
    double eye[3], s[3], u[3], f[3];   /* right, up, forward */
    double sx, sy;                      /* half extents of the image plane (at distance 1 for
                                           perspective, world units for ortho) */
    double znear, zfar;
    int    width, height;
} vr_cam;

typedef struct vr_ray {
    double o[3], d[3];           /* origin and unit direction */
    double tnear, tfar;          /* clip range along the ray */
} vr_ray;

VR_HIDDEN void vr_cam_init(vr_cam *c, const vr_view *view);
VR_HIDDEN void vr_cam_ray(const vr_cam *c, int px, int py, vr_ray *r);
/* Ray parameter of window depth `depth` (in [0,1), core/vmath.h) on ray r of camera c: the
 * view depth ze of the projection camera_proj uses (perspective: 2fn / ((f+n) - (2d-1)(f-n));
 * orthographic: n + d (f-n)), over the cosine between the ray and the view direction.  The
 * one conversion the depth limit (vr_options.zlim) and the sort-last fragment clip
 * (mixed.c) share. */
VR_HIDDEN double vr_depth_t(const vr_cam *c, const vr_ray *r, float depth);
/* The ray through window point (wx, wy) (pixel px's centre is px + 0.5). */
VR_HIDDEN void vr_cam_ray_at(const vr_cam *c, double wx, double wy, vr_ray *r);
/* Ray-box slab test in double: [*t0, *t1] inside box [lo,hi]; 0 if missed. */
VR_HIDDEN int  vr_ray_box(const vr_ray *r, const double lo[3], const double hi[3], double *t0,
                          double *t1);

/* What the marching loops need for one render. */
typedef struct vr_job {
    vr_grid              g;
    vr_sample_f          sf;
    vr_sample_d          sd;
    vr_gradient_fn       gf;
    const tf1d          *tf;
    const vr_view       *view;
    vr_cam               cam;
    double               dt;
    float                dtf;
    double               rlo[3], rhi[3];     /* owned region, double */
    float                rlof[3], rhif[3];   /* ... and float */
    float                ert;                /* > 1 when off */
    int                  shade;
    float                ambient;
    const float         *tab;                /* VR_TAB_N x 4 premultiplied, step-corrected */
    float                tab_scale;          /* (VR_TAB_N - 1) / (tf->hi - tf->lo) */
    const vr_bricks     *br;                 /* NULL: no skipping */
    const unsigned char *empty;              /* per brick */
    int                  generic;            /* 1: the function-pointer loop (tests) */
    int                  preint;             /* 1: pre-integrated segments */
    const float         *ptab;               /* VR_PI_N^2 x 4: [front][back] premultiplied */
    float                ptab_scale;         /* (VR_PI_N - 1) / (tf->hi - tf->lo) */
    const float         *zlim;               /* vr_options.zlim, zrect */
    img_rect             zrect;
} vr_job;

/* One pixel's premultiplied RGBA. */
typedef void (*vr_march_fn)(const vr_job *j, const vr_ray *r, float out[4], vr_stats *st);

/* march.c: the fast float loop for the job's sample type and options (a specialised one, or
 * the generic function-pointer loop when j->generic); all give bit-identical pixels. */
VR_HIDDEN vr_march_fn vr_march_pick(const vr_job *j);
/* preint.c: the pre-integrated table of tf for step dt (mem_alloc'ed, caller frees). */
VR_HIDDEN float *vr_preint_table(const tf1d *tf, double dt);
/* reference.c: the double-precision loop. */
VR_HIDDEN void vr_march_ref(const vr_job *j, const vr_ray *r, float out[4], vr_stats *st);

/* lattice.c: one ray's walk through the lattice and the brick grid.  Samples k0..k1 are the
 * ones the ray takes (the lattice rule); sample k sits at voxel coordinates uo + (float)k * ud
 * (one expression for every box and tile).  With skipping on, the walk visits the bricks
 * the ray crosses in order (a 3D DDA in double over the brick grid). */
typedef struct vr_seg {
    long   k0, k1;
    float  uo[3], ud[3];
    int    skip;                 /* walking the brick grid */
    int    bi[3], bs[3];         /* current brick, step per axis (-1, 0, 1) */
    long   bidx;                 /* linear index of the current brick */
    double tmax[3], tdel[3];     /* ray parameter of the next brick face per axis and the
                                    spacing of faces, both in lattice steps (t / step) */
} vr_seg;

/* Sets up *s for ray r; 0 if the ray takes no sample. */
VR_HIDDEN int  vr_seg_begin(const vr_job *j, const vr_ray *r, vr_seg *s);
/* The run of samples k..*kb (kb >= k, kb <= k1) that lies in one brick; returns that
 * brick's flags: VR_BRICK_EMPTY (every sample of the run adds exactly 0), VR_BRICK_INTERIOR
 * (the sampler's clamps are no-ops for the run), or 0.  Without skipping the run is k..k1
 * and the answer 0. */
VR_HIDDEN int  vr_seg_next(const vr_job *j, vr_seg *s, long k, long *kb);
/* Lambert factor per channel for unit-or-zero normal n (shared by both loops). */
VR_HIDDEN void vr_light(const vr_job *j, const double n[3], double out[3]);

/* entry.c: renderer_volume's render() for a state from its prepare(), with the opaque
 * depth zlim (tile-sized window depth, NULL: none) limiting every ray (mixed.c). */
VR_HIDDEN int vr_entry_render(void *state, const camera *cam, int width, int height,
                              img_rect tile, const float *zlim, image *out, mural_error *e);

#endif
