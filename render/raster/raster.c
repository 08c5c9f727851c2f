/* The rasterizer's driver: vertex stage, chunked setup and binning, parallel bin filling, and
 * the renderer_raster entry.
 *
 * Determinism: work is cut into pieces whose boundaries depend only on the data and options
 * (vertex blocks, chunks of chunk_tris triangles, bins of bin_size pixels), never on the
 * number of threads; each job writes only what its index owns (its chunk's records and bin
 * lists, its bin's pixels), and a bin visits chunks in order and each chunk's list in order,
 * so every pixel sees its triangles in submission order whatever thread ran what.
 * Memory stays bounded: triangles are processed in batches of BATCH_CHUNKS chunks (set up,
 * then filled), so a 4-million-triangle mesh never has all its records at once. */
#include "render/raster/raster.h"
#include "render/raster/internal.h"
#include "render/shade.h"
#include "core/mem.h"

#include <string.h>

#define VBLOCK       16384
#define BATCH_CHUNKS 64

typedef struct rchunk {
    rtri   *t;
    size_t  n, cap;
    int    *binoff;       /* nbins + 1 offsets into idx */
    int    *idx;
    size_t  idxcap;
    int     fail;
} rchunk;

struct raster {
    renderer_input in;
    shade_set      ss;
    raster_opts    o;
    float         *clip, *col;
    pvert         *pv;             /* per-vertex projections ... */
    uint8_t       *oc;             /* ... valid where the outcode is 0 */
    size_t         vcap;
    rchunk         ch[BATCH_CHUNKS];
    int            binoff_cap;      /* nbins + 1 each chunk's binoff holds */
    long          *frag;            /* per bin */
    int            frag_cap;
    raster_stats   st;
};

typedef struct job {
    raster       *r;
    rsetup        su;
    int           mi;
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
    const mesh *m = j->r->ss.mesh[j->mi].m;
    size_t v0 = (size_t)index * VBLOCK, v1 = v0 + VBLOCK < m->nverts ? v0 + VBLOCK : m->nverts;
    raster *r = j->r;
    shade_vertices(&r->ss, j->mi, j->viewproj, v0, v1, r->clip, r->col);
    for (size_t v = v0; v < v1; v++) {
        rvert rv;
        for (int q = 0; q < 4; q++) rv.p[q] = r->clip[4 * v + (size_t)q];
        for (int q = 0; q < 3; q++) rv.c[q] = r->col[4 * v + (size_t)q];
        r->oc[v] = (uint8_t)raster_setup_vert(&j->su, &rv, &r->pv[v]);
    }
}

static void setup_job(void *arg, int index, int worker)
{
    (void)worker;
    job *j = arg;
    raster *r = j->r;
    rchunk *c = &r->ch[index];
    const mesh *m = r->ss.mesh[j->mi].m;
    size_t t0 = j->t0 + (size_t)index * (size_t)r->o.chunk_tris;
    size_t t1 = t0 + (size_t)r->o.chunk_tris < j->t1 ? t0 + (size_t)r->o.chunk_tris : j->t1;
    c->n = 0;
    c->fail = 0;
    for (size_t t = t0; t < t1; t++) {
        const uint32_t *ix = m->tri + 3 * t;
        unsigned oc[3] = { r->oc[ix[0]], r->oc[ix[1]], r->oc[ix[2]] };
        if (oc[0] & oc[1] & oc[2]) continue;          /* wholly outside one plane */
        const pvert *pv[3] = { &r->pv[ix[0]], &r->pv[ix[1]], &r->pv[ix[2]] };
        rvert v[3];
        float fc[4];
        if (j->su.flat) shade_face(&r->ss, j->mi, t, fc);
        if (oc[0] | oc[1] | oc[2])
            for (int k = 0; k < 3; k++) {
                for (int q = 0; q < 4; q++) v[k].p[q] = r->clip[4 * (size_t)ix[k] + (size_t)q];
                for (int q = 0; q < 3; q++) v[k].c[q] = r->col[4 * (size_t)ix[k] + (size_t)q];
            }
        if (raster_setup_tri(&j->su, oc, pv, v, j->su.flat ? fc : NULL, chunk_emit, c)) {
            c->fail = 1;
            return;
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
            frags += raster_fill(&ch->t[ch->idx[k]], br, j->out, r->o.count_hits);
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
    *out = r;
    return 0;
}

void raster_destroy(raster *r)
{
    if (!r) return;
    shade_fini(&r->ss);
    mem_free(r->clip);
    mem_free(r->col);
    mem_free(r->pv);
    mem_free(r->oc);
    for (int i = 0; i < BATCH_CHUNKS; i++) {
        mem_free(r->ch[i].t);
        mem_free(r->ch[i].binoff);
        mem_free(r->ch[i].idx);
    }
    mem_free(r->frag);
    mem_free(r);
}

void raster_get_stats(const raster *r, raster_stats *out) { *out = r->st; }

static int reserve(raster *r, size_t nverts, int nbins)
{
    if (nverts > r->vcap) {
        mem_free(r->clip);
        mem_free(r->col);
        mem_free(r->pv);
        mem_free(r->oc);
        r->clip = mem_alloc_array(nverts * 4, sizeof(float));
        r->col = mem_alloc_array(nverts * 4, sizeof(float));
        r->pv = mem_alloc_array(nverts, sizeof *r->pv);
        r->oc = mem_alloc(nverts ? nverts : 1);
        r->vcap = r->clip && r->col && r->pv && r->oc ? nverts : 0;
        if (!r->vcap) return MURAL_ENOMEM;
    }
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
    size_t maxv = 0;
    for (int i = 0; i < r->ss.n; i++)
        if (r->ss.mesh[i].m->nverts > maxv) maxv = r->ss.mesh[i].m->nverts;
    if (reserve(r, maxv, j.nbins)) {
        image_fini(out);
        return err_set(e, MURAL_ENOMEM, "raster: out of memory");
    }
    memset(r->frag, 0, (size_t)j.nbins * sizeof *r->frag);
    size_t batch = (size_t)r->o.chunk_tris * BATCH_CHUNKS;
    for (int mi = 0; mi < r->ss.n; mi++) {
        const mesh *m = r->ss.mesh[mi].m;
        if (!m->ntris) continue;
        j.mi = mi;
        j.su.cull_back = r->ss.mesh[mi].sm->cull_back != 0;
        j.su.flat = r->ss.mesh[mi].sm->shading != SHADE_GOURAUD;
        pool_for(r->in.pool, (int)((m->nverts + VBLOCK - 1) / VBLOCK), vertex_job, &j);
        for (size_t t0 = 0; t0 < m->ntris; t0 += batch) {
            j.t0 = t0;
            j.t1 = t0 + batch < m->ntris ? t0 + batch : m->ntris;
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
        r->st.tris_in += (double)m->ntris;
    }
    for (int b = 0; b < j.nbins; b++) r->st.fragments += (double)r->frag[b];
    return 0;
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
