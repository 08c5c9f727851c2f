/* Facts about a scene's data for `mural info` (render/scene/info.h). */
#include "render/scene/info.h"
#include "core/mesh.h"
#include "core/nrrd.h"
#include "core/tf.h"
#include "render/scene/fit.h"
#include "render/scene/load.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

const char *info_type_name(vol_type t)
{
    return t == VOL_U8 ? "uint8" : t == VOL_U16 ? "uint16" : t == VOL_F32 ? "float32" : "?";
}

static long long file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long long)st.st_size : 0;
}

/* Bytes on disk of a scene path: the file, plus the detached data of a NRRD header. */
static long long disk_bytes(const scene *s, const char *path, int is_volume)
{
    char p[1024];
    if (!strncmp(path, "builtin:", 8) || scene_resolve(s, path, p, sizeof p) != 0) return 0;
    long long n = file_size(p);
    nrrd_info h;
    if (is_volume && nrrd_read_header(p, &h, NULL) == 0 && h.data_file[0]) {
        char d[2048];
        const char *slash = strrchr(p, '/');
        if (h.data_file[0] == '/' || !slash)
            snprintf(d, sizeof d, "%s", h.data_file);
        else
            snprintf(d, sizeof d, "%.*s/%s", (int)(slash - p), p, h.data_file);
        n += file_size(d);
    }
    return n;
}

int info_volume_get(const scene *s, int i, info_volume *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    volume v;
    int rc = load_volume(s, i, NULL, NULL, &v, e);
    if (rc) return rc;
    out->grid = v;
    out->grid.data = NULL;
    fit_volume_box(s, i, &out->world, NULL);
    const tf1d *tf = &s->vol[i].tf;
    out->tf_lo = tf->lo;
    out->tf_hi = tf->hi;
    double lo = INFINITY, hi = -INFINITY, sum = 0;
    unsigned long long n = 0, vis = 0;
    for (int k = v.lo[2]; k < v.hi[2]; k++)
        for (int j = v.lo[1]; j < v.hi[1]; j++)
            for (int x = v.lo[0]; x < v.hi[0]; x++) {
                double f = volume_get(&v, x, j, k);
                if (f < lo) lo = f;
                if (f > hi) hi = f;
                sum += f;
                n++;
            }
    out->nsamples = n;
    out->vmin = lo;
    out->vmax = hi;
    out->mean = n ? sum / (double)n : 0;
    out->hist_lo = lo;
    out->hist_hi = hi;
    if (v.type == VOL_U8) {          /* bins of 16 whole values over the byte range */
        out->hist_lo = 0;
        out->hist_hi = 256;
    }
    double w = (out->hist_hi - out->hist_lo) / INFO_BINS;
    for (int k = v.lo[2]; k < v.hi[2]; k++)
        for (int j = v.lo[1]; j < v.hi[1]; j++)
            for (int x = v.lo[0]; x < v.hi[0]; x++) {
                float f = volume_get(&v, x, j, k);
                int b = w > 0 ? (int)((f - out->hist_lo) / w) : 0;
                if (b < 0) b = 0;
                if (b >= INFO_BINS) b = INFO_BINS - 1;
                out->hist[b]++;
                if (tf->n >= 2) {
                    float rgba[4];
                    tf_lookup(tf, f, rgba);
                    vis += rgba[3] > 0;
                }
            }
    out->visible = n ? (double)vis / (double)n : 0;
    if (v.type == VOL_U8) {           /* label volumes: which values occur */
        unsigned long long cnt[256] = { 0 };
        const uint8_t *d = v.data;
        for (unsigned long long k = 0; k < n; k++) cnt[d[k]]++;
        for (int b = 0; b < 256; b++) {
            if (!cnt[b]) continue;
            if (out->ndistinct < INFO_BINS) {
                out->distinct[out->ndistinct] = b;
                out->distinct_count[out->ndistinct] = cnt[b];
            }
            out->ndistinct++;
        }
    }
    out->mem_bytes = volume_bytes(&v);
    out->disk_bytes = disk_bytes(s, s->vol[i].path, 1);
    volume_fini(&v);
    return 0;
}

int info_mesh_get(const scene *s, int i, info_mesh *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    mesh m;
    int rc = load_mesh(s, i, &m, e);
    if (rc) return rc;
    out->nverts = m.nverts;
    out->ntris = m.ntris;
    out->has_nrm = m.nrm != NULL;
    out->has_col = m.col != NULL;
    out->model = box3_empty();
    out->world = box3_empty();
    for (size_t k = 0; k < m.nverts; k++) {
        vec3 p = v3(m.pos[3 * k], m.pos[3 * k + 1], m.pos[3 * k + 2]);
        out->model = box3_add(out->model, p);
        out->world = box3_add(out->world, mat4_mul_point(s->mesh[i].xform, p));
    }
    out->mem_bytes = mesh_bytes(&m);
    out->disk_bytes = disk_bytes(s, s->mesh[i].path, 0);
    mesh_fini(&m);
    return 0;
}

int info_camera(const scene *s, camera *cam, int *fitted, box3 *world, mural_error *e)
{
    int rc = fit_scene_box(s, world, e);
    if (rc) return rc;
    *fitted = (s->fit & SCENE_FIT_EYE) != 0;
    *cam = *fitted ? fit_camera_box(&s->cam, s->view_dir, s->fit, *world, s->width, s->height)
                   : s->cam;
    *cam = camera_at(cam, &s->path, 0);
    return 0;
}

double info_box_on_screen(const camera *cam, int width, int height, box3 b)
{
    if (box3_is_empty(b)) return 0;
    mat4 vp = mat4_mul(camera_proj(cam, width, height), camera_view(cam));
    int in = 0;
    for (int i = 0; i < 8; i++) {
        vec3 p = box3_corner(b, i);
        vec4 c = mat4_mul_v4(vp, v4(p.x, p.y, p.z, 1));
        if (c.w > 0 && fabsf(c.x) <= c.w && fabsf(c.y) <= c.w && fabsf(c.z) <= c.w) in++;
    }
    return in / 8.0;
}
