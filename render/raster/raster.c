/* The rasterizer's driver: group culling, the vertex stage and its cache, chunked setup and
 * binning, parallel bin filling, and the renderer_raster entry.
 *
 * Cost per call follows the tile: groups of triangles that cannot touch the tile are skipped
 * before anything else (render/raster/cull.c says why that is exact), only the vertex blocks
 * the surviving groups index are shaded, and shaded blocks are kept for the next call while
 * the camera matrices (bit for bit) and the frame size stay the same, as when a node renders
 * several tiles of one frame in a row.  A vertex's shaded value depends only on the camera,
 * the frame size and the data, so reusing it changes no bit.
 *
 * Determinism: work is cut into pieces whose boundaries depend only on the data and options
 * (vertex blocks, chunks of chunk_tris triangles, bins of bin_size pixels), never on the
 * number of threads; each job writes only what its index owns (its blocks' vertices, its
 * chunk's records and bin lists, its bin's pixels), and a bin visits chunks in order and each
 * chunk's list in order, so every pixel sees its triangles in submission order whatever
 * thread ran what.  Memory stays bounded: triangles are processed in batches of BATCH_CHUNKS
 * chunks (set up, then filled), so a 4-million-triangle mesh never has all its records at
 * once. */
#include "render/raster/raster.h"
#include "render/raster/internal.h"
#include "render/raster/shade.h"
#include "core/mem.h"

#include <string.h>

#define BATCH_CHUNKS 64
#define VJOB_BLOCKS  32      /* vertex blocks per vertex job */

typedef struct rchunk {
    rtri   *t;
    size_t  n, cap;
    int    *binoff;       /* nbins + 1 offsets into idx */
    int    *idx;
    size_t  idxcap;
    int     fail;
} rchunk;

/* Per mesh: its groups, its shaded vertices and what this call needs of them. */
typedef struct rmesh {
    rcull     cull;
    float    *clip, *col;      /* per vertex, 4 floats each */
    pvert    *pv;              /* projections ... */
    uint8_t  *oc;              /* ... valid where the outcode is 0 */
    uint32_t *stamp;           /* per vertex block: == raster.gen when shaded for the key */
    uint8_t  *alive;           /* per group, this call: 1 = not culled */
    uint64_t *live;            /* per triangle, a bit: in a group not culled this call */
    rcorner  *corn;            /* per group: the camera's part of the culling test ... */
    uint32_t  corn_gen;        /* ... valid while raster.gen has this value */
    uint32_t *todo;            /* vertex blocks to shade in this call */
} rmesh;

struct raster {
    renderer_input in;
    shade_set      ss;
    raster_opts    o;
    rmesh          rm[SCENE_MAX_MESHES];
    mat4           key_vp;         /* the cached vertices' view-projection ... */
    int            key_w, key_h;   /* ... and frame size */
    uint32_t       gen;            /* 0: nothing cached */
    rchunk         ch[BATCH_CHUNKS];
    int            binoff_cap;      /* nbins + 1 each chunk's binoff holds */
    long          *frag;            /* per bin */
    int            frag_cap;
    raster_stats   st;
    raster_keep_fn keep;            /* fragment filter (raster_set_keep) and its context */
    const void    *keep_ctx;
};

typedef struct job {
    raster       *r;
    rsetup        su;
    int           mi;
    rmesh        *rm;
    size_t        ntodo;
    size_t        t0, t1;          /* triangle range of this batch */
    int           nch;
    image        *out;
    int           nbx, nby, nbins;
    mat4          viewproj;
} job;

static int chunk_emit(void *ctx, const rtri *t)
{
    rchunk *c = ctx;
    if (c->n == c->cap) {
        size_t ncap = c->cap ? 2 * c->cap : 1024;
        rtri *nt = mem_realloc(c->t, ncap * sizeof *nt);
        if (!nt) return MURAL_ENOMEM;
        c->t = nt;
        c->cap = ncap;
    }
    c->t[c->n++] = *t;
    return 0;
}

