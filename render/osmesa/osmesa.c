/* OSMesa renderer entry.  The GL state is created in prepare() and made current on the
 * calling thread in each render(), so a state may move between threads (one at a time).
 * Flat-shaded meshes are drawn as unshared vertices carrying the face colour (GL's flat
 * shading would take the provoking vertex's colour), in bounded batches. */
#include "render/osmesa/osmesa.h"
#include "render/renderer.h"
#include "render/raster/shade.h"
#include "core/mem.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#if MURAL_HAVE_OSMESA
/* The driver string of the last context that rendered in this process, for osmesa_driver(NULL) */
static pthread_mutex_t driver_lock = PTHREAD_MUTEX_INITIALIZER;
static char last_driver[256];

#include <GL/osmesa.h>
#include <GL/gl.h>

#define FLAT_BATCH 65536

typedef struct gl_state {
    renderer_input in;
    shade_set      ss;
    OSMesaContext  ctx;
    uint8_t       *buf;
    size_t         bufcap;
    float         *clip, *col, *tmp;
    size_t         vcap, tmpcap;
    char           driver[256];
} gl_state;

static void gl_destroy(void *state)
{
    gl_state *g = state;
    if (!g) return;
    if (g->ctx) {
        if (OSMesaGetCurrentContext() == g->ctx) OSMesaMakeCurrent(NULL, NULL, 0, 0, 0);
        OSMesaDestroyContext(g->ctx);
    }
    shade_fini(&g->ss);
    mem_free(g->buf);
    mem_free(g->clip);
    mem_free(g->col);
    mem_free(g->tmp);
    mem_free(g);
}

static int gl_prepare(const renderer_input *in, void **state, mural_error *e)
{
    *state = NULL;
    if (!in || !in->scn) return err_set(e, MURAL_EINVAL, "osmesa: no scene");
    gl_state *g = mem_calloc(1, sizeof *g);
    if (!g) return err_set(e, MURAL_ENOMEM, "osmesa: out of memory");
    g->in = *in;
    int rc = shade_init(&g->ss, in->scn, in->meshes, e);
    if (rc) { gl_destroy(g); return rc; }
    g->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!g->ctx) { gl_destroy(g); return err_set(e, MURAL_EUNSUP, "osmesa: no context"); }
    *state = g;
    return 0;
}

static int grow(float **p, size_t *cap, size_t n)
{
    if (n <= *cap) return 0;
    float *np = mem_realloc(*p, n * sizeof *np);
    if (!np) return MURAL_ENOMEM;
    *p = np;
    *cap = n;
    return 0;
}

static int finite_tri(const float *clip, const uint32_t *ix)
{
    for (int k = 0; k < 3; k++)
        for (int q = 0; q < 4; q++)
            if (!isfinite(clip[4 * (size_t)ix[k] + (size_t)q])) return 0;
    return 1;
}

