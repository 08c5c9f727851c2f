/* The OSMesa backend (renderer_osmesa in render/renderer.h): the same scene, camera and
 * output format as the software rasterizer, drawn by Mesa's off-screen OpenGL 1.x path.
 *
 * Both backends share render/shade.c, so GL receives the rasterizer's own clip coordinates
 * (identity matrices, glVertex4) and lit colours (GL lighting off): the images differ only
 * in rasterization and depth precision.  Depth is read back as float and rows are flipped to
 * top-down.  Tiles are drawn into a tile-sized buffer with the full-frame viewport shifted by
 * the tile offset, so GL samples the same window positions as for the full frame.
 * Compiled when MURAL_HAVE_OSMESA is 1; otherwise the entry has available = 0 and prepare
 * returns MURAL_EUNSUP. */
#ifndef MURAL_RENDER_OSMESA_H
#define MURAL_RENDER_OSMESA_H

#include <stddef.h>

/* Copies the GL_RENDERER and GL_VERSION strings of a prepared OSMesa state into buf as
 * "RENDERER | VERSION" (after at least one render; "" before).  Returns buf. */
const char *osmesa_driver(const void *state, char *buf, size_t bufsize);

#endif
