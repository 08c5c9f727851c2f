/* The pipelined compositing tree (compose.h, "the pipelined tree"): PVR's separate
 * compositing tasks fed by render tasks, several frames in flight, token-driven.
 *
 * Every edge of the tree (node n: producer exec[n] -> consumer, the rank running n's parent
 * operation or the root for the top node) carries node n's image of frames 0, 1, 2, ... in
 * order on tag DATA(n), and tokens the other way on tag TOK(n): a 4-byte big-endian frame
 * number saying "send me frame f".  The consumer sends tokens 0..depth-1 at creation and
 * token f + depth when it takes frame f, so a producer never runs more than depth frames
 * ahead.  Deadlock freedom: a producer waiting for token f of node n needs its consumer to
 * have taken frame f - depth of n, which the consumer did while finishing frame f - depth,
 * before it could ask this producer for anything of frame f.
 *
 * Per-frame order: the tree's shape is fixed at creation (leaf v is render rank exec[v]),
 * but the visibility order of volume pieces changes as the camera moves.  comp_pipe_compose
 * takes the frame's order; at each operation the child whose leaves come first in it is
 * the front.  That is exact when every subtree's leaves are contiguous in the order, which
 * holds for the order of a kd tree with the same shape (part_order over a tree that gives
 * floor(k/2) leaves to its low side, with the identity order at creation); other orders
 * are refused. */
#include "render/compose/compose_int.h"

#include "core/mem.h"

#include <string.h>

struct comp_pipe {
    comm       *c;
    comp_params p;
    int        *order;            /* copy of p.order (or NULL) */
    comp_tplan  t;
    int         depth, me;
    unsigned    roles;
    int         next[3];          /* next frame of submit, compose, collect */
    image      *res;              /* per node: images kept on this rank between steps */
    unsigned char *have;
    int        *fpos;             /* per render rank: position in the frame's order */
    int        *fmin, *fmax, *fcnt; /* per node: first/last position, leaves below */
};

static int tag_data(const comp_pipe *pp, int n) { return pp->p.tag + 1 + n; }
static int tag_tok(const comp_pipe *pp, int n) { return pp->p.tag + 1 + pp->t.nodes + n; }

static int consumer(const comp_pipe *pp, int n)
{
    return pp->t.parent[n] >= 0 ? pp->t.exec[pp->t.parent[n]] : pp->p.root;
}

static int send_token(comp_pipe *pp, int n, int frame, mural_error *e)
{
    uint8_t b[4] = { (uint8_t)(frame >> 24), (uint8_t)(frame >> 16), (uint8_t)(frame >> 8),
                     (uint8_t)frame };
    int rc = comm_send(pp->c, pp->t.exec[n], tag_tok(pp, n), b, 4);
    return rc ? err_set(e, rc, "pipe: rank %d sending token %d of node %d: %s", pp->me, frame,
                        n, err_str(rc))
              : 0;
}

