/* The OSMesa backend (renderer_osmesa in render/renderer.h): the same scene, camera and
 * output format as the software rasterizer, drawn by Mesa's off-screen OpenGL 1.x path.
 *
 * Both backends share render/raster/shade.c, so GL receives the rasterizer's own clip coordinates
 * (identity matrices, glVertex4) and lit colours (GL lighting off): the images differ only
 * in rasterization and depth precision.  Depth is read back as float and rows are flipped to
 * top-down.  Tiles are drawn with the full-frame viewport into a full-frame-sized buffer
 * with the scissor set to the tile (llvmpipe then bins and shades only the tile): a tile-sized
 * buffer with a shifted viewport was tried first and made 31% of tile pixels differ from the
 * full frame in the last bit of depth, the scissor makes them bit-identical.
 * Compiled when MURAL_HAVE_OSMESA is 1; otherwise the entry has available = 0 and prepare
 * returns MURAL_EUNSUP. */
#ifndef MURAL_RENDER_OSMESA_OSMESA_H
#define MURAL_RENDER_OSMESA_OSMESA_H

#include <stddef.h>

/* Copies the GL_RENDERER and GL_VERSION strings of a prepared OSMesa state into buf as
 * "RENDERER | VERSION" (after at least one render; "" before).  state NULL: those of the last
 * state that rendered in this process.  Thread-safe.  Returns buf. */
const char *osmesa_driver(const void *state, char *buf, size_t bufsize);

#endif
