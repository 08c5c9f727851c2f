/* Tree compositing (after PVR's compositing tree): the R render ranks are the leaves of a
 * balanced binary tree over the visibility order; every inner node is one compositing
 * operation, front subtree over back subtree.  Operations run either on the render ranks
 * themselves (compositors = 0: an operation runs on the rank of its leftmost leaf, so a
 * rank keeps its own partial result and receives only the back half: binary-tree
 * compositing) or on separate compositing ranks (the last `compositors` ranks), which
 * render nothing and are fed by the render ranks.
 *
 * Packing: PVR gives each compositing task K operations so that a few compositors keep
 * up with many renderers (one operation costs far less than one render).  The operations
 * are numbered in post-order (children before parents) and task t gets numbers
 * [t*K, (t+1)*K): a greedy fill, which also keeps most inputs of an operation on the task
 * that computed them.  K defaults to ceil((R-1)/compositors).
 *
 * Deadlock freedom: sends are eager and each rank runs its operations in post-order; an
 * operation only waits for leaves and for operations earlier in post-order, which run on
 * the same rank before it or on another rank that never waits for this one (its own inputs
 * lie inside the subtree being waited for).
 *
 * Token-driven flow control and several frames in flight (PVR's pipelining) are the frame
 * loop's job: each call composites one frame on its own tag range, so calls for frames i
 * and i+1 can be issued by different threads with disjoint tags. */
#include "render/compose/compose_int.h"

#include "core/mem.h"

#include <string.h>

int comp_tree_run(comm *c, const comp_params *p, const image *in, image *out,
                  comp_stats *st, mural_error *e);

typedef struct ctree {
    int  R, nodes;          /* leaves 0..R-1 are visibility positions; inner R..2R-2 */
    int *left, *right, *lo; /* children and leftmost position of each node */
    int *post;              /* inner nodes in post-order */
    int *exec;              /* rank that produces each node's image */
    int  root_node;
} ctree;

static int build(ctree *t, int a, int b, int *next_inner, int *npost)
{
    if (b - a == 1) {
        t->lo[a] = a;
        return a;
    }
    int mid = a + (b - a) / 2;
    int l = build(t, a, mid, next_inner, npost), r = build(t, mid, b, next_inner, npost);
    int n = (*next_inner)++;
    t->left[n] = l;
    t->right[n] = r;
    t->lo[n] = a;
    t->post[(*npost)++] = n;
    return n;
}

static int send_node(comm *c, const comp_params *p, int dest, int node, const image *im,
                     mural_error *e)
{
    img_rect frame = { 0, 0, p->width, p->height };
    int rc = comp_send_piece(c, dest, p->tag + 1 + node, im, frame, p->op);
    return rc ? err_set(e, rc, "tree: rank %d sending node %d to %d: %s", comm_rank(c), node,
                        dest, err_str(rc))
              : 0;
}