static int wait_token(comp_pipe *pp, int n, int frame, mural_error *e)
{
    uint8_t b[4];
    int from = consumer(pp, n);
    int rc = comm_recv_exact(pp->c, from, tag_tok(pp, n), b, 4, NULL);
    if (rc) return err_set(e, rc, "pipe: rank %d waiting for token %d of node %d from %d: %s",
                           pp->me, frame, n, from, err_str(rc));
    int got = (int)((uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 | (uint32_t)b[2] << 8 | b[3]);
    if (got != frame)
        return err_set(e, MURAL_EPROTO, "pipe: token for frame %d from %d, expected %d", got,
                       from, frame);
    return 0;
}

/* Delivers node n's image of `frame` to its consumer (or keeps it here). */
static int deliver(comp_pipe *pp, int n, int frame, image *im, mural_error *e)
{
    int dest = consumer(pp, n);
    if (dest == pp->me) {
        pp->res[n] = *im;
        pp->have[n] = 1;
        memset(im, 0, sizeof *im);
        return 0;
    }
    int rc = wait_token(pp, n, frame, e);
    img_rect frame_rect = { 0, 0, pp->p.width, pp->p.height };
    if (!rc) {
        rc = comp_send_piece(pp->c, dest, tag_data(pp, n), im, frame_rect, &pp->p);
        if (rc) err_set(e, rc, "pipe: rank %d sending node %d: %s", pp->me, n, err_str(rc));
    }
    image_fini(im);
    return rc;
}

/* Takes node n's image of `frame` (kept here or received, then the next token). */
static int take(comp_pipe *pp, int n, int frame, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (pp->t.exec[n] == pp->me) {
        if (!pp->have[n])
            return err_set(e, MURAL_EINVAL, "pipe: node %d of frame %d not produced yet", n, frame);
        *out = pp->res[n];
        memset(&pp->res[n], 0, sizeof pp->res[n]);
        pp->have[n] = 0;
        return 0;
    }
    img_rect frame_rect = { 0, 0, pp->p.width, pp->p.height };
    int rc = comp_recv_piece(pp->c, pp->t.exec[n], tag_data(pp, n), pp->p.op, frame_rect, out,
                             NULL, e);
    if (!rc) {
        /* the next token; if the producer has died meanwhile, this frame's image is in all
         * the same: the death shows at the next receive from it */
        uint8_t b[4];
        int next = frame + pp->depth;
        b[0] = (uint8_t)(next >> 24); b[1] = (uint8_t)(next >> 16);
        b[2] = (uint8_t)(next >> 8); b[3] = (uint8_t)next;
        rc = comm_send(pp->c, pp->t.exec[n], tag_tok(pp, n), b, 4);
        if (rc == MURAL_EPEER) rc = 0;
        else if (rc) err_set(e, rc, "pipe: rank %d sending token %d of node %d: %s", pp->me,
                             next, n, err_str(rc));
    }
    if (rc) image_fini(out);
    return rc;
}

int comp_pipe_create(comm *c, const comp_params *p, int depth, comp_pipe **out, mural_error *e)
{
    *out = NULL;
    int P = comm_size(c);
    if (!p || !comp_planes(p->op) || p->compositors < 1 || p->compositors >= P || depth < 1 ||
        depth > COMP_PIPE_MAX_DEPTH || p->root < 0 || p->root >= P || p->tag < 0 ||
        p->tag > COMM_TAG_MAX - COMP_PIPE_TAG_SPAN(P) || image_check_size(p->width, p->height) ||
        (p->wire != COMP_WIRE_RLE && p->wire != COMP_WIRE_RAW) || p->zlib < 0 || p->zlib > 9)
        return err_set(e, MURAL_EINVAL, "pipe: bad parameters");
    comp_pipe *pp = mem_calloc(1, sizeof *pp);
    if (!pp) return err_set(e, MURAL_ENOMEM, "pipe: out of memory");
    pp->c = c;
    pp->p = *p;
    pp->depth = depth;
    pp->me = comm_rank(c);
    int R = P - p->compositors, rc;
    if (p->order) {
        pp->order = mem_alloc_array((size_t)R, sizeof *pp->order);
        if (!pp->order) {
            mem_free(pp);
            return err_set(e, MURAL_ENOMEM, "pipe: out of memory");
        }
        memcpy(pp->order, p->order, (size_t)R * sizeof *pp->order);
        int *seen = mem_calloc((size_t)R, sizeof *seen);
        int bad = !seen;
        for (int i = 0; !bad && i < R; i++) {
            if (pp->order[i] < 0 || pp->order[i] >= R || seen[pp->order[i]]) bad = 1;
            else seen[pp->order[i]] = 1;
        }
        mem_free(seen);
        if (bad) {
            comp_pipe_destroy(pp);
            return err_set(e, MURAL_EINVAL, "pipe: order is not a permutation of 0..%d", R - 1);
        }
        pp->p.order = pp->order;
    }
    rc = comp_tplan_init(&pp->t, &pp->p, P, e);
    if (rc) {
        mem_free(pp->order);
        mem_free(pp);
        return rc;
    }
    pp->res = mem_calloc((size_t)pp->t.nodes, sizeof *pp->res);
    pp->have = mem_calloc((size_t)pp->t.nodes, 1);
    pp->fpos = mem_alloc_array((size_t)R, sizeof *pp->fpos);
    pp->fmin = mem_alloc_array((size_t)pp->t.nodes, sizeof *pp->fmin);
    pp->fmax = mem_alloc_array((size_t)pp->t.nodes, sizeof *pp->fmax);
    pp->fcnt = mem_alloc_array((size_t)pp->t.nodes, sizeof *pp->fcnt);
    if (!pp->res || !pp->have || !pp->fpos || !pp->fmin || !pp->fmax || !pp->fcnt) {
        comp_pipe_destroy(pp);
        return err_set(e, MURAL_ENOMEM, "pipe: out of memory");
    }
    if (pp->me < R) pp->roles |= COMP_ROLE_RENDER;
    for (int i = 0; i < pp->t.npost; i++)
        if (pp->t.exec[pp->t.post[i]] == pp->me) pp->roles |= COMP_ROLE_COMPOSE;
    if (pp->me == p->root) pp->roles |= COMP_ROLE_ROOT;
    /* the first tokens, for every edge this rank consumes from another rank */
    for (int n = 0; n < pp->t.nodes; n++) {
        if (consumer(pp, n) != pp->me || pp->t.exec[n] == pp->me) continue;
        for (int f = 0; f < depth; f++) {
            rc = send_token(pp, n, f, e);
            if (rc) {
                comp_pipe_destroy(pp);
                return rc;
            }
        }
    }
    *out = pp;
    return 0;
}

unsigned comp_pipe_roles(const comp_pipe *pp) { return pp->roles; }

static int check_step(comp_pipe *pp, unsigned role, int which, int frame, mural_error *e)
{
    if (!(pp->roles & role))
        return err_set(e, MURAL_EINVAL, "pipe: rank %d has no role %u", pp->me, role);
    if (frame != pp->next[which])
        return err_set(e, MURAL_EINVAL, "pipe: rank %d: frame %d, expected %d", pp->me, frame,
                       pp->next[which]);
    return 0;
}

int comp_pipe_submit(comp_pipe *pp, int frame, const image *in, mural_error *e)
{
    int rc = check_step(pp, COMP_ROLE_RENDER, 0, frame, e);
    if (rc) return rc;
    img_rect fr = { 0, 0, pp->p.width, pp->p.height };
    unsigned need = comp_planes(pp->p.op);
    image copy = { 0 };
    if (in->width > 0) {
        if ((in->planes & need) != need || !comp_rect_inside(image_rect(in), fr))
            return err_set(e, MURAL_EINVAL, "pipe: rank %d: sub-image outside the frame or "
                           "without the planes", pp->me);
        rc = image_crop(in, fr, &copy);
        if (rc) return err_set(e, rc, "pipe: out of memory");
    }
    int leaf = comp_tplan_leaf_of(&pp->t, pp->me);
    if (consumer(pp, leaf) == pp->me && pp->have[leaf]) {
        image_fini(&copy);
        return err_set(e, MURAL_EINVAL, "pipe: collect frame %d first", frame - 1);
    }
    rc = deliver(pp, leaf, frame, &copy, e);
    if (!rc) pp->next[0]++;
    return rc;
}

/* Positions of every node's leaves in `order` (NULL: the creation order, leaf v at v).
 * Errors: MURAL_EINVAL (not a permutation, or a subtree not contiguous in it). */
static int frame_positions(comp_pipe *pp, const int *order, mural_error *e)
{
    const comp_tplan *t = &pp->t;
    int R = t->R;
    if (!order) {
        for (int v = 0; v < R; v++) pp->fpos[t->exec[v]] = v;
    } else {
        for (int r = 0; r < R; r++) pp->fpos[r] = -1;
        for (int i = 0; i < R; i++) {
            if (order[i] < 0 || order[i] >= R || pp->fpos[order[i]] >= 0)
                return err_set(e, MURAL_EINVAL, "pipe: frame order is not a permutation of 0..%d",
                               R - 1);
            pp->fpos[order[i]] = i;
        }
    }
    for (int v = 0; v < R; v++) {
        pp->fmin[v] = pp->fmax[v] = pp->fpos[t->exec[v]];
        pp->fcnt[v] = 1;
    }
    for (int i = 0; i < t->npost; i++) {          /* children before parents */
        int n = t->post[i], l = t->left[n], r = t->right[n];
        pp->fmin[n] = pp->fmin[l] < pp->fmin[r] ? pp->fmin[l] : pp->fmin[r];
        pp->fmax[n] = pp->fmax[l] > pp->fmax[r] ? pp->fmax[l] : pp->fmax[r];
        pp->fcnt[n] = pp->fcnt[l] + pp->fcnt[r];
        if (pp->fmax[n] - pp->fmin[n] + 1 != pp->fcnt[n])
            return err_set(e, MURAL_EINVAL, "pipe: frame order splits the subtree of operation %d "
                           "(its leaves are not consecutive)", n);
    }
    return 0;
}

int comp_pipe_compose(comp_pipe *pp, int frame, const int *order, mural_error *e)
{
    int rc = check_step(pp, COMP_ROLE_COMPOSE, 1, frame, e);
    if (rc) return rc;
    if (pp->have[pp->t.root_node] && pp->t.exec[pp->t.root_node] == pp->me)
        return err_set(e, MURAL_EINVAL, "pipe: collect frame %d first", frame - 1);
    if ((rc = frame_positions(pp, order, e)) != 0) return rc;
    img_rect fr = { 0, 0, pp->p.width, pp->p.height };
    for (int i = 0; i < pp->t.npost; i++) {
        int n = pp->t.post[i];
        if (pp->t.exec[n] != pp->me) continue;
        image left, right;
        rc = take(pp, pp->t.left[n], frame, &left, e);
        if (rc) return rc;
        rc = take(pp, pp->t.right[n], frame, &right, e);
        /* the right child is in front when its leaves come first in this frame's order */
        int right_front = pp->fmin[pp->t.right[n]] < pp->fmin[pp->t.left[n]];
        if (!rc) rc = comp_merge(&left, &right, fr, pp->p.op, right_front, NULL);
        image_fini(&right);
        if (rc) {
            image_fini(&left);
            return rc == MURAL_ENOMEM ? err_set(e, rc, "pipe: out of memory") : rc;
        }
        rc = deliver(pp, n, frame, &left, e);
        if (rc) return rc;
    }
    pp->next[1]++;
    return 0;
}

int comp_pipe_collect(comp_pipe *pp, int frame, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    int rc = check_step(pp, COMP_ROLE_ROOT, 2, frame, e);
    if (rc) return rc;
    image top;
    rc = take(pp, pp->t.root_node, frame, &top, e);
    if (rc) return rc;
    rc = image_init(out, pp->p.width, pp->p.height, comp_planes(pp->p.op));
    if (!rc && top.width > 0) image_blit(out, &top);
    image_fini(&top);
    if (rc) return err_set(e, rc, "pipe: out of memory");
    pp->next[2]++;
    return 0;
}

void comp_pipe_destroy(comp_pipe *pp)
{
    if (!pp) return;
    if (pp->res)
        for (int n = 0; n < pp->t.nodes; n++) image_fini(&pp->res[n]);
    mem_free(pp->res);
    mem_free(pp->have);
    mem_free(pp->fpos);
    mem_free(pp->fmin);
    mem_free(pp->fmax);
    mem_free(pp->fcnt);
    comp_tplan_fini(&pp->t);
    mem_free(pp->order);
    mem_free(pp);
}

int comp_pipe_top_rank(const comp_params *p, int size)
{
    if (!p || p->compositors < 1 || p->compositors >= size) return -1;
    comp_tplan t;
    if (comp_tplan_init(&t, p, size, NULL) != 0) return -1;
    int top = t.exec[t.root_node];
    comp_tplan_fini(&t);
    return top;
}
