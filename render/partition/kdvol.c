/* Content-balanced kd tree for volumes (PVR's content-based load balancing): bricks are
 * marked non-empty when the transfer function gives their value range some opacity, and the
 * kd builder (kdgrid.c) balances the non-empty counts, under a memory budget when one is
 * given.  Also each leaf's need: the tight box of its non-empty bricks. */
#include "render/partition/partition_int.h"

#include "core/mem.h"

#include <math.h>
#include <string.h>

#define MAX_BRICKS (1L << 26)

int part_bricks_init(part_bricks *b, const int dim[3], int brick)
{
    memset(b, 0, sizeof *b);
    if (!dim || brick < 1) return MURAL_EINVAL;
    long total = 1;
    for (int a = 0; a < 3; a++) {
        if (dim[a] < 1 || dim[a] > VOLUME_MAX_DIM) return MURAL_EINVAL;
        int n = (dim[a] - 1 + brick - 1) / brick;
        b->n[a] = n < 1 ? 1 : n;
        b->dim[a] = dim[a];
        total *= b->n[a];
        if (total > MAX_BRICKS) return MURAL_ERANGE;
    }
    b->brick = brick;
    b->vmin = mem_alloc_array((size_t)total, sizeof *b->vmin);
    b->vmax = mem_alloc_array((size_t)total, sizeof *b->vmax);
    if (!b->vmin || !b->vmax) {
        part_bricks_fini(b);
        return MURAL_ENOMEM;
    }
    for (long i = 0; i < total; i++) {
        b->vmin[i] = INFINITY;
        b->vmax[i] = -INFINITY;
    }
    return 0;
}

void part_bricks_fini(part_bricks *b)
{
    if (!b) return;
    mem_free(b->vmin);
    mem_free(b->vmax);
    memset(b, 0, sizeof *b);
}

/* Bricks containing sample index s on an axis with n bricks of B cells: s/B, and also
 * s/B - 1 when s sits on a boundary. */
static void brick_span(int s, int B, int n, int *b0, int *b1)
{
    int hi = s / B, lo = (s % B == 0 && s > 0) ? hi - 1 : hi;
    if (hi > n - 1) hi = n - 1;
    if (lo > n - 1) lo = n - 1;
    *b0 = lo;
    *b1 = hi;
}

int part_bricks_add_volume(part_bricks *b, const volume *v)
{
    if (!b || !v || !b->vmin) return MURAL_EINVAL;
    for (int a = 0; a < 3; a++)
        if (v->dim[a] != b->dim[a] || v->lo[a] < 0 || v->hi[a] > v->dim[a]) return MURAL_EINVAL;
    int B = b->brick;
    for (int k = v->lo[2]; k < v->hi[2]; k++) {
        int k0, k1;
        brick_span(k, B, b->n[2], &k0, &k1);
        for (int j = v->lo[1]; j < v->hi[1]; j++) {
            int j0, j1;
            brick_span(j, B, b->n[1], &j0, &j1);
            for (int i = v->lo[0]; i < v->hi[0]; i++) {
                int i0, i1;
                brick_span(i, B, b->n[0], &i0, &i1);
                float s = volume_get(v, i, j, k);
                for (int bk = k0; bk <= k1; bk++)
                    for (int bj = j0; bj <= j1; bj++)
                        for (int bi = i0; bi <= i1; bi++) {
                            size_t x = ((size_t)bk * (size_t)b->n[1] + (size_t)bj) *
                                           (size_t)b->n[0] + (size_t)bi;
                            if (s < b->vmin[x]) b->vmin[x] = s;
                            if (s > b->vmax[x]) b->vmax[x] = s;
                        }
            }
        }
    }
    return 0;
}

int part_brick_nonempty(const part_bricks *b, const tf1d *tf, int bi, int bj, int bk)
{
    size_t x = ((size_t)bk * (size_t)b->n[1] + (size_t)bj) * (size_t)b->n[0] + (size_t)bi;
    if (!(b->vmin[x] <= b->vmax[x])) return 0;    /* no sample seen */
    return tf_max_opacity(tf, b->vmin[x], b->vmax[x]) > 0.0f;
}

int part_kd_volume(const part_bricks *b, const tf1d *tf, int parts, part_tree *out,
                   mural_error *e)
{
    return part_kd_volume_budget(b, tf, parts, 0.0, out, e);
}

