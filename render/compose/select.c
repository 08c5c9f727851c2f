/* The table of compositing strategies and the one door into them, comp_run: it checks the
 * arguments once for every strategy, times the call and counts the bytes sent, so the
 * strategies themselves hold only their algorithm. */
#include "render/compose/compose_int.h"

#include "core/clock.h"
#include "core/mem.h"
#include "core/prec.h"

#include <string.h>

int comp_direct_run(comm *c, const comp_params *p, const image *in, image *out,
                    comp_stats *st, mural_error *e);
int comp_bswap_run(comm *c, const comp_params *p, const image *in, image *out,
                   comp_stats *st, mural_error *e);
int comp_tree_run(comm *c, const comp_params *p, const image *in, image *out,
                  comp_stats *st, mural_error *e);

static const comp_strategy strategies[] = {
    { COMP_DIRECT, "direct", COMP_CAP_DEPTH | COMP_CAP_OVER | COMP_CAP_ANY_P, comp_direct_run },
    { COMP_BSWAP, "bswap", COMP_CAP_DEPTH | COMP_CAP_OVER | COMP_CAP_ANY_P, comp_bswap_run },
    { COMP_TREE, "tree",
      COMP_CAP_DEPTH | COMP_CAP_OVER | COMP_CAP_ANY_P | COMP_CAP_COMPOSITORS, comp_tree_run },
};
#define NSTRAT ((int)(sizeof strategies / sizeof strategies[0]))

int comp_strategy_count(void) { return NSTRAT; }

const comp_strategy *comp_strategy_at(int i)
{
    return i >= 0 && i < NSTRAT ? &strategies[i] : NULL;
}

const comp_strategy *comp_strategy_get(int id)
{
    for (int i = 0; i < NSTRAT; i++)
        if (strategies[i].id == id) return &strategies[i];
    return NULL;
}

const comp_strategy *comp_strategy_find(const char *name)
{
    for (int i = 0; name && i < NSTRAT; i++)
        if (strcmp(strategies[i].name, name) == 0) return &strategies[i];
    return NULL;
}

static int check(const comp_strategy *s, comm *c, const comp_params *p, const image *in,
                 mural_error *e)
{
    int P = comm_size(c), me = comm_rank(c);
    if (!comp_planes(p->op)) return err_set(e, MURAL_EINVAL, "compose: unknown operator %d", p->op);
    if (!(s->caps & (p->op == COMP_DEPTH ? COMP_CAP_DEPTH : COMP_CAP_OVER)))
        return err_set(e, MURAL_EINVAL, "compose %s: operator %d not supported", s->name, p->op);
    if (image_check_size(p->width, p->height))
        return err_set(e, MURAL_EINVAL, "compose: frame %dx%d", p->width, p->height);
    if (p->root < 0 || p->root >= P)
        return err_set(e, MURAL_EINVAL, "compose: root %d of %d ranks", p->root, P);
    if (p->tag < 0 || p->tag > COMM_TAG_MAX - COMP_TAG_SPAN(P))
        return err_set(e, MURAL_EINVAL, "compose: tag %d out of range", p->tag);
    if (p->compositors < 0 || p->compositors >= P ||
        (p->compositors > 0 && !(s->caps & COMP_CAP_COMPOSITORS)) || p->ops_per_task < 0)
        return err_set(e, MURAL_EINVAL, "compose %s: %d compositors of %d ranks", s->name,
                       p->compositors, P);
    if (p->wire != COMP_WIRE_RLE && p->wire != COMP_WIRE_RAW)
        return err_set(e, MURAL_EINVAL, "compose: unknown wire codec %d", p->wire);
    if (p->precision < 0 || p->precision > PREC_U8)
        return err_set(e, MURAL_EINVAL, "compose: unknown wire precision %d", p->precision);
    if (p->zlib < 0 || p->zlib > 9)
        return err_set(e, MURAL_EINVAL, "compose: zlib level %d, expected 0..9", p->zlib);
    int R = P - p->compositors;
    if (p->order) {
        int *seen = mem_calloc((size_t)R, sizeof *seen);
        if (!seen) return err_set(e, MURAL_ENOMEM, "compose: out of memory");
        int bad = 0;
        for (int i = 0; i < R; i++) {
            if (p->order[i] < 0 || p->order[i] >= R || seen[p->order[i]]) bad = 1;
            else seen[p->order[i]] = 1;
        }
        mem_free(seen);
        if (bad) return err_set(e, MURAL_EINVAL, "compose: order is not a permutation of 0..%d", R - 1);
    }
    if (me < R && in->width > 0) {
        unsigned need = comp_planes(p->op);
        img_rect frame = { 0, 0, p->width, p->height };
        if ((in->planes & need) != need)
            return err_set(e, MURAL_EINVAL, "compose: rank %d: sub-image lacks the planes", me);
        if (image_check_size(in->width, in->height) || !comp_rect_inside(image_rect(in), frame))
            return err_set(e, MURAL_EINVAL,
                           "compose: rank %d: sub-image %d,%d %dx%d outside the %dx%d frame",
                           me, in->x, in->y, in->width, in->height, p->width, p->height);
    }
    return 0;
}

int comp_run(const comp_strategy *s, comm *c, const comp_params *p, const image *in,
             image *out, comp_stats *st, mural_error *e)
{
    memset(out, 0, sizeof *out);
    comp_stats local;
    if (!st) st = &local;
    memset(st, 0, sizeof *st);
    if (!s || !c || !p || !in) return err_set(e, MURAL_EINVAL, "compose: NULL argument");
    int rc = check(s, c, p, in, e);
    if (rc) return rc;
    uint64_t b0 = comm_bytes_sent(c), m0 = comm_msgs_sent(c);
    double t0 = clock_now();
    rc = s->entry(c, p, in, out, st, e);
    st->seconds = clock_now() - t0;
    st->bytes_sent = comm_bytes_sent(c) - b0;
    st->msgs_sent = comm_msgs_sent(c) - m0;
    if (rc) image_fini(out);
    else if (comm_rank(c) != p->root && NEVER(out->width != 0)) image_fini(out);
    return rc;
}
