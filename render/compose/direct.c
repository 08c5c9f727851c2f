/* Direct send: the frame is cut into P bands of rows, rank i owns band i; every rank sends
 * each owner the part of its sub-image inside that owner's band (an empty piece when they do
 * not meet, so owners know when they have everything), each owner composites the P pieces
 * of its band in visibility order, and the bands are gathered at the root.
 *
 * Each rank sends at most its own sub-image once in total plus its band; it receives P-1
 * pieces.  Owners take pieces in any arrival order (COMM_ANY) and composite only once all
 * are in, front to back, so the result does not depend on timing. */
#include "render/compose/compose_int.h"

#include "core/mem.h"

#include <string.h>

int comp_direct_run(comm *c, const comp_params *p, const image *in, image *out,
                    comp_stats *st, mural_error *e);

static img_rect band(const comp_params *p, int P, int i)
{
    int y0 = (int)((long long)i * p->height / P), y1 = (int)((long long)(i + 1) * p->height / P);
    img_rect r = { 0, y0, p->width, y1 - y0 };
    if (r.h <= 0) r.w = r.h = 0;
    return r;
}

int comp_direct_run(comm *c, const comp_params *p, const image *in, image *out,
                    comp_stats *st, mural_error *e)
{
    int P = comm_size(c), me = comm_rank(c), rc = 0;
    img_rect mine = band(p, P, me);
    image *pieces = mem_calloc((size_t)P, sizeof *pieces);
    int *got = mem_calloc((size_t)P, sizeof *got);
    img_rect *regions = mem_alloc_array((size_t)P, sizeof *regions);
    image acc = { 0 };
    if (!pieces || !got || !regions) {
        rc = err_set(e, MURAL_ENOMEM, "direct: out of memory");
        goto done;
    }
    for (int i = 0; i < P; i++) {
        regions[i] = band(p, P, i);
        if (i == me) continue;
        rc = comp_send_piece(c, i, p->tag, in, regions[i], p);
        if (rc) {
            err_set(e, rc, "direct: rank %d sending to %d: %s", me, i, err_str(rc));
            goto done;
        }
    }
    if (in->width > 0 && !rect_empty(rect_intersect(image_rect(in), mine))) {
        rc = image_crop(in, mine, &pieces[me]);
        if (rc) {
            err_set(e, rc, "direct: out of memory");
            goto done;
        }
    }
    got[me] = 1;
    for (int k = 1; k < P; k++) {
        image piece;
        int from = -1;
        /* An any-source receive reports each peer's death once, even when that peer had
         * sent everything it owed (its death then means nothing here, and is skipped), so
         * a missing peer known to be dead is asked by name: its piece if it sent one before
         * dying, else MURAL_EPEER at once. */
        int src = COMM_ANY;
        for (int i = 0; i < P && src == COMM_ANY; i++)
            if (!got[i] && !comm_peer_alive(c, i)) src = i;
        rc = comp_recv_piece(c, src, p->tag, p->op, mine, &piece, &from, e);
        if (rc == MURAL_EPEER && src == COMM_ANY && from >= 0 && from < P && got[from]) {
            k--;
            continue;
        }
        if (rc) goto done;
        if (got[from]) {
            image_fini(&piece);
            rc = err_set(e, MURAL_EPROTO, "direct: rank %d sent two pieces", from);
            goto done;
        }
        got[from] = 1;
        pieces[from] = piece;
    }
    if (!rect_empty(mine)) {
        rc = image_init(&acc, mine.w, mine.h, comp_planes(p->op));
        if (rc) {
            err_set(e, rc, "direct: out of memory");
            goto done;
        }
        acc.x = mine.x;
        acc.y = mine.y;
        /* front to back: each later piece lies behind everything blended so far */
        for (int v = 0; v < P; v++) {
            int r = p->order ? p->order[v] : v;
            st->pixels_blended += (uint64_t)comp_blend(&acc, &pieces[r], p->op, 0);
        }
    }
    rc = comp_gather(c, p, &acc, regions, p->tag + 1, out, st, e);
done:
    if (pieces)
        for (int i = 0; i < P; i++) image_fini(&pieces[i]);
    image_fini(&acc);
    mem_free(pieces);
    mem_free(got);
    mem_free(regions);
    return rc;
}
