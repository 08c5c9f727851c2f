/* The sort-last volume kd tree on the wire (M_SLPART, master -> node), so every node can
 * compute the per-frame visibility order itself:
 *   i32 nnodes, nnodes x (i32 axis, f64 cut, i32 child0, i32 child1, i32 leaf),
 *   i32 nleaves, nleaves x 6 i32 box (lo[3], hi[3]), nleaves x 6 i32 need (the part of the
 *   box the leaf loads and renders, all zero for nothing).
 * The receiver checks it is a tree (so part_order cannot loop or overflow): node 0 is the
 * root, every child index is larger than its parent's and used once, inner nodes have an
 * axis 0..2 and two children, leaves are numbered 0..parts-1 once each, boxes are
 * non-empty and inside the grid, a need is all zero or a non-empty box inside its box.  A
 * tetrahedral scene's tree is in world coordinates and carries all-zero boxes and needs
 * (the leaves' regions follow from the cuts, render/tet/tet.h tr_tree_boxes).  A
 * mesh scene's partition puts its cell grid first: f64 lo[3], f64 hi[3], i32 n[3], then the
 * tree over the n cells (its needs all zero). */
#include "render/run/common.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

int run_sl_pack_tree(wire_buf *b, const part_tree *t)
{
    wire_put_i32(b, t->nnodes);
    for (int i = 0; i < t->nnodes; i++) {
        const part_node *n = &t->nodes[i];
        wire_put_i32(b, n->axis);
        wire_put_double(b, n->cut);
        wire_put_i32(b, n->child[0]);
        wire_put_i32(b, n->child[1]);
        wire_put_i32(b, n->leaf);
    }
    wire_put_i32(b, t->nleaves);
    for (int l = 0; l < t->nleaves; l++)
        for (int k = 0; k < 6; k++) wire_put_i32(b, t->box ? t->box[l][k] : 0);
    for (int l = 0; l < t->nleaves; l++)
        for (int k = 0; k < 6; k++) wire_put_i32(b, t->need ? t->need[l][k] : 0);
    return b->err;
}

static int bad(part_tree *t, mural_error *e, const char *what)
{
    part_tree_fini(t);
    return err_set(e, MURAL_EPROTO, "bad kd tree from the master: %s", what);
}

int run_sl_unpack_tree(wire_reader *r, int parts, const int dim[3], part_tree *t,
                       mural_error *e)
{
    memset(t, 0, sizeof *t);
    int32_t nn = 0, nl = 0;
    if (parts < 1 || parts > PART_MAX_PARTS) return bad(t, e, "part count");
    if (wire_get_i32(r, &nn, NULL) || nn != 2 * parts - 1) return bad(t, e, "node count");
    t->nodes = mem_calloc((size_t)nn, sizeof *t->nodes);
    t->leaf_node = mem_alloc_array((size_t)parts, sizeof *t->leaf_node);
    t->box = mem_calloc((size_t)parts, sizeof *t->box);
    t->need = mem_calloc((size_t)parts, sizeof *t->need);
    unsigned char *used = mem_calloc((size_t)nn, 1);
    if (!t->nodes || !t->leaf_node || !t->box || !t->need || !used) {
        mem_free(used);
        part_tree_fini(t);
        return err_set(e, MURAL_ENOMEM, "out of memory");
    }
    t->nnodes = nn;
    t->nleaves = parts;
    for (int l = 0; l < parts; l++) t->leaf_node[l] = -1;
    const char *why = NULL;
    for (int i = 0; i < nn && !why; i++) {
        part_node *n = &t->nodes[i];
        int32_t ax, c0, c1, leaf;
        if (wire_get_i32(r, &ax, NULL) || wire_get_double(r, &n->cut, NULL) ||
            wire_get_i32(r, &c0, NULL) || wire_get_i32(r, &c1, NULL) ||
            wire_get_i32(r, &leaf, NULL)) {
            why = "truncated";
            break;
        }
        n->axis = ax;
        n->child[0] = c0;
        n->child[1] = c1;
        n->leaf = leaf;
        if (ax < 0) {
            if (leaf < 0 || leaf >= parts || t->leaf_node[leaf] >= 0) why = "leaf numbers";
            else t->leaf_node[leaf] = i;
            n->axis = -1;
        } else if (ax > 2 || !isfinite(n->cut) || leaf != -1) {
            why = "inner node";
        } else {
            for (int k = 0; k < 2 && !why; k++) {
                int ch = n->child[k];
                if (ch <= i || ch >= nn || used[ch]) why = "children";
                else used[ch] = 1;
            }
        }
    }
    if (!why && (wire_get_i32(r, &nl, NULL) || nl != parts)) why = "leaf count";
    for (int l = 0; !why && l < parts; l++) {
        if (t->leaf_node[l] < 0) why = "missing leaf";
        for (int k = 0; !why && k < 6; k++) {
            int32_t v;
            if (wire_get_i32(r, &v, NULL)) why = "truncated boxes";
            else t->box[l][k] = v;
        }
        for (int a = 0; !why && dim && a < 3; a++)
            if (t->box[l][a] < 0 || t->box[l][a] >= t->box[l][3 + a] || t->box[l][3 + a] > dim[a])
                why = "box outside the grid";
        for (int k = 0; !why && !dim && k < 6; k++)   /* world-space trees carry no boxes */
            if (t->box[l][k] != 0) why = "box in a world-space tree";
    }
    for (int l = 0; !why && l < parts; l++) {
        int any = 0;
        for (int k = 0; !why && k < 6; k++) {
            int32_t v;
            if (wire_get_i32(r, &v, NULL)) why = "truncated needs";
            else any |= (t->need[l][k] = v) != 0;
        }
        for (int a = 0; !why && any && a < 3; a++)
            if (t->need[l][a] < t->box[l][a] || t->need[l][a] >= t->need[l][3 + a] ||
                t->need[l][3 + a] > t->box[l][3 + a])
                why = "need outside its box";
    }
    mem_free(used);
    return why ? bad(t, e, why) : 0;
}

int run_sl_pack_mesh_part(wire_buf *b, const ms_grid *g, const part_tree *t)
{
    for (int a = 0; a < 3; a++) wire_put_double(b, g->lo[a]);
    for (int a = 0; a < 3; a++) wire_put_double(b, g->hi[a]);
    for (int a = 0; a < 3; a++) wire_put_i32(b, g->n[a]);
    return run_sl_pack_tree(b, t);
}

int run_sl_unpack_mesh_part(wire_reader *r, int parts, ms_grid *g, part_tree *t,
                            mural_error *e)
{
    memset(t, 0, sizeof *t);
    memset(g, 0, sizeof *g);
    int bad_read = 0;
    for (int a = 0; a < 3; a++) bad_read |= wire_get_double(r, &g->lo[a], NULL) != 0;
    for (int a = 0; a < 3; a++) bad_read |= wire_get_double(r, &g->hi[a], NULL) != 0;
    for (int a = 0; a < 3; a++) {
        int32_t n = 0;
        bad_read |= wire_get_i32(r, &n, NULL) != 0;
        g->n[a] = n;
    }
    if (bad_read) return bad(t, e, "truncated cell grid");
    if (ms_grid_check(g)) return bad(t, e, "cell grid");
    return run_sl_unpack_tree(r, parts, g->n, t, e);
}
