/* Regular-grid volumes, possibly only a sub-box of a larger grid.
 *
 * The full grid has dim[0] x dim[1] x dim[2] samples, x fastest.  A node of a sort-last run
 * holds only samples [lo, hi) on each axis (its share plus ghost layer); data holds those,
 * x fastest within the box.  Sample (i,j,k) of the full grid sits at world position
 * origin + (i*spacing[0], j*spacing[1], k*spacing[2]). */
#ifndef MURAL_CORE_VOLUME_H
#define MURAL_CORE_VOLUME_H

#include <stddef.h>
#include <stdint.h>

#define VOLUME_MAX_DIM    65536
#define VOLUME_MAX_BYTES  (16LL << 30)   /* refuse to allocate more than 16 GiB */

typedef enum vol_type { VOL_U8 = 1, VOL_U16 = 2, VOL_F32 = 3 } vol_type;

typedef struct volume {
    int      dim[3];       /* full grid, samples per axis */
    int      lo[3], hi[3]; /* held box, half-open, 0 <= lo < hi <= dim */
    vol_type type;
    double   spacing[3];   /* world distance between samples, > 0 */
    double   origin[3];    /* world position of full-grid sample (0,0,0) */
    void    *data;         /* (hi-lo) product samples of `type`, x fastest */
} volume;

size_t volume_type_size(vol_type t);      /* 1, 2, 4; 0 if unknown */
/* Allocates data for box [lo,hi) of a grid dim, zeroed.  Errors: MURAL_EINVAL, MURAL_ERANGE
 * (over VOLUME_MAX_*), MURAL_ENOMEM. */
int    volume_init(volume *v, const int dim[3], const int lo[3], const int hi[3], vol_type t);
void   volume_fini(volume *v);            /* accepts a zeroed volume */
size_t volume_bytes(const volume *v);     /* bytes of data held */
/* Sample at full-grid index (i,j,k) as float; the index must lie inside the held box. */
float  volume_get(const volume *v, int i, int j, int k);
void   volume_set(volume *v, int i, int j, int k, float value);

#endif
