/* Render jobs.  The job owns copies of everything the renderer keeps pointers into (the
 * scene, the meshes, the volume, the pool), because renderer_input's contract says they must
 * outlive the prepared state. */
#include "render/scene/job.h"
#include "core/aa.h"
#include "core/mem.h"
#include "core/pool.h"
#include "render/scene/load.h"
#include "render/scene/loadvol.h"
#include "render/tet/tet.h"

#include <string.h>

struct job {
    scene           scn;
    const renderer *r;
    mesh           *meshes;
    int             nmeshes;
    volume         *vols;
    int             nvols;
    tetmesh        *tets;         /* nvols entries, loaded where scn.vol[i].tet */
    pool           *pool;
    renderer_input  in;
    void           *state;
};

const char *job_default_renderer(const scene *s)
{
    if (s->nvolumes > 0 && s->vol[0].tet) return "tet";
    if (s->nvolumes > 0) return s->nmeshes > 0 ? "mixed" : "volume";
    return "raster";
}

/* Sort-last: keeps only leaf o->tet_leaf's share of the loaded mesh tets[0] and sets the
 * clip box (job_opts.tet_tree). */
static int tet_share(job *j, const job_opts *o, mural_error *e)
{
    const part_tree *t = o->tet_tree;
    if (o->tet_leaf < 0 || o->tet_leaf >= t->nleaves)
        return err_set(e, MURAL_EINVAL, "tetmesh share: leaf %d of %d", o->tet_leaf, t->nleaves);
    double (*box)[6] = mem_alloc_array((size_t)t->nleaves, sizeof *box);
    if (!box) return err_set(e, MURAL_ENOMEM, "out of memory");
    tr_tree_boxes(t, box);
    scene_volume *sv = &j->scn.vol[0];
    if (!(sv->step > 0) && !sv->preint) sv->step = (float)(0.5 * tetmesh_mean_edge(&j->tets[0]));
    tetmesh share;
    int rc = tr_share(&j->tets[0], t, box[o->tet_leaf], o->tet_leaf, &share, NULL, e);
    if (!rc) {
        tetmesh_fini(&j->tets[0]);
        j->tets[0] = share;
        j->in.has_clip = 1;
        memcpy(j->in.clip_lo, box[o->tet_leaf], sizeof j->in.clip_lo);
        memcpy(j->in.clip_hi, box[o->tet_leaf] + 3, sizeof j->in.clip_hi);
    }
    mem_free(box);
    return rc;
}

int job_load_tet(const scene *s, int i, tetmesh *out, mural_error *e)
{
    char path[SCENE_PATH_MAX * 2];
    if (scene_resolve(s, s->vol[i].path, path, sizeof path) != 0)
        return err_set(e, MURAL_ERANGE, "tetmesh path too long: %s", s->vol[i].path);
    return tetmesh_load(path, 0, out, e);
}

/* What renderer r draws: meshes (the mesh renderers, mixed), volumes (volume, mixed). */
static int draws_meshes(const renderer *r) { return (r->planes & IMG_RGBA8) || r == &renderer_mixed; }
static int draws_volumes(const renderer *r) { return !(r->planes & IMG_RGBA8); }

