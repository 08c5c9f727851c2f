/* The compositing tree shared by the one-frame tree strategy (tree.c) and the pipelined
 * tree (pipe.c): a balanced binary tree over the visibility order, its post-order, and which
 * rank produces every node's image (doc/sort-last.md). */
#include "render/compose/compose_int.h"

#include "core/mem.h"

#include <string.h>

static int build(comp_tplan *t, int a, int b, int *next_inner)
{
    if (b - a == 1) {
        t->lo[a] = a;
        return a;
    }
    int mid = a + (b - a) / 2;
    int l = build(t, a, mid, next_inner), r = build(t, mid, b, next_inner);
    int n = (*next_inner)++;
    t->left[n] = l;
    t->right[n] = r;
    t->lo[n] = a;
    t->post[t->npost++] = n;
    return n;
}

int comp_tplan_init(comp_tplan *t, const comp_params *p, int P, mural_error *e)
{
    memset(t, 0, sizeof *t);
    int R = P - p->compositors;
    t->R = R;
    t->nodes = 2 * R - 1;
    size_t nn = (size_t)t->nodes;
    t->left = mem_alloc_array(nn, sizeof(int));
    t->right = mem_alloc_array(nn, sizeof(int));
    t->lo = mem_alloc_array(nn, sizeof(int));
    t->parent = mem_alloc_array(nn, sizeof(int));
    t->post = mem_alloc_array(nn, sizeof(int));
    t->exec = mem_alloc_array(nn, sizeof(int));
    if (!t->left || !t->right || !t->lo || !t->parent || !t->post || !t->exec) {
        comp_tplan_fini(t);
        return err_set(e, MURAL_ENOMEM, "tree: out of memory");
    }
    int next_inner = R;
    t->root_node = build(t, 0, R, &next_inner);
    int K = 1;
    if (p->compositors > 0) {
        K = p->ops_per_task > 0 ? p->ops_per_task : (R - 1 + p->compositors - 1) / p->compositors;
        if (K < 1) K = 1;
        if ((long)K * p->compositors < R - 1) {
            comp_tplan_fini(t);
            return err_set(e, MURAL_EINVAL, "tree: %d compositors x %d operations < %d",
                           p->compositors, K, R - 1);
        }
    }
    for (int v = 0; v < R; v++) t->exec[v] = p->order ? p->order[v] : v;
    for (int n = 0; n < t->nodes; n++) t->parent[n] = -1;
    for (int i = 0; i < t->npost; i++) {
        int n = t->post[i];
        t->exec[n] = p->compositors > 0 ? R + i / K : t->exec[t->lo[n]];
        t->parent[t->left[n]] = n;
        t->parent[t->right[n]] = n;
    }
    return 0;
}

void comp_tplan_fini(comp_tplan *t)
{
    if (!t) return;
    mem_free(t->left);
    mem_free(t->right);
    mem_free(t->lo);
    mem_free(t->parent);
    mem_free(t->post);
    mem_free(t->exec);
    memset(t, 0, sizeof *t);
}

int comp_tplan_leaf_of(const comp_tplan *t, int rank)
{
    for (int v = 0; v < t->R; v++)
        if (t->exec[v] == rank) return v;
    return -1;
}
