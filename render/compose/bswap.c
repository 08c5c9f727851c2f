/* Binary swap (Ma et al.): ranks pair up log2(P) times; at each stage both partners cut
 * their current region in half, keep one half, send the other half of what they hold to
 * the partner and composite what comes back, so after the last stage each of the P ranks
 * holds 1/P of the frame finished, which is gathered at the root.
 *
 * Ordering: ranks take part by their visibility position v (params.order), not their
 * rank, and stage s pairs positions differing in bit s (low bits first), so the two groups
 * that meet are always contiguous runs of the visibility order and the lower run is in
 * front: `over` stays correct (depth ties need no order: core/image.h's rule).
 *
 * Process counts that are not powers of two: with n2 the largest power of two <= P and
 * extra = P - n2, positions 2i and 2i+1 (i < extra) are folded first: 2i+1 sends its whole
 * sub-image to 2i and drops out, leaving n2 contiguous groups for the swap (the usual fold
 * of the extra ranks into a power-of-two group).
 *
 * Each rank sends only the part of its data inside the partner's half, clipped to the
 * bounding rectangle of what it holds, so sparse sub-images cost little. */
#include "render/compose/compose_int.h"

#include "core/mem.h"

#include <string.h>

int comp_bswap_run(comm *c, const comp_params *p, const image *in, image *out,
                   comp_stats *st, mural_error *e);

/* Halves of r: the longer side is cut, [0] the lower coordinates. */
static void halves(img_rect r, img_rect h[2])
{
    h[0] = h[1] = r;
    if (rect_empty(r)) {
        h[0] = h[1] = (img_rect){ 0, 0, 0, 0 };
        return;
    }
    if (r.w >= r.h) {
        h[0].w = r.w / 2;
        h[1].x = r.x + h[0].w;
        h[1].w = r.w - h[0].w;
    } else {
        h[0].h = r.h / 2;
        h[1].y = r.y + h[0].h;
        h[1].h = r.h - h[0].h;
    }
    for (int i = 0; i < 2; i++)
        if (rect_empty(h[i])) h[i] = (img_rect){ 0, 0, 0, 0 };
}

/* Region held by swap index w after all stages of an n2-rank swap of the frame. */
static img_rect final_region(const comp_params *p, int n2, int w)
{
    img_rect r = { 0, 0, p->width, p->height }, h[2];
    for (int s = 0; (1 << s) < n2; s++) {
        halves(r, h);
        r = h[(w >> s) & 1];
    }
    return r;
}

int comp_bswap_run(comm *c, const comp_params *p, const image *in, image *out,
                   comp_stats *st, mural_error *e)
{
    int P = comm_size(c), me = comm_rank(c), rc = 0;
    int n2 = 1;
    while (n2 * 2 <= P) n2 *= 2;
    int extra = P - n2;
    int *pos = mem_alloc_array((size_t)P, sizeof *pos);
    int *rank_of_w = mem_alloc_array((size_t)n2, sizeof *rank_of_w);
    img_rect *regions = mem_calloc((size_t)P, sizeof *regions);
    image acc = { 0 }, piece = { 0 };
    if (!pos || !rank_of_w || !regions) {
        rc = err_set(e, MURAL_ENOMEM, "bswap: out of memory");
        goto done;
    }
    comp_positions(p, P, pos);
    for (int w = 0; w < n2; w++) {
        int v = w < extra ? 2 * w : w + extra;
        rank_of_w[w] = p->order ? p->order[v] : v;
        regions[rank_of_w[w]] = final_region(p, n2, w);
    }
    img_rect frame = { 0, 0, p->width, p->height };
    if (in->width > 0) {
        rc = image_crop(in, frame, &acc);
        if (rc) {
            err_set(e, rc, "bswap: out of memory");
            goto done;
        }
    }
    int v = pos[me], w;
    if (v < 2 * extra) {
        int mate = p->order ? p->order[v ^ 1] : (v ^ 1);
        if (v & 1) {            /* folded: hand everything to the front neighbour */
            rc = comp_send_piece(c, mate, p->tag, &acc, frame, p);
            if (rc) {
                err_set(e, rc, "bswap: rank %d folding into %d: %s", me, mate, err_str(rc));
                goto done;
            }
            image_fini(&acc);
            w = -1;
        } else {
            rc = comp_recv_piece(c, mate, p->tag, p->op, frame, &piece, NULL, e);
            if (!rc) rc = comp_merge(&acc, &piece, frame, p->op, 0, st);
            image_fini(&piece);
            if (rc) goto done;
            w = v / 2;
        }
    } else {
        w = v - extra;
    }
    if (w >= 0) {
        img_rect region = frame, h[2];
        for (int s = 0; (1 << s) < n2; s++) {
            int bit = (w >> s) & 1, partner = rank_of_w[w ^ (1 << s)];
            halves(region, h);
            rc = comp_send_piece(c, partner, p->tag + 1 + s, &acc, h[1 - bit], p);
            if (rc) {
                err_set(e, rc, "bswap: rank %d sending to %d: %s", me, partner, err_str(rc));
                goto done;
            }
            rc = comp_recv_piece(c, partner, p->tag + 1 + s, p->op, h[bit], &piece, NULL, e);
            /* the lower swap index is the front group */
            if (!rc) rc = comp_merge(&acc, &piece, h[bit], p->op, bit == 1, st);
            image_fini(&piece);
            if (rc) {
                if (rc == MURAL_ENOMEM) err_set(e, rc, "bswap: out of memory");
                goto done;
            }
            region = h[bit];
        }
    }
    rc = comp_gather(c, p, &acc, regions, p->tag + P + 2, out, st, e);
done:
    image_fini(&acc);
    image_fini(&piece);
    mem_free(pos);
    mem_free(rank_of_w);
    mem_free(regions);
    return rc;
}
