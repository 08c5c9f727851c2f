/* The one camera model every renderer uses: a look-at eye, a perspective or orthographic
 * projection, near and far planes.  The image size comes with the frame (scene.width/height),
 * the tile with a viewport (core/vmath.h). */
#ifndef MURAL_CORE_CAMERA_H
#define MURAL_CORE_CAMERA_H

#include "core/vmath.h"

typedef struct camera {
    vec3  eye, center, up;
    int   ortho;          /* 0: perspective, 1: orthographic */
    float fovy_deg;       /* perspective: vertical field of view */
    float ortho_height;   /* orthographic: height of the view volume in world units */
    float znear, zfar;    /* 0 < znear < zfar */
} camera;

/* A camera path: frame i of `frames` rotates the eye about `center` around a world axis
 * (0=x, 1=y, 2=z) by start + (end - start) * i / max(frames - 1, 1) degrees.  frames = 1 with
 * start = end is the still camera. */
typedef struct camera_path {
    int   axis;
    float start_deg, end_deg;
    int   frames;
} camera_path;

/* Fills a default camera looking at the origin from +z, 40 degree fov. */
void  camera_default(camera *c);
mat4  camera_view(const camera *c);
mat4  camera_proj(const camera *c, int width, int height);
/* The camera of frame `frame` along path p (frame clamped to [0, frames-1]). */
camera camera_at(const camera *base, const camera_path *p, int frame);
/* Checks fields are finite and sane; 0 or MURAL_EINVAL. */
int   camera_check(const camera *c);

#endif