int comp_tree_run(comm *c, const comp_params *p, const image *in, image *out,
                  comp_stats *st, mural_error *e)
{
    int P = comm_size(c), me = comm_rank(c), R = P - p->compositors, rc = 0;
    ctree t = { R, 2 * R - 1, NULL, NULL, NULL, NULL, NULL, 0 };
    image *res = NULL;
    img_rect frame = { 0, 0, p->width, p->height };
    size_t nn = (size_t)t.nodes;
    t.left = mem_alloc_array(nn, sizeof(int));
    t.right = mem_alloc_array(nn, sizeof(int));
    t.lo = mem_alloc_array(nn, sizeof(int));
    t.post = mem_alloc_array(nn, sizeof(int));
    t.exec = mem_alloc_array(nn, sizeof(int));
    res = mem_calloc(nn, sizeof *res);
    if (!t.left || !t.right || !t.lo || !t.post || !t.exec || !res) {
        rc = err_set(e, MURAL_ENOMEM, "tree: out of memory");
        goto done;
    }
    int next_inner = R, npost = 0;
    t.root_node = build(&t, 0, R, &next_inner, &npost);
    int K = 0;
    if (p->compositors > 0) {
        K = p->ops_per_task > 0 ? p->ops_per_task : (R - 1 + p->compositors - 1) / p->compositors;
        if (K < 1) K = 1;
        if ((long)K * p->compositors < R - 1) {
            rc = err_set(e, MURAL_EINVAL, "tree: %d compositors x %d operations < %d", p->compositors,
                         K, R - 1);
            goto done;
        }
    }
    for (int v = 0; v < R; v++) t.exec[v] = p->order ? p->order[v] : v;
    for (int i = 0; i < npost; i++) {
        int n = t.post[i];
        t.exec[n] = p->compositors > 0 ? R + i / K : t.exec[t.lo[n]];
    }
    /* parent of each node, to know where a leaf's image goes */
    int *parent = t.lo;     /* lo is no longer needed once exec is known: reuse it */
    for (int n = 0; n < t.nodes; n++) parent[n] = -1;
    for (int i = 0; i < npost; i++) {
        parent[t.left[t.post[i]]] = t.post[i];
        parent[t.right[t.post[i]]] = t.post[i];
    }
    /* 1. a render rank hands its image to the operation above its leaf (or keeps it) */
    if (me < R) {
        int pos = 0;
        while (t.exec[pos] != me) pos++;
        if (in->width > 0) {
            rc = image_crop(in, frame, &res[pos]);
            if (rc) {
                err_set(e, rc, "tree: out of memory");
                goto done;
            }
        }
        int dest = parent[pos] >= 0 ? t.exec[parent[pos]] : p->root;
        if (dest != me) {
            rc = send_node(c, p, dest, pos, &res[pos], e);
            image_fini(&res[pos]);
            if (rc) goto done;
        }
    }
    /* 2. this rank's operations in post-order */
    for (int i = 0; i < npost; i++) {
        int n = t.post[i];
        if (t.exec[n] != me) continue;
        int kids[2] = { t.left[n], t.right[n] };
        image got[2] = { { 0 }, { 0 } };
        for (int k = 0; k < 2; k++) {
            if (t.exec[kids[k]] == me) {
                got[k] = res[kids[k]];
                memset(&res[kids[k]], 0, sizeof res[kids[k]]);
            } else {
                rc = comp_recv_piece(c, t.exec[kids[k]], p->tag + 1 + kids[k], p->op, frame,
                                     &got[k], NULL, e);
            }
            if (rc) break;
        }
        if (!rc) rc = comp_merge(&got[0], &got[1], frame, p->op, 0, st);
        image_fini(&got[1]);
        if (rc) {
            image_fini(&got[0]);
            if (rc == MURAL_ENOMEM) err_set(e, rc, "tree: out of memory");
            goto done;
        }
        res[n] = got[0];
        int dest = parent[n] >= 0 ? t.exec[parent[n]] : p->root;
        if (dest != me) {
            rc = send_node(c, p, dest, n, &res[n], e);
            image_fini(&res[n]);
            if (rc) goto done;
        }
    }
    /* 3. the root assembles the frame from the tree's top */
    if (me == p->root) {
        image top = { 0 };
        int from = t.exec[t.root_node];
        if (from == me) {
            top = res[t.root_node];
            memset(&res[t.root_node], 0, sizeof top);
        } else {
            rc = comp_recv_piece(c, from, p->tag + 1 + t.root_node, p->op, frame, &top, NULL, e);
            if (rc) goto done;
        }
        rc = image_init(out, p->width, p->height, comp_planes(p->op));
        if (!rc && top.width > 0) image_blit(out, &top);
        image_fini(&top);
        if (rc) err_set(e, rc, "tree: out of memory");
    }
done:
    if (res)
        for (int n = 0; n < t.nodes; n++) image_fini(&res[n]);
    mem_free(res);
    mem_free(t.left);
    mem_free(t.right);
    mem_free(t.lo);
    mem_free(t.post);
    mem_free(t.exec);
    return rc;
}
