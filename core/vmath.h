/* Small linear algebra for rendering: vec3/vec4, column-major 4x4 matrices (OpenGL layout:
 * element (row r, column c) is m[c*4 + r], vectors are columns, p' = M p), the camera
 * matrices, viewports and axis-aligned boxes.  All float; value types, no allocation.
 *
 * Conventions used by every renderer (doc/conventions.md):
 *  - right-handed eye space, the camera looks down -z;
 *  - clip space as OpenGL: -w <= x,y,z <= w;
 *  - window depth = (z_ndc + 1) / 2 in [0,1]; 1.0 is the far plane and the clear value;
 *  - pixel (px, py) covers [px, px+1) x [py, py+1) in window coordinates, its centre is
 *    (px + 0.5, py + 0.5); row 0 is the TOP row of the image (window y is flipped once, in
 *    the viewport transform, so images are stored top-down like PNG). */
#ifndef MURAL_CORE_VMATH_H
#define MURAL_CORE_VMATH_H

typedef struct vec3 { float x, y, z; } vec3;
typedef struct vec4 { float x, y, z, w; } vec4;
typedef struct mat4 { float m[16]; } mat4;      /* column-major */
typedef struct box3 { vec3 lo, hi; } box3;      /* empty when lo > hi on any axis */

vec3  v3(float x, float y, float z);
vec3  v3_add(vec3 a, vec3 b);
vec3  v3_sub(vec3 a, vec3 b);
vec3  v3_scale(vec3 a, float s);
vec3  v3_mul(vec3 a, vec3 b);                   /* component-wise */
float v3_dot(vec3 a, vec3 b);
vec3  v3_cross(vec3 a, vec3 b);
float v3_len(vec3 a);
vec3  v3_norm(vec3 a);                          /* zero vector stays zero */
vec3  v3_min(vec3 a, vec3 b);
vec3  v3_max(vec3 a, vec3 b);
float v3_get(vec3 a, int axis);                 /* axis 0,1,2 */
void  v3_set(vec3 *a, int axis, float v);
vec4  v4(float x, float y, float z, float w);

mat4  mat4_identity(void);
mat4  mat4_mul(mat4 a, mat4 b);                 /* a * b */
vec4  mat4_mul_v4(mat4 a, vec4 v);
vec3  mat4_mul_point(mat4 a, vec3 p);           /* w = 1, then divided by w' */
vec3  mat4_mul_dir(mat4 a, vec3 d);             /* w = 0 */
mat4  mat4_transpose(mat4 a);
int   mat4_invert(mat4 a, mat4 *out);           /* 0, or MURAL_EINVAL if singular */
mat4  mat4_translate(vec3 t);
mat4  mat4_scale(vec3 s);
mat4  mat4_rotate(float angle_deg, vec3 axis);  /* right-handed, axis need not be unit */
mat4  mat4_look_at(vec3 eye, vec3 center, vec3 up);
/* fovy in degrees, aspect = width / height, 0 < znear < zfar. */
mat4  mat4_perspective(float fovy_deg, float aspect, float znear, float zfar);
mat4  mat4_ortho(float left, float right, float bottom, float top, float znear, float zfar);

/* Viewport of a W x H frame: NDC (x,y,z) -> window (x in [0,W), y in [0,H) top-down,
 * depth in [0,1]).  A sub-viewport is the same transform followed by a shift so that the
 * tile whose top-left pixel is (x0,y0) lands at (0,0): the pixels of a tile are then computed
 * from exactly the same window coordinates as in the full frame, which is what makes tiles
 * bit-identical to the full frame. */
typedef struct viewport { int width, height; int x0, y0; } viewport;
vec3  viewport_apply(const viewport *vp, vec3 ndc);   /* window coords relative to the tile */

box3  box3_empty(void);
box3  box3_add(box3 b, vec3 p);
box3  box3_union(box3 a, box3 b);
int   box3_is_empty(box3 b);
vec3  box3_center(box3 b);
box3  box3_transform(box3 b, mat4 m);  /* bounds of the 8 transformed corners */
vec3  box3_corner(box3 b, int i);      /* i in 0..7, bit k picks hi on axis k */

#endif