static void vertex_job(void *arg, int index, int worker)
{
    (void)worker;
    job *j = arg;
    raster *r = j->r;
    rmesh *rm = j->rm;
    size_t nv = r->ss.mesh[j->mi].m->nverts;
    size_t k0 = (size_t)index * VJOB_BLOCKS;
    size_t k1 = k0 + VJOB_BLOCKS < j->ntodo ? k0 + VJOB_BLOCKS : j->ntodo;
    for (size_t k = k0; k < k1; k++) {
        size_t v0 = (size_t)rm->todo[k] * RASTER_VBLOCK;
        size_t v1 = v0 + RASTER_VBLOCK < nv ? v0 + RASTER_VBLOCK : nv;
        shade_vertices(&r->ss, j->mi, j->viewproj, v0, v1, rm->clip, rm->col);
        for (size_t v = v0; v < v1; v++) {
            rvert rv;
            for (int q = 0; q < 4; q++) rv.p[q] = rm->clip[4 * v + (size_t)q];
            for (int q = 0; q < 3; q++) rv.c[q] = rm->col[4 * v + (size_t)q];
            rm->oc[v] = (uint8_t)raster_setup_vert(&j->su, &rv, &rm->pv[v]);
        }
    }
}

/* Index of the lowest set bit of w (w != 0). */
static int lowest_bit(uint64_t w)
{
#if defined(__GNUC__)
    return __builtin_ctzll(w);
#else
    int k = 0;
    while (!(w & 1)) { w >>= 1; k++; }
    return k;
#endif
}

static void setup_job(void *arg, int index, int worker)
{
    (void)worker;
    job *j = arg;
    raster *r = j->r;
    rchunk *c = &r->ch[index];
    const rmesh *rm = j->rm;
    const mesh *m = r->ss.mesh[j->mi].m;
    size_t t0 = j->t0 + (size_t)index * (size_t)r->o.chunk_tris;
    size_t t1 = t0 + (size_t)r->o.chunk_tris < j->t1 ? t0 + (size_t)r->o.chunk_tris : j->t1;
    c->n = 0;
    c->fail = 0;
    /* the triangles of the range whose groups survived, in stored order */
    for (size_t wi = t0 / 64; wi * 64 < t1; wi++) {
      uint64_t w = rm->live[wi];
      if (wi * 64 < t0) w &= ~0ull << (t0 - wi * 64);
      if (wi * 64 + 64 > t1) w &= ~0ull >> (wi * 64 + 64 - t1);
      while (w) {
        size_t t = wi * 64 + (size_t)lowest_bit(w);
        w &= w - 1;
        const uint32_t *ix = m->tri + 3 * t;
        unsigned oc[3] = { rm->oc[ix[0]], rm->oc[ix[1]], rm->oc[ix[2]] };
        if (oc[0] & oc[1] & oc[2]) continue;          /* wholly outside one plane */
        const pvert *pv[3] = { &rm->pv[ix[0]], &rm->pv[ix[1]], &rm->pv[ix[2]] };
        rvert v[3];
        float fc[4];
        if (j->su.flat) shade_face(&r->ss, j->mi, t, fc);
        if (oc[0] | oc[1] | oc[2])
            for (int k = 0; k < 3; k++) {
                for (int q = 0; q < 4; q++) v[k].p[q] = rm->clip[4 * (size_t)ix[k] + (size_t)q];
                for (int q = 0; q < 3; q++) v[k].c[q] = rm->col[4 * (size_t)ix[k] + (size_t)q];
            }
        if (raster_setup_tri(&j->su, oc, pv, v, j->su.flat ? fc : NULL, chunk_emit, c)) {
            c->fail = 1;
            return;
        }
      }
    }
    /* bin: count, prefix-sum, fill (stable, so lists keep submission order) */
    int bs = r->o.bin_size, tx = j->su.tile.x, ty = j->su.tile.y;
    int *off = c->binoff;
    memset(off, 0, (size_t)(j->nbins + 1) * sizeof *off);
    size_t total = 0;
    for (size_t i = 0; i < c->n; i++) {
        const rtri *t = &c->t[i];
        for (int by = (t->by0 - ty) / bs; by <= (t->by1 - ty) / bs; by++)
            for (int bx = (t->bx0 - tx) / bs; bx <= (t->bx1 - tx) / bs; bx++) {
                off[by * j->nbx + bx + 1]++;
                total++;
            }
    }
    if (total > (size_t)0x7fffffff) { c->fail = 1; return; }
    if (total > c->idxcap) {
        int *ni = mem_realloc(c->idx, total * sizeof *ni);
        if (!ni) { c->fail = 1; return; }
        c->idx = ni;
        c->idxcap = total;
    }
    for (int b = 0; b < j->nbins; b++) off[b + 1] += off[b];
    /* off[b] is now the start of bin b; use a moving cursor then restore */
    for (size_t i = 0; i < c->n; i++) {
        const rtri *t = &c->t[i];
        for (int by = (t->by0 - ty) / bs; by <= (t->by1 - ty) / bs; by++)
            for (int bx = (t->bx0 - tx) / bs; bx <= (t->bx1 - tx) / bs; bx++)
                c->idx[off[by * j->nbx + bx]++] = (int)i;
    }
    for (int b = j->nbins; b > 0; b--) off[b] = off[b - 1];
    off[0] = 0;
}

