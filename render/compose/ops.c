/* The compositing operators and the helpers every strategy shares.
 *
 * Depth: a fragment is taken when it is nearer, or equally near and ahead in visibility
 * order; depths >= 1 (and NaN) are empty and never taken, so a clear pixel never
 * overwrites anything and results do not depend on how pieces are grouped.
 * Over (premultiplied, front to back): out = front + (1 - front.a) * back, per channel. */
#include "render/compose/compose_int.h"

#include "core/mem.h"

#include <string.h>

unsigned comp_planes(int op)
{
    return op == COMP_DEPTH ? (IMG_RGBA8 | IMG_DEPTH) : op == COMP_OVER ? IMG_RGBAF : 0u;
}

img_rect comp_rect_union(img_rect a, img_rect b)
{
    if (rect_empty(a)) return rect_empty(b) ? (img_rect){ 0, 0, 0, 0 } : b;
    if (rect_empty(b)) return a;
    int x0 = a.x < b.x ? a.x : b.x, y0 = a.y < b.y ? a.y : b.y;
    int x1 = a.x + a.w > b.x + b.w ? a.x + a.w : b.x + b.w;
    int y1 = a.y + a.h > b.y + b.h ? a.y + a.h : b.y + b.h;
    return (img_rect){ x0, y0, x1 - x0, y1 - y0 };
}

int comp_rect_inside(img_rect in, img_rect out)
{
    if (rect_empty(in)) return 1;
    if (rect_empty(out)) return 0;
    return in.x >= out.x && in.y >= out.y && (long)in.x + in.w <= (long)out.x + out.w &&
           (long)in.y + in.h <= (long)out.y + out.h;
}

int comp_acc_reshape(image *acc, img_rect r, unsigned planes)
{
    if (rect_empty(r)) {
        image_fini(acc);
        return 0;
    }
    if (acc->width > 0 && acc->x == r.x && acc->y == r.y && acc->width == r.w &&
        acc->height == r.h)
        return 0;
    image n;
    int rc = image_init(&n, r.w, r.h, planes);
    if (rc) return rc;
    n.x = r.x;
    n.y = r.y;
    if (acc->width > 0) image_blit(&n, acc);
    image_fini(acc);
    *acc = n;
    return 0;
}

long comp_blend(image *acc, const image *piece, int op, int piece_in_front)
{
    if (acc->width <= 0 || piece->width <= 0) return 0;
    img_rect r = rect_intersect(image_rect(acc), image_rect(piece));
    if (rect_empty(r)) return 0;
    for (int row = 0; row < r.h; row++) {
        size_t a = (size_t)(r.y - acc->y + row) * (size_t)acc->width + (size_t)(r.x - acc->x);
        size_t p = (size_t)(r.y - piece->y + row) * (size_t)piece->width +
                   (size_t)(r.x - piece->x);
        if (op == COMP_DEPTH) {
            const float *pd = piece->depth + p;
            float *ad = acc->depth + a;
            for (int x = 0; x < r.w; x++) {
                float d = pd[x];
                if (!(d < 1.0f)) continue;
                /* the order-free tie rule (core/image.h): piece_in_front does not matter */
                uint8_t *ac = acc->rgba8 + 4 * (a + (size_t)x);
                const uint8_t *pc = piece->rgba8 + 4 * (p + (size_t)x);
                if (!img_depth_wins(d, pc, ad[x], ac)) continue;
                ad[x] = d;
                memcpy(ac, pc, 4);
            }
        } else {
            float *ac = acc->rgbaf + 4 * a;
            const float *pc = piece->rgbaf + 4 * p;
            for (int x = 0; x < r.w; x++, ac += 4, pc += 4) {
                if (piece_in_front) {
                    float t = 1.0f - pc[3];
                    for (int k = 0; k < 4; k++) ac[k] = pc[k] + t * ac[k];
                } else {
                    float t = 1.0f - ac[3];
                    for (int k = 0; k < 4; k++) ac[k] = ac[k] + t * pc[k];
                }
            }
        }
    }
    return (long)r.w * r.h;
}

int comp_merge(image *acc, const image *piece, img_rect keep, int op, int piece_in_front,
               comp_stats *st)
{
    img_rect mine = acc->width > 0 ? rect_intersect(image_rect(acc), keep) : (img_rect){ 0 };
    img_rect theirs = piece->width > 0 ? image_rect(piece) : (img_rect){ 0 };
    int rc = comp_acc_reshape(acc, comp_rect_union(mine, theirs), comp_planes(op));
    if (rc) return rc;
    long n = comp_blend(acc, piece, op, piece_in_front);
    if (st) st->pixels_blended += (uint64_t)n;
    return 0;
}

void comp_positions(const comp_params *p, int n, int *pos)
{
    for (int i = 0; i < n; i++) pos[p->order ? p->order[i] : i] = i;
}

int comp_gather(comm *c, const comp_params *p, const image *acc, const img_rect *regions,
                int tag, image *out, comp_stats *st, mural_error *e)
{
    int me = comm_rank(c), P = comm_size(c);
    (void)st;
    if (me != p->root) {
        if (rect_empty(regions[me])) return 0;
        int rc = comp_send_piece(c, p->root, tag, acc, regions[me], p);
        return rc ? err_set(e, rc, "rank %d: sending to root %d: %s", me, p->root,
                            err_str(rc))
                  : 0;
    }
    int rc = image_init(out, p->width, p->height, comp_planes(p->op));
    if (rc) return err_set(e, rc, "root: frame %dx%d: %s", p->width, p->height, err_str(rc));
    if (acc->width > 0) {
        image mine;
        if (!rect_empty(rect_intersect(regions[me], image_rect(acc)))) {
            rc = image_crop(acc, regions[me], &mine);
            if (rc) goto fail;
            image_blit(out, &mine);
            image_fini(&mine);
        }
    }
    for (int r = 0; r < P; r++) {
        if (r == me || rect_empty(regions[r])) continue;
        image piece;
        rc = comp_recv_piece(c, r, tag, p->op, regions[r], &piece, NULL, e);
        if (rc) goto fail;
        if (piece.width > 0) image_blit(out, &piece);
        image_fini(&piece);
    }
    return 0;
fail:
    image_fini(out);
    return rc;
}

int comp_reference(const comp_params *p, const image *pieces, int n, image *out)
{
    memset(out, 0, sizeof *out);
    if (!p || !pieces || n < 1 || !comp_planes(p->op)) return MURAL_EINVAL;
    int rc = image_init(out, p->width, p->height, comp_planes(p->op));
    if (rc) return rc;
    for (int i = 0; i < n; i++) {
        const image *im = &pieces[p->order ? p->order[i] : i];
        if (im->width <= 0) continue;
        if ((im->planes & comp_planes(p->op)) != comp_planes(p->op)) {
            image_fini(out);
            return MURAL_EINVAL;
        }
        comp_blend(out, im, p->op, 0);
    }
    return 0;
}