static int draw_mesh(gl_state *g, int mi, mat4 viewproj)
{
    const shade_mesh *sm = &g->ss.mesh[mi];
    const mesh *m = sm->m;
    size_t vcap = g->vcap;
    if (grow(&g->clip, &vcap, 4 * m->nverts)) return MURAL_ENOMEM;
    vcap = g->vcap;
    if (grow(&g->col, &vcap, 4 * m->nverts)) return MURAL_ENOMEM;
    g->vcap = vcap;
    shade_vertices(&g->ss, mi, viewproj, 0, m->nverts, g->clip, g->col);
    if (sm->sm->cull_back) {
        glEnable(GL_CULL_FACE);
        glCullFace(GL_BACK);
        glFrontFace(GL_CCW);
    } else {
        glDisable(GL_CULL_FACE);
    }
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_COLOR_ARRAY);
    if (sm->sm->shading == SHADE_GOURAUD) {
        for (size_t v = 0; v < m->nverts; v++) g->col[4 * v + 3] = 1.0f;
        glShadeModel(GL_SMOOTH);
        glVertexPointer(4, GL_FLOAT, 0, g->clip);
        glColorPointer(4, GL_FLOAT, 0, g->col);
        /* drop triangles with non-finite coordinates, as the rasterizer does */
        size_t t0 = 0;
        for (size_t t = 0; t <= m->ntris; t++) {
            if (t < m->ntris && finite_tri(g->clip, m->tri + 3 * t) && t - t0 < (1u << 24))
                continue;
            if (t > t0)
                glDrawElements(GL_TRIANGLES, (GLsizei)(3 * (t - t0)), GL_UNSIGNED_INT,
                               m->tri + 3 * t0);
            t0 = t < m->ntris && finite_tri(g->clip, m->tri + 3 * t) ? t : t + 1;
        }
    } else {
        glShadeModel(GL_FLAT);
        if (grow(&g->tmp, &g->tmpcap, (size_t)FLAT_BATCH * 3 * 8)) return MURAL_ENOMEM;
        float *vp = g->tmp, *cp = g->tmp + (size_t)FLAT_BATCH * 3 * 4;
        glVertexPointer(4, GL_FLOAT, 0, vp);
        glColorPointer(4, GL_FLOAT, 0, cp);
        size_t n = 0;
        for (size_t t = 0; t < m->ntris; t++) {
            const uint32_t *ix = m->tri + 3 * t;
            if (finite_tri(g->clip, ix)) {
                float fc[4];
                shade_face(&g->ss, mi, t, fc);
                fc[3] = 1.0f;
                for (int k = 0; k < 3; k++) {
                    memcpy(vp + 4 * (3 * n + (size_t)k), g->clip + 4 * (size_t)ix[k], 16);
                    memcpy(cp + 4 * (3 * n + (size_t)k), fc, 16);
                }
                n++;
            }
            if (n == FLAT_BATCH || (t + 1 == m->ntris && n > 0)) {
                glDrawArrays(GL_TRIANGLES, 0, (GLsizei)(3 * n));
                n = 0;
            }
        }
    }
    glDisableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_COLOR_ARRAY);
    return 0;
}

