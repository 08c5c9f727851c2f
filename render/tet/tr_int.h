/* Internal interface between the files of the tetrahedral renderers (render/tet/): the
 * prepared mesh, rays and segments, and the two tables of strategies: integrators (one per
 * file: integ_sample.c, integ_preint.c, integ_ref.c) and traversals (brute.c, lsrc.c). */
#ifndef MURAL_RENDER_TET_TR_INT_H
#define MURAL_RENDER_TET_TR_INT_H

#include <stdint.h>

#include "render/tet/tet.h"
#include "render/volume/vr_internal.h"

typedef struct tr_cell {
    double   n[4][3], h[4];   /* face planes, outward: inside is n . p <= h */
    double   p0[3], s0, g[3]; /* scalar s(p) = s0 + g . (p - p0) */
    float    vmin, vmax;      /* the vertex values' range (interpolation stays inside) */
    int      flat;            /* zero volume: never hit */
} tr_cell;

struct tr_mesh {
    const tetmesh *m;
    tr_cell       *cell;
    uint32_t      *vc_off;    /* nverts + 1 offsets into vc */
    uint32_t      *vc;        /* cells around each vertex */
    double         mean_edge;
    double         reach;     /* largest |coordinate| of any vertex */
};

typedef struct tr_ray {
    double o[3], d[3];        /* origin, unit direction */
    double t0, t1;            /* kept part [t0, t1): near/far and the clip box */
} tr_ray;

typedef struct tr_seg {
    double   t0, t1, s0, s1;
    uint32_t cell;
} tr_seg;

/* What an integrator needs (set up once per render). */
typedef struct tr_ictx {
    const tf1d *tf;
    double      step;         /* TR_SAMPLE lattice; TR_PREINT longest piece (0: none) */
    double      ert;          /* > 1: off */
    double      ref_h, ref_dv;/* TR_REFERENCE piece length and value limits */
    const double *T;          /* TR_PREINT: integral tables, TR_PI_M + 1 entries each: */
    const double *K;          /*   extinction (T) and colour-weighted extinction (K r,g,b) */
} tr_ictx;

#define TR_PI_M 8192          /* intervals of the preintegration tables over [lo, hi] */

/* Integrates n segments sorted by t0 front to back into out (premultiplied RGBA). */
typedef void (*tr_integ_fn)(const tr_ictx *c, const tr_seg *seg, int n, float out[4]);
VR_HIDDEN extern const tr_integ_fn tr_integ_table[3];
VR_HIDDEN void tr_integ_sample(const tr_ictx *c, const tr_seg *seg, int n, float out[4]);
VR_HIDDEN void tr_integ_preint(const tr_ictx *c, const tr_seg *seg, int n, float out[4]);
VR_HIDDEN void tr_integ_ref(const tr_ictx *c, const tr_seg *seg, int n, float out[4]);
/* integ_preint.c: the T and K tables (4 * (TR_PI_M + 1) doubles, T at [4i+3]); NULL: no
 * memory. */
VR_HIDDEN double *tr_preint_tables(const tf1d *tf);

/* One render's job: what every traversal needs. */
typedef struct tr_job {
    const tr_mesh *pm;
    vr_cam         cam;
    img_rect       tile;
    const tr_options *opt;
    tr_ictx        ic;
    tr_integ_fn    integ;
} tr_job;

/* A traversal: fills the tile-sized IMG_RGBAF image out (already allocated and clear). */
typedef struct tr_traversal {
    const char *name;
    int (*render)(const tr_job *j, image *out, tr_stats *st, mural_error *e);
} tr_traversal;
VR_HIDDEN extern const tr_traversal tr_brute, tr_lsrc;

/* cells.c: the ray through window point (wx, wy) (pixel px's centre is px + 0.5 + TR_JX),
 * clipped to near/far and the clip box; 0 if nothing of it is kept. */
VR_HIDDEN int  tr_ray_at(const tr_job *j, double wx, double wy, tr_ray *r);
/* The segment of ray r in cell c, clipped to [r->t0, r->t1): 1 and *s filled, else 0. */
VR_HIDDEN int  tr_cell_seg(const tr_mesh *pm, uint32_t c, const tr_ray *r, tr_seg *s);
/* Sorts n segments by t0 (insertion sort: near-linear on nearly sorted input). */
VR_HIDDEN void tr_seg_sort(tr_seg *s, int n);
/* Integrates and stores one pixel (px, py) of the frame into out. */
VR_HIDDEN void tr_put(const tr_job *j, image *out, int px, int py, const tr_seg *s, int n,
                      tr_stats *st);

#endif
