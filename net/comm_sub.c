/* Sub communicators (see comm_sub.h): rank and tag translation onto the parent's vtable.
 * The generic wrappers in comm.c have checked sub ranks and sub tags; here they become
 * parent ranks and parent tags and go straight to the parent's implementation, with the
 * sub communicator's own timeout. */
#include "net/comm_sub.h"

#include "core/clock.h"
#include "core/err.h"
#include "core/mem.h"

#include <string.h>

typedef struct scomm {
    comm  base;          /* first, so a comm* is an scomm* */
    comm *parent;
    int  *map;           /* sub rank -> parent rank */
    int  *inv;           /* parent rank -> sub rank, -1 for non-members */
    int   offset;
} scomm;

static int sub_send(comm *c, int dest, int tag, const void *buf, size_t len)
{
    scomm *s = (scomm *)c;
    if (tag > COMM_TAG_MAX - s->offset) return MURAL_EINVAL;
    int rc = s->parent->ops->send(s->parent, s->map[dest], tag + s->offset, buf, len);
    if (rc == 0) {
        s->parent->bytes_sent += len;
        s->parent->msgs_sent++;
    }
    return rc;
}

static int sub_recv(comm *c, int src, int tag, double timeout, void **buf, size_t *len,
                    int *from)
{
    scomm *s = (scomm *)c;
    if (tag > COMM_TAG_MAX - s->offset) return MURAL_EINVAL;
    int psrc = src == COMM_ANY ? COMM_ANY : s->map[src];
    double until = timeout >= 0 ? clock_now() + timeout : 0;
    for (;;) {
        int who = -1;
        double left = timeout;
        if (timeout >= 0) {
            left = until - clock_now();
            if (left < 0) left = 0;
        }
        int rc = s->parent->ops->recv(s->parent, psrc, tag + s->offset, left, buf, len, &who);
        int mine = who >= 0 && who < s->parent->size ? s->inv[who] : -1;
        if (rc == 0 && mine < 0) {          /* a non-member used our tags: drop it */
            mem_free(*buf);
            *buf = NULL;
            *len = 0;
            continue;
        }
        if (rc == MURAL_EPEER && psrc == COMM_ANY && who >= 0 && mine < 0)
            continue;                       /* a non-member died: not our business */
        if (rc == 0) {
            s->parent->bytes_recv += *len;
            s->parent->msgs_recv++;
        }
        *from = mine;
        return rc;
    }
}

static void sub_destroy(comm *c)
{
    scomm *s = (scomm *)c;
    mem_free(s->map);
    mem_free(s->inv);
    mem_free(s);
}

static int sub_alive(comm *c, int rank)
{
    scomm *s = (scomm *)c;
    return comm_peer_alive(s->parent, s->map[rank]);
}

static const comm_ops sub_ops = { "sub", sub_send, sub_recv, sub_destroy, sub_alive };

int comm_sub_create(comm *parent, const int *map, int n, int tag_offset, comm **out)
{
    *out = NULL;
    if (!parent || !map || n < 1 || n > parent->size || tag_offset < 0 ||
        tag_offset > COMM_TAG_MAX)
        return MURAL_EINVAL;
    scomm *s = mem_calloc(1, sizeof *s);
    if (!s) return MURAL_ENOMEM;
    s->map = mem_alloc_array((size_t)n, sizeof *s->map);
    s->inv = mem_alloc_array((size_t)parent->size, sizeof *s->inv);
    if (!s->map || !s->inv) {
        sub_destroy(&s->base);
        return MURAL_ENOMEM;
    }
    for (int r = 0; r < parent->size; r++) s->inv[r] = -1;
    int me = -1;
    for (int i = 0; i < n; i++) {
        if (map[i] < 0 || map[i] >= parent->size || s->inv[map[i]] >= 0) {
            sub_destroy(&s->base);
            return MURAL_EINVAL;
        }
        s->map[i] = map[i];
        s->inv[map[i]] = i;
        if (map[i] == parent->rank) me = i;
    }
    if (me < 0) {
        sub_destroy(&s->base);
        return MURAL_EINVAL;
    }
    s->parent = parent;
    s->offset = tag_offset;
    s->base.ops = &sub_ops;
    s->base.rank = me;
    s->base.size = n;
    s->base.timeout = parent->timeout;
    *out = &s->base;
    return 0;
}

int comm_sub_parent_rank(const comm *c, int r)
{
    if (!c || c->ops != &sub_ops || r < 0 || r >= c->size) return -1;
    return ((const scomm *)c)->map[r];
}
