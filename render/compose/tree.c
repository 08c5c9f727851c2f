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
 * This is the one-frame form behind comp_run; pipe.c runs the same tree as PVR's pipeline,
 * token-driven with several frames in flight. */
#include "render/compose/compose_int.h"

#include "core/mem.h"

#include <string.h>

int comp_tree_run(comm *c, const comp_params *p, const image *in, image *out,
                  comp_stats *st, mural_error *e);

static int send_node(comm *c, const comp_params *p, int dest, int node, const image *im,
                     mural_error *e)
{
    img_rect frame = { 0, 0, p->width, p->height };
    int rc = comp_send_piece(c, dest, p->tag + 1 + node, im, frame, p);
    return rc ? err_set(e, rc, "tree: rank %d sending node %d to %d: %s", comm_rank(c), node,
                        dest, err_str(rc))
              : 0;
}

int comp_tree_run(comm *c, const comp_params *p, const image *in, image *out,
                  comp_stats *st, mural_error *e)
{
    int me = comm_rank(c), R = comm_size(c) - p->compositors, rc;
    comp_tplan t;
    img_rect frame = { 0, 0, p->width, p->height };
    rc = comp_tplan_init(&t, p, comm_size(c), e);
    if (rc) return rc;
    const int npost = t.npost, *parent = t.parent;
    image *res = mem_calloc((size_t)t.nodes, sizeof *res);
    if (!res) {
        rc = err_set(e, MURAL_ENOMEM, "tree: out of memory");
        goto done;
    }
    /* 1. a render rank hands its image to the operation above its leaf (or keeps it) */
    if (me < R) {
        int pos = comp_tplan_leaf_of(&t, me);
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
    comp_tplan_fini(&t);
    return rc;
}
