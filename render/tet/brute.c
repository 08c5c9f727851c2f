/* TR_BRUTE (render/tet/tet.h): every pixel's ray against every cell, segments sorted by
 * depth.  O(pixels x cells): the reference traversal the tests hold LSRC against. */
#include "render/tet/tr_int.h"
#include "core/mem.h"

static int brute(const tr_job *j, image *out, tr_stats *st, mural_error *e)
{
    size_t nc = j->pm->m->ncells, cap = 64;
    tr_seg *seg = mem_alloc_array(cap, sizeof *seg);
    if (!seg) return err_set(e, MURAL_ENOMEM, "tet renderer: out of memory");
    for (int py = j->tile.y; py < j->tile.y + j->tile.h; py++)
        for (int px = j->tile.x; px < j->tile.x + j->tile.w; px++) {
            tr_ray r;
            if (!tr_ray_at(j, px + 0.5 + TR_JX, py + 0.5 + TR_JY, &r)) continue;
            size_t n = 0;
            for (size_t c = 0; c < nc; c++) {
                if (n == cap) {
                    tr_seg *q = mem_realloc(seg, 2 * cap * sizeof *seg);
                    if (!q) {
                        mem_free(seg);
                        return err_set(e, MURAL_ENOMEM, "tet renderer: out of memory");
                    }
                    seg = q;
                    cap *= 2;
                }
                n += (size_t)tr_cell_seg(j->pm, (uint32_t)c, &r, &seg[n]);
            }
            st->tests += (long long)nc;
            tr_seg_sort(seg, (int)n);
            tr_put(j, out, px, py, seg, (int)n, st);
        }
    mem_free(seg);
    return 0;
}

const tr_traversal tr_brute = { "brute", brute };