int part_kd_volume_budget(const part_bricks *b, const tf1d *tf, int parts, double slack,
                          part_tree *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (!b || !b->vmin || !tf || parts < 1 || parts > PART_MAX_PARTS || !(slack >= 0))
        return err_set(e, MURAL_EINVAL, "kd volume: bad arguments (parts %d)", parts);
    size_t nb = (size_t)b->n[0] * (size_t)b->n[1] * (size_t)b->n[2];
    if ((size_t)parts > nb)
        return err_set(e, MURAL_ERANGE, "kd volume: %d parts but only %zu bricks", parts, nb);
    int maxn = b->n[0] > b->n[1] ? b->n[0] : b->n[1];
    if (b->n[2] > maxn) maxn = b->n[2];
    part_grid c;
    memset(&c, 0, sizeof c);
    c.b = b;
    c.t = out;
    c.e = e;
    if (slack > 0)
        c.budget = (1.0 + slack) * (double)b->dim[0] * (double)b->dim[1] * (double)b->dim[2] / parts;
    uint8_t *full = mem_alloc(nb);
    int rc = part_grid_scratch(&c, maxn, parts, out);
    if (!full || rc) {
        rc = err_set(e, MURAL_ENOMEM, "kd volume: out of memory");
        goto done;
    }
    for (int k = 0; k < b->n[2]; k++)
        for (int j = 0; j < b->n[1]; j++)
            for (int i = 0; i < b->n[0]; i++)
                full[((size_t)k * (size_t)b->n[1] + (size_t)j) * (size_t)b->n[0] + (size_t)i] =
                    (uint8_t)part_brick_nonempty(b, tf, i, j, k);
    c.full = full;
    int lo[3] = { 0, 0, 0 }, root;
    rc = part_grid_node(&c, lo, b->n, parts, &root);
    if (!rc && !(out->need = mem_calloc((size_t)parts, sizeof *out->need)))
        rc = err_set(e, MURAL_ENOMEM, "kd volume: out of memory");
    for (int l = 0; !rc && l < parts; l++) part_tight_box(b, tf, out->box[l], out->need[l]);
done:
    mem_free(full);
    part_grid_scratch_free(&c);
    if (rc) part_tree_fini(out);
    return rc;
}

int part_kd_volume_weighted(const part_bricks *b, const tf1d *tf, const double *extra,
                            int parts, part_tree *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (!b || !b->vmin || !tf || !extra || parts < 1 || parts > PART_MAX_PARTS)
        return err_set(e, MURAL_EINVAL, "kd volume: bad arguments (parts %d)", parts);
    size_t nb = (size_t)b->n[0] * (size_t)b->n[1] * (size_t)b->n[2];
    if ((size_t)parts > nb)
        return err_set(e, MURAL_ERANGE, "kd volume: %d parts but only %zu bricks", parts, nb);
    int maxn = b->n[0] > b->n[1] ? b->n[0] : b->n[1];
    if (b->n[2] > maxn) maxn = b->n[2];
    part_grid c;
    memset(&c, 0, sizeof c);
    c.b = b;
    c.t = out;
    c.e = e;
    uint8_t *full = mem_alloc(nb);
    double *w = mem_alloc_array(nb, sizeof *w);
    int rc = part_grid_scratch(&c, maxn, parts, out);
    if (!full || !w || rc) {
        rc = err_set(e, MURAL_ENOMEM, "kd volume: out of memory");
        goto done;
    }
    for (int k = 0; k < b->n[2]; k++)
        for (int j = 0; j < b->n[1]; j++)
            for (int i = 0; i < b->n[0]; i++) {
                size_t x = ((size_t)k * (size_t)b->n[1] + (size_t)j) * (size_t)b->n[0] + (size_t)i;
                if (!(extra[x] >= 0) || !isfinite(extra[x])) {
                    rc = err_set(e, MURAL_EINVAL, "kd volume: weight of brick %zu is %g", x,
                                 extra[x]);
                    goto done;
                }
                full[x] = (uint8_t)part_brick_nonempty(b, tf, i, j, k);
                w[x] = full[x] + extra[x];
            }
    c.full = full;
    c.w = w;
    int lo[3] = { 0, 0, 0 }, root;
    rc = part_grid_node(&c, lo, b->n, parts, &root);
    if (!rc && !(out->need = mem_calloc((size_t)parts, sizeof *out->need)))
        rc = err_set(e, MURAL_ENOMEM, "kd volume: out of memory");
    for (int l = 0; !rc && l < parts; l++) part_tight_box(b, tf, out->box[l], out->need[l]);
done:
    mem_free(full);
    mem_free(w);
    part_grid_scratch_free(&c);
    if (rc) part_tree_fini(out);
    return rc;
}

long part_tight_box(const part_bricks *b, const tf1d *tf, const int box[6], int out[6])
{
    int B = b->brick, lo[3], hi[3], t[6] = { 0, 0, 0, 0, 0, 0 };
    for (int a = 0; a < 3; a++) {
        /* bricks whose first cell lies in [box lo, box hi) */
        lo[a] = (box[a] + B - 1) / B;
        hi[a] = (box[3 + a] + B - 1) / B;
        if (hi[a] > b->n[a]) hi[a] = b->n[a];
    }
    long found = 0;
    for (int k = lo[2]; k < hi[2]; k++)
        for (int j = lo[1]; j < hi[1]; j++)
            for (int i = lo[0]; i < hi[0]; i++) {
                if (!part_brick_nonempty(b, tf, i, j, k)) continue;
                int idx[3] = { i, j, k };
                for (int a = 0; a < 3; a++) {
                    /* brick idx covers samples idx*B .. (idx+1)*B inclusive */
                    int s0 = idx[a] * B, s1 = (idx[a] + 1) * B + 1;
                    if (s0 < box[a]) s0 = box[a];
                    if (s1 > box[3 + a]) s1 = box[3 + a];
                    if (!found || s0 < t[a]) t[a] = s0;
                    if (!found || s1 > t[3 + a]) t[3 + a] = s1;
                }
                found++;
            }
    for (int a = 0; a < 6; a++) out[a] = t[a];
    return found;
}