static void fill_job(void *arg, int index, int worker)
{
    (void)worker;
    job *j = arg;
    raster *r = j->r;
    int bs = r->o.bin_size;
    img_rect br = { j->su.tile.x + (index % j->nbx) * bs, j->su.tile.y + (index / j->nbx) * bs,
                    bs, bs };
    br = rect_intersect(br, j->su.tile);
    long frags = 0;
    for (int c = 0; c < j->nch; c++) {
        const rchunk *ch = &r->ch[c];
        for (int k = ch->binoff[index]; k < ch->binoff[index + 1]; k++)
            frags += raster_fill(&ch->t[ch->idx[k]], br, j->out, r->o.count_hits, r->keep,
                                 r->keep_ctx);
    }
    r->frag[index] += frags;
}

int raster_create(const renderer_input *in, const raster_opts *opts, raster **out,
                  mural_error *e)
{
    *out = NULL;
    if (!in || !in->scn) return err_set(e, MURAL_EINVAL, "raster: no scene");
    raster_opts o = { 64, 4096, 0 };
    if (opts) o = *opts;
    if (o.bin_size == 0) o.bin_size = 64;
    if (o.chunk_tris == 0) o.chunk_tris = 4096;
    if (o.bin_size < 8 || o.bin_size > 1024 || o.chunk_tris < 64 || o.chunk_tris > (1 << 20))
        return err_set(e, MURAL_EINVAL, "raster: bad options (bin %d, chunk %d)", o.bin_size,
                       o.chunk_tris);
    raster *r = mem_calloc(1, sizeof *r);
    if (!r) return err_set(e, MURAL_ENOMEM, "raster: out of memory");
    r->in = *in;
    r->o = o;
    int rc = shade_init(&r->ss, in->scn, in->meshes, e);
    if (rc) { raster_destroy(r); return rc; }
    for (int i = 0; i < r->ss.n; i++) {
        const mesh *m = r->ss.mesh[i].m;
        rmesh *rm = &r->rm[i];
        size_t nv = m->nverts ? m->nverts : 1;
        if (raster_cull_build(m, &rm->cull)) goto nomem;
        size_t nb = rm->cull.nblocks ? rm->cull.nblocks : 1;
        rm->clip = mem_alloc_array(nv * 4, sizeof(float));
        rm->col = mem_alloc_array(nv * 4, sizeof(float));
        rm->pv = mem_alloc_array(nv, sizeof *rm->pv);
        rm->oc = mem_alloc(nv);
        rm->stamp = mem_calloc(nb, sizeof *rm->stamp);
        rm->todo = mem_alloc_array(nb, sizeof *rm->todo);
        rm->alive = mem_alloc(rm->cull.ngroups ? rm->cull.ngroups : 1);
        rm->live = mem_calloc(m->ntris / 64 + 1, sizeof *rm->live);
        rm->corn = mem_alloc_array(rm->cull.ngroups ? rm->cull.ngroups : 1, sizeof *rm->corn);
        if (!rm->clip || !rm->col || !rm->pv || !rm->oc || !rm->stamp || !rm->todo || !rm->alive ||
            !rm->live || !rm->corn)
            goto nomem;
    }
    *out = r;
    return 0;
nomem:
    raster_destroy(r);
    return err_set(e, MURAL_ENOMEM, "raster: out of memory");
}