int job_open(const scene *s, const job_opts *o, job **out, mural_error *e)
{
    *out = NULL;
    job_opts none;
    if (!o) { memset(&none, 0, sizeof none); o = &none; }
    if (s->aa < 0 || s->aa > AA_MAX) {
        load_free_meshes(o->meshes, s->nmeshes);
        return err_set(e, MURAL_EINVAL, "supersampling %d x %d: expected 1..%d", s->aa, s->aa,
                       AA_MAX);
    }
    const char *name = o->renderer ? o->renderer : job_default_renderer(s);
    const renderer *r = renderer_find(name);
    if (!r || !r->available) {
        load_free_meshes(o->meshes, s->nmeshes);
        if (!r) return err_set(e, MURAL_ENOENT, "unknown renderer '%s'", name);
        return err_set(e, MURAL_EUNSUP, "renderer '%s' is not built into this binary", name);
    }
    job *j = mem_calloc(1, sizeof *j);
    if (!j) {
        load_free_meshes(o->meshes, s->nmeshes);
        return err_set(e, MURAL_ENOMEM, "out of memory");
    }
    j->scn = *s;
    j->r = r;
    int rc = 0;
    if (o->meshes) {                 /* taken over whatever happens next */
        j->meshes = o->meshes;
        j->nmeshes = s->nmeshes;
    }
    if (draws_meshes(r)) {
        if (j->scn.nmeshes < 1) { rc = err_set(e, MURAL_EUNSUP, "renderer '%s' draws meshes; the scene has none", name); goto fail; }
        if (!j->meshes && (rc = load_meshes(&j->scn, &j->meshes, e)) != 0) goto fail;
        j->nmeshes = j->scn.nmeshes;
    }
    if (draws_volumes(r) && !(o->no_volume && r == &renderer_mixed && o->has_clip)) {
        if (j->scn.nvolumes < 1) { rc = err_set(e, MURAL_EUNSUP, "renderer '%s' draws volumes; the scene has none", name); goto fail; }
        j->vols = mem_calloc((size_t)j->scn.nvolumes, sizeof *j->vols);
        if (!j->vols) { rc = err_set(e, MURAL_ENOMEM, "out of memory"); goto fail; }
        j->nvols = j->scn.nvolumes;
        j->tets = mem_calloc((size_t)j->scn.nvolumes, sizeof *j->tets);
        if (!j->tets) { rc = err_set(e, MURAL_ENOMEM, "out of memory"); goto fail; }
        for (int i = 0; i < j->nvols; i++) {
            if (j->scn.vol[i].tet) {
                if ((rc = job_load_tet(&j->scn, i, &j->tets[i], e)) != 0) goto fail;
                if (i == 0 && o->tet_tree && (rc = tet_share(j, o, e)) != 0) goto fail;
                continue;
            }
            const int *lo = NULL, *hi = NULL;
            int glo[3], ghi[3];
            if (o->has_box && i == 0) {
                volume info;
                if ((rc = load_volume_info(&j->scn, 0, &info, e)) != 0) goto fail;
                for (int a = 0; a < 3; a++) {   /* one-voxel ghost layer, clipped to the grid */
                    glo[a] = o->box_lo[a] > 0 ? o->box_lo[a] - 1 : 0;
                    ghi[a] = o->box_hi[a] < info.dim[a] ? o->box_hi[a] + 1 : info.dim[a];
                }
                lo = glo; hi = ghi;
            }
            if ((rc = load_volume(&j->scn, i, lo, hi, &j->vols[i], e)) != 0) goto fail;
        }
    }
    if ((rc = pool_create(o->threads, &j->pool)) != 0) {
        err_set(e, rc, "cannot start %d render threads", o->threads);
        goto fail;
    }
    j->in.scn = &j->scn;
    j->in.meshes = j->meshes;
    j->in.vols = j->vols;
    j->in.tets = j->tets;
    j->in.pool = j->pool;
    if (o->has_box) {
        j->in.has_box = 1;
        memcpy(j->in.box_lo, o->box_lo, sizeof j->in.box_lo);
        memcpy(j->in.box_hi, o->box_hi, sizeof j->in.box_hi);
    }
    if (o->has_clip) {
        j->in.has_clip = 1;
        memcpy(j->in.clip_lo, o->clip_lo, sizeof j->in.clip_lo);
        memcpy(j->in.clip_hi, o->clip_hi, sizeof j->in.clip_hi);
    }
    if ((rc = r->prepare(&j->in, &j->state, e)) != 0) goto fail;
    *out = j;
    return 0;
fail:
    job_close(j);
    return rc;
}

