/* Render jobs.  The job owns copies of everything the renderer keeps pointers into (the
 * scene, the meshes, the volume, the pool), because renderer_input's contract says they must
 * outlive the prepared state. */
#include "render/scene/job.h"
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
    if (s->nvolumes > 0 && s->nmeshes == 0) return s->vol[0].tet ? "tet" : "volume";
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

int job_open(const scene *s, const job_opts *o, job **out, mural_error *e)
{
    *out = NULL;
    job_opts none;
    if (!o) { memset(&none, 0, sizeof none); o = &none; }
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
    if (r->planes & IMG_RGBA8) {
        if (j->scn.nmeshes < 1) { rc = err_set(e, MURAL_EUNSUP, "renderer '%s' draws meshes; the scene has none", name); goto fail; }
        if (!j->meshes && (rc = load_meshes(&j->scn, &j->meshes, e)) != 0) goto fail;
        j->nmeshes = j->scn.nmeshes;
    } else {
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

int job_render(job *j, int frame, img_rect tile, image *out, mural_error *e)
{
    camera cam = camera_at(&j->scn.cam, &j->scn.path, frame);
    return renderer_render(j->r, j->state, &cam, j->scn.width, j->scn.height, tile, out, e);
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