void raster_destroy(raster *r)
{
    if (!r) return;
    for (int i = 0; i < SCENE_MAX_MESHES; i++) {
        rmesh *rm = &r->rm[i];
        raster_cull_fini(&rm->cull);
        mem_free(rm->clip);
        mem_free(rm->col);
        mem_free(rm->pv);
        mem_free(rm->oc);
        mem_free(rm->stamp);
        mem_free(rm->alive);
        mem_free(rm->live);
        mem_free(rm->corn);
        mem_free(rm->todo);
    }
    shade_fini(&r->ss);
    for (int i = 0; i < BATCH_CHUNKS; i++) {
        mem_free(r->ch[i].t);
        mem_free(r->ch[i].binoff);
        mem_free(r->ch[i].idx);
    }
    mem_free(r->frag);
    mem_free(r);
}

void raster_get_stats(const raster *r, raster_stats *out) { *out = r->st; }

static int reserve(raster *r, int nbins)
{
    if (nbins + 1 > r->binoff_cap) {
        for (int i = 0; i < BATCH_CHUNKS; i++) {
            int *nb = mem_realloc(r->ch[i].binoff, (size_t)(nbins + 1) * sizeof *nb);
            if (!nb) return MURAL_ENOMEM;
            r->ch[i].binoff = nb;
        }
        long *nf = mem_realloc(r->frag, (size_t)nbins * sizeof *nf);
        if (!nf) return MURAL_ENOMEM;
        r->frag = nf;
        r->binoff_cap = nbins + 1;
    }
    return 0;
}