void job_close(job *j)
{
    if (!j) return;
    if (j->state) j->r->destroy(j->state);
    pool_destroy(j->pool);
    load_free_meshes(j->meshes, j->nmeshes);
    for (int i = 0; j->vols && i < j->nvols; i++) volume_fini(&j->vols[i]);
    mem_free(j->vols);
    for (int i = 0; j->tets && i < j->nvols; i++) tetmesh_fini(&j->tets[i]);
    mem_free(j->tets);
    mem_free(j);
}

/* Supersampled: the tile at n x n times the resolution, in bands of rows so that at most
 * AA_BAND samples are held at once (pixels of a tile equal those of the full frame, so the
 * bands change nothing), each band box-filtered (core/aa.h) into *out. */
#define AA_BAND (1L << 22)

static int render_aa(job *j, const camera *cam, int n, img_rect tile, image *out, mural_error *e)
{
    const scene *s = &j->scn;
    int rc = renderer_check_args(cam, s->width, s->height, tile, e);
    if (rc) return rc;
    if ((rc = image_check_size((long)s->width * n, (long)s->height * n)) != 0)
        return err_set(e, rc, "--aa %d: a %dx%d frame supersampled is over the image limits",
                       n, s->width, s->height);
    long rows = AA_BAND / ((long)tile.w * n * n);
    if (rows < 1) rows = 1;
    image band = { 0 }, small = { 0 };
    for (int y = 0; y < tile.h; y += (int)rows) {
        int h = tile.h - y < rows ? tile.h - y : (int)rows;
        img_rect big = { tile.x * n, (tile.y + y) * n, tile.w * n, h * n };
        if ((rc = renderer_render(j->r, j->state, cam, s->width * n, s->height * n, big, &band,
                                  e)) != 0)
            break;
        rc = aa_downsample(&band, n, &small);
        image_fini(&band);
        if (rc) { err_set(e, rc, "cannot box-filter a %dx%d band", big.w, big.h); break; }
        if (y == 0 && (rc = image_init(out, tile.w, tile.h, small.planes)) != 0) {
            err_set(e, rc, "cannot allocate a %dx%d tile", tile.w, tile.h);
            break;
        }
        out->x = tile.x;
        out->y = tile.y;
        image_blit(out, &small);
        image_fini(&small);
    }
    image_fini(&small);
    if (rc) image_fini(out);
    return rc;
}

int job_render(job *j, int frame, img_rect tile, image *out, mural_error *e)
{
    camera cam = camera_at(&j->scn.cam, &j->scn.path, frame);
    if (j->scn.aa > 1) {
        memset(out, 0, sizeof *out);
        return render_aa(j, &cam, j->scn.aa, tile, out, e);
    }
    return renderer_render(j->r, j->state, &cam, j->scn.width, j->scn.height, tile, out, e);
}

int job_same_data(const scene *a, const scene *b)
{
    if (a->nmeshes != b->nmeshes || a->nvolumes != b->nvolumes || strcmp(a->dir, b->dir)) return 0;
    for (int i = 0; i < a->nmeshes; i++)
        if (strcmp(a->mesh[i].path, b->mesh[i].path)) return 0;
    for (int i = 0; i < a->nvolumes; i++)
        if (strcmp(a->vol[i].path, b->vol[i].path)) return 0;
    return 1;
}

/* The scene without what a render reads per frame (camera, path, size, background). */
static void view_free(scene *s)
{
    memset(&s->cam, 0, sizeof s->cam);
    memset(&s->path, 0, sizeof s->path);
    s->width = s->height = 0;
    memset(s->background, 0, sizeof s->background);
}