static int gl_render(void *state, const camera *cam, int width, int height, img_rect tile,
                     image *out, mural_error *e)
{
    gl_state *g = state;
    memset(out, 0, sizeof *out);
    int rc;   /* arguments checked by renderer_render */
    GLint maxw = 0, maxh = 0;
    OSMesaGetIntegerv(OSMESA_MAX_WIDTH, &maxw);
    OSMesaGetIntegerv(OSMESA_MAX_HEIGHT, &maxh);
    if ((maxw > 0 && tile.w > maxw) || (maxh > 0 && tile.h > maxh))
        return err_set(e, MURAL_EUNSUP, "osmesa: tile %dx%d over the %dx%d limit", tile.w,
                       tile.h, maxw, maxh);
    size_t n = (size_t)tile.w * (size_t)tile.h;
    size_t nf = (size_t)width * (size_t)height;
    if ((maxw > 0 && width > maxw) || (maxh > 0 && height > maxh))
        return err_set(e, MURAL_EUNSUP, "osmesa: frame %dx%d over the %dx%d limit", width,
                       height, maxw, maxh);
    if (nf * 4 > g->bufcap) {
        mem_free(g->buf);
        g->buf = mem_alloc(nf * 4);
        g->bufcap = g->buf ? nf * 4 : 0;
        if (!g->buf) return err_set(e, MURAL_ENOMEM, "osmesa: out of memory");
    }
    if (!OSMesaMakeCurrent(g->ctx, g->buf, GL_UNSIGNED_BYTE, width, height))
        return err_set(e, MURAL_EUNSUP, "osmesa: cannot bind a %dx%d buffer", width, height);
    GLint vmax[2] = { 0, 0 };
    glGetIntegerv(GL_MAX_VIEWPORT_DIMS, vmax);
    if (width > vmax[0] || height > vmax[1])
        return err_set(e, MURAL_EUNSUP, "osmesa: frame %dx%d over the viewport limit %dx%d",
                       width, height, vmax[0], vmax[1]);
    if (!g->driver[0]) {
        const char *rs = (const char *)glGetString(GL_RENDERER);
        const char *vs = (const char *)glGetString(GL_VERSION);
        snprintf(g->driver, sizeof g->driver, "%s | %s", rs ? rs : "?", vs ? vs : "?");
        pthread_mutex_lock(&driver_lock);
        memcpy(last_driver, g->driver, sizeof last_driver);
        pthread_mutex_unlock(&driver_lock);
    }
    rc = image_init(out, tile.w, tile.h, IMG_RGBA8 | IMG_DEPTH);
    if (rc) return err_set(e, rc, "osmesa: cannot allocate a %dx%d tile", tile.w, tile.h);
    out->x = tile.x;
    out->y = tile.y;
    /* GL's window y points up: the tile's bottom row is frame row y + h - 1, at GL y
     * height - (y + h).  The full-frame viewport with a scissor to the tile (rather than a
     * tile-sized buffer and a shifted viewport, which moves every vertex by an integer and
     * lets llvmpipe's depth planes round differently in the last bit) keeps tiles
     * bit-identical to the full frame; llvmpipe bins only inside the scissor. */
    int gy = height - tile.y - tile.h;
    glViewport(0, 0, width, height);
    glEnable(GL_SCISSOR_TEST);
    glScissor(tile.x, gy, tile.w, tile.h);
    glDepthRange(0.0, 1.0);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glDisable(GL_LIGHTING);
    glDisable(GL_DITHER);
    glDisable(GL_BLEND);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glClearColor(0, 0, 0, 0);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    mat4 viewproj = mat4_mul(camera_proj(cam, width, height), camera_view(cam));
    for (int mi = 0; mi < g->ss.n; mi++)
        if (draw_mesh(g, mi, viewproj)) {
            image_fini(out);
            return err_set(e, MURAL_ENOMEM, "osmesa: out of memory");
        }
    glFinish();
    size_t tcap = g->tmpcap;
    if (grow(&g->tmp, &tcap, n)) {
        image_fini(out);
        return err_set(e, MURAL_ENOMEM, "osmesa: out of memory");
    }
    g->tmpcap = tcap;
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(tile.x, gy, tile.w, tile.h, GL_DEPTH_COMPONENT, GL_FLOAT, g->tmp);
    for (int row = 0; row < tile.h; row++) {
        size_t src = (size_t)(tile.h - 1 - row) * (size_t)tile.w, dst = (size_t)row * (size_t)tile.w;
        size_t fsrc = (size_t)(gy + tile.h - 1 - row) * (size_t)width + (size_t)tile.x;
        memcpy(out->rgba8 + 4 * dst, g->buf + 4 * fsrc, (size_t)tile.w * 4);
        memcpy(out->depth + dst, g->tmp + src, (size_t)tile.w * sizeof(float));
    }
    for (size_t i = 0; i < n; i++)       /* keep the clear pixel exact */
        if (out->depth[i] >= 1.0f) {
            out->depth[i] = 1.0f;
            memset(out->rgba8 + 4 * i, 0, 4);
        }
    return 0;
}

const char *osmesa_driver(const void *state, char *buf, size_t bufsize)
{
    const gl_state *g = state;
    if (g) {
        snprintf(buf, bufsize, "%s", g->driver);
    } else {
        pthread_mutex_lock(&driver_lock);
        snprintf(buf, bufsize, "%s", last_driver);
        pthread_mutex_unlock(&driver_lock);
    }
    return buf;
}

const renderer renderer_osmesa = {
    "osmesa", IMG_RGBA8 | IMG_DEPTH, 1, "Mesa off-screen OpenGL (OSMesa), same inputs",
    gl_prepare, gl_render, gl_destroy
};

#else /* !MURAL_HAVE_OSMESA */

static int gl_prepare(const renderer_input *in, void **state, mural_error *e)
{
    (void)in;
    *state = NULL;
    return err_set(e, MURAL_EUNSUP, "osmesa: not built (OSMesa was not found at build time)");
}

static int gl_render(void *state, const camera *cam, int width, int height, img_rect tile,
                     image *out, mural_error *e)
{
    (void)state; (void)cam; (void)width; (void)height; (void)tile;
    memset(out, 0, sizeof *out);
    return err_set(e, MURAL_EUNSUP, "osmesa: not built");
}

static void gl_destroy(void *state) { (void)state; }

const char *osmesa_driver(const void *state, char *buf, size_t bufsize)
{
    (void)state;
    snprintf(buf, bufsize, "%s", "");
    return buf;
}

const renderer renderer_osmesa = {
    "osmesa", IMG_RGBA8 | IMG_DEPTH, 0, "Mesa off-screen OpenGL (not built)",
    gl_prepare, gl_render, gl_destroy
};

#endif