int raster_render(raster *r, const camera *cam, int width, int height, img_rect tile,
                  image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    int rc = renderer_check_args(cam, width, height, tile, e);
    if (rc) return rc;
    rc = image_init(out, tile.w, tile.h, IMG_RGBA8 | IMG_DEPTH);
    if (rc) return err_set(e, rc, "raster: cannot allocate a %dx%d tile", tile.w, tile.h);
    out->x = tile.x;
    out->y = tile.y;
    memset(&r->st, 0, sizeof r->st);

    job j;
    memset(&j, 0, sizeof j);
    j.r = r;
    j.out = out;
    j.viewproj = mat4_mul(camera_proj(cam, width, height), camera_view(cam));
    j.su.vp.width = width;
    j.su.vp.height = height;
    j.su.gx = 1.0 + 2.0 * RASTER_GUARD / width;
    j.su.gy = 1.0 + 2.0 * RASTER_GUARD / height;
    j.su.tile = tile;
    int bs = r->o.bin_size;
    j.nbx = (tile.w + bs - 1) / bs;
    j.nby = (tile.h + bs - 1) / bs;
    j.nbins = j.nbx * j.nby;
    if (reserve(r, j.nbins)) {
        image_fini(out);
        return err_set(e, MURAL_ENOMEM, "raster: out of memory");
    }
    memset(r->frag, 0, (size_t)j.nbins * sizeof *r->frag);
    /* the vertex cache: valid while view-projection bits and frame size stay the same */
    if (!r->gen || memcmp(&r->key_vp, &j.viewproj, sizeof j.viewproj) || r->key_w != width ||
        r->key_h != height) {
        if (++r->gen == 0) {                           /* wrapped: forget every stamp */
            for (int i = 0; i < r->ss.n; i++)
                memset(r->rm[i].stamp, 0, r->rm[i].cull.nblocks * sizeof *r->rm[i].stamp);
            for (int i = 0; i < SCENE_MAX_MESHES; i++) r->rm[i].corn_gen = 0;
            r->gen = 1;
        }
        r->key_vp = j.viewproj;
        r->key_w = width;
        r->key_h = height;
    }
    size_t batch = (size_t)r->o.chunk_tris * BATCH_CHUNKS;
    for (int mi = 0; mi < r->ss.n; mi++) {
        const mesh *m = r->ss.mesh[mi].m;
        rmesh *rm = &r->rm[mi];
        if (!m->ntris) continue;
        r->st.tris_in += (double)m->ntris;
        j.mi = mi;
        j.rm = rm;
        j.su.cull_back = r->ss.mesh[mi].sm->cull_back != 0;
        j.su.flat = r->ss.mesh[mi].sm->shading != SHADE_GOURAUD;
        /* cull groups; collect the vertex blocks the survivors need and the cache lacks */
        mat4 mvp = mat4_mul(j.viewproj, r->ss.mesh[mi].model);  /* as shade_vertices */
        size_t live = 0;
        j.ntodo = 0;
        memset(rm->live, 0, (m->ntris / 64 + 1) * sizeof *rm->live);
        if (rm->corn_gen != r->gen) {       /* a new camera: the tile-independent part */
            for (size_t g = 0; g < rm->cull.ngroups; g++)
                raster_cull_prep(&rm->cull.g[g], mvp, &j.su, &rm->corn[g]);
            rm->corn_gen = r->gen;
        }
        for (size_t g = 0; g < rm->cull.ngroups; g++) {
            const rgroup *gr = &rm->cull.g[g];
            rm->alive[g] = (uint8_t)!raster_cull_tile(&rm->corn[g], &j.su);
            if (!rm->alive[g]) continue;
            live += gr->t1 - gr->t0;
            for (size_t k = gr->t0; k < gr->t1; k++) {
                uint32_t t = rm->cull.tri[k];
                rm->live[t / 64] |= 1ull << (t % 64);
            }
            for (size_t k = gr->blk0; k < gr->blk0 + gr->nblk; k++) {
                uint32_t vb = rm->cull.blk[k];
                if (rm->stamp[vb] == r->gen) continue;
                rm->stamp[vb] = r->gen;
                rm->todo[j.ntodo++] = vb;
                size_t v0 = (size_t)vb * RASTER_VBLOCK;
                r->st.verts_shaded += (double)(v0 + RASTER_VBLOCK < m->nverts ? RASTER_VBLOCK
                                                                               : m->nverts - v0);
            }
        }
        r->st.tris_culled += (double)(m->ntris - live);
        if (!live) continue;
        pool_for(r->in.pool, (int)((j.ntodo + VJOB_BLOCKS - 1) / VJOB_BLOCKS), vertex_job, &j);
        for (size_t t0 = 0; t0 < m->ntris; t0 += batch) {
            j.t0 = t0;
            j.t1 = t0 + batch < m->ntris ? t0 + batch : m->ntris;
            int any = 0;
            for (size_t wi = t0 / 64; wi <= (j.t1 - 1) / 64 && !any; wi++) any = rm->live[wi] != 0;
            if (!any) continue;
            j.nch = (int)((j.t1 - t0 + (size_t)r->o.chunk_tris - 1) / (size_t)r->o.chunk_tris);
            pool_for(r->in.pool, j.nch, setup_job, &j);
            for (int c = 0; c < j.nch; c++) {
                if (r->ch[c].fail) {
                    image_fini(out);
                    return err_set(e, MURAL_ENOMEM, "raster: out of memory in setup");
                }
                r->st.tris_setup += (double)r->ch[c].n;
            }
            pool_for(r->in.pool, j.nbins, fill_job, &j);
        }
    }
    for (int b = 0; b < j.nbins; b++) r->st.fragments += (double)r->frag[b];
    return 0;
}

void raster_set_keep(raster *r, raster_keep_fn fn, const void *ctx)
{
    r->keep = fn;
    r->keep_ctx = ctx;
}

/* renderer_raster: the table entry with default options */
static int entry_prepare(const renderer_input *in, void **state, mural_error *e)
{
    raster *r;
    int rc = raster_create(in, NULL, &r, e);
    *state = r;
    return rc;
}

static int entry_render(void *state, const camera *cam, int width, int height, img_rect tile,
                        image *out, mural_error *e)
{
    return raster_render(state, cam, width, height, tile, out, e);
}

static void entry_destroy(void *state) { raster_destroy(state); }

const renderer renderer_raster = {
    "raster", IMG_RGBA8 | IMG_DEPTH, 1,
    "software rasterizer: exact tiles, top-left rule, parallel by screen bins",
    entry_prepare, entry_render, entry_destroy
};