int job_retarget(job *j, const scene *s, int *reprepared, mural_error *e)
{
    if (reprepared) *reprepared = 0;
    if (!job_same_data(&j->scn, s))
        return err_set(e, MURAL_EINVAL, "the scene names other data than the job holds");
    scene *ab = mem_alloc(2 * sizeof *ab);        /* large: not on the stack */
    if (!ab) return err_set(e, MURAL_ENOMEM, "out of memory");
    ab[0] = j->scn;
    ab[1] = *s;
    view_free(&ab[0]);
    view_free(&ab[1]);
    int same = j->state && memcmp(&ab[0], &ab[1], sizeof *ab) == 0;
    mem_free(ab);
    if (same) {
        j->scn = *s;
        return 0;
    }
    if (j->state) j->r->destroy(j->state);
    j->state = NULL;
    j->scn = *s;
    if (reprepared) *reprepared = 1;
    return j->r->prepare(&j->in, &j->state, e);
}

const scene *job_scene(const job *j) { return &j->scn; }
const renderer *job_renderer(const job *j) { return j->r; }
unsigned job_planes(const job *j) { return j->r->planes; }
int job_nmeshes(const job *j) { return j->nmeshes; }
const mesh *job_meshes(const job *j) { return j->meshes; }

size_t job_data_bytes(const job *j)
{
    size_t n = 0;
    if (!j) return 0;
    for (int i = 0; i < j->nmeshes; i++) n += mesh_bytes(&j->meshes[i]);
    for (int i = 0; i < j->nvols; i++) n += volume_bytes(&j->vols[i]);
    for (int i = 0; j->tets && i < j->nvols; i++) n += tetmesh_bytes(&j->tets[i]);
    return n;
}

size_t job_triangles(const job *j)
{
    size_t n = 0;
    if (!j) return 0;
    for (int i = 0; i < j->nmeshes; i++) n += j->meshes[i].ntris;
    return n;
}

int job_finish(const scene *s, const image *in, int raw, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    static const float clear[4] = { 0, 0, 0, 0 };
    int rc;
    if (in->planes & IMG_RGBA8) {
        if ((rc = image_init(out, in->width, in->height, IMG_RGBA8)) != 0)
            return err_set(e, rc, "cannot allocate the output frame");
        memcpy(out->rgba8, in->rgba8, (size_t)in->width * (size_t)in->height * 4);
        if (!raw) image_flatten(out, s->background);
    } else if (in->planes & IMG_RGBAF) {
        if ((rc = image_init(out, in->width, in->height, IMG_RGBA8)) != 0)
            return err_set(e, rc, "cannot allocate the output frame");
        image_rgbaf_to_rgba8(in, raw ? clear : s->background, out);
    } else {
        return err_set(e, MURAL_EINVAL, "frame has no colour plane");
    }
    out->x = in->x;
    out->y = in->y;
    return 0;
}

int job_finish_move(const scene *s, image *in, int raw, image *out, mural_error *e)
{
    if (!(in->planes & IMG_RGBA8)) {
        int rc = job_finish(s, in, raw, out, e);
        image_fini(in);
        return rc;
    }
    *out = *in;
    mem_free(in->rgbaf);
    mem_free(in->depth);
    memset(in, 0, sizeof *in);
    out->rgbaf = NULL;
    out->depth = NULL;
    out->planes = IMG_RGBA8;
    if (!raw) image_flatten(out, s->background);
    return 0;
}

int job_frame_empty(const scene *s, int raw, const image *im)
{
    if (!(im->planes & IMG_RGBA8) || !im->rgba8) return 0;
    /* the background both kinds of renderer planes finish to (they may round differently) */
    uint8_t bg[2][4];
    for (int k = 0; k < 2; k++) {
        image clear, out;
        if (image_init(&clear, 1, 1, k ? IMG_RGBAF : IMG_RGBA8) != 0) return 0;
        int rc = job_finish(s, &clear, raw, &out, NULL);
        image_fini(&clear);
        if (rc) return 0;
        memcpy(bg[k], out.rgba8, 4);
        image_fini(&out);
    }
    size_t n = (size_t)im->width * (size_t)im->height;
    for (size_t i = 0; i < n; i++) {
        const uint8_t *p = im->rgba8 + 4 * i;
        if (memcmp(p, bg[0], 4) && memcmp(p, bg[1], 4)) return 0;
    }
    return 1;
}
