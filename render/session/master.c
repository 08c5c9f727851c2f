/* A session's tasks and one render on them (render/session/master.h). */
#include "render/session/master.h"
#include "core/clock.h"
#include "core/mem.h"
#include "net/comm_vm.h"

#include <string.h>

struct sess_master {
    vm            *ses;
    int            n;                 /* slots: collector, P nodes, C compositors */
    int            P, C;
    int           *tids;
    unsigned char *alive;
    int            epoch;
};

int sess_master_slots(const sess_master *m) { return m->n; }
int sess_master_nodes(const sess_master *m) { return m->P; }
int sess_master_compositors(const sess_master *m) { return m->C; }

/* Reads the death notices that came (SESS_NOTIFY_TAG). */
static void read_deaths(sess_master *m)
{
    vm_msg *msg;
    while (vm_nrecv(m->ses, VM_ANY, SESS_NOTIFY_TAG, &msg) == 0) {
        int32_t tid = 0;
        wire_get_i32(&msg->rd, &tid, NULL);
        for (int i = 0; i < m->n; i++)
            if (m->tids[i] == tid) m->alive[i] = 0;
        vm_msg_free(m->ses, msg);
    }
}

int sess_master_slot(sess_master *m, int i, int *tid)
{
    read_deaths(m);
    if (i < 0 || i >= m->n) return 0;
    if (tid) *tid = m->tids[i];
    return m->alive[i];
}

int sess_master_living_nodes(sess_master *m)
{
    read_deaths(m);
    int k = 0;
    for (int i = 1; i <= m->P; i++) k += m->alive[i];
    return k;
}

int sess_master_open(vm *ses, const char *program, char *const argv[], int nodes,
                     int compositors, sess_master **out, mural_error *e)
{
    *out = NULL;
    if (nodes < 1 || compositors < 0 || nodes > 4096 || compositors > 4096)
        return err_set(e, MURAL_EINVAL, "a session needs 1..4096 nodes");
    sess_master *m = mem_calloc(1, sizeof *m);
    if (!m) return err_set(e, MURAL_ENOMEM, "out of memory");
    m->ses = ses;
    m->P = nodes;
    m->C = compositors;
    m->n = 1 + nodes + compositors;
    m->tids = mem_calloc((size_t)m->n, sizeof *m->tids);
    m->alive = mem_calloc((size_t)m->n, 1);
    if (!m->tids || !m->alive) {
        sess_master_close(m);
        return err_set(e, MURAL_ENOMEM, "out of memory");
    }
    int started = vm_spawn(ses, program, argv, -1, m->n, m->tids);
    for (int i = 0; i < m->n; i++) m->alive[i] = m->tids[i] > 0;
    if (started != m->n) {
        int rc = err_set(e, MURAL_EPEER, "started %d of %d tasks: %s", started < 0 ? 0 : started,
                         m->n, vm_error(ses));
        sess_master_close(m);
        return rc;
    }
    int rc = vm_notify(ses, VM_NOTIFY_EXIT, SESS_NOTIFY_TAG, m->tids, m->n);
    if (rc) {
        err_set(e, rc, "cannot watch the tasks: %s", vm_error(ses));
        sess_master_close(m);
        return rc;
    }
    *out = m;
    return 0;
}

void sess_master_close(sess_master *m)
{
    if (!m) return;
    for (int i = 0; m->alive && i < m->n; i++)
        if (m->alive[i] && m->tids[i] > 0) {
            vm_initsend(m->ses);
            vm_send(m->ses, m->tids[i], SESS_A_QUIT);
        }
    mem_free(m->tids);
    mem_free(m->alive);
    mem_free(m);
}

int sess_master_can_render(sess_master *m, const run_params *p, mural_error *e)
{
    read_deaths(m);
    if (!m->alive[0]) return err_set(e, MURAL_EPEER, "the collector (task t%d) was lost; "
                                     "`open` again", m->tids[0]);
    int P = sess_master_living_nodes(m);
    if (P < 1) return err_set(e, MURAL_EPEER, "every render node was lost; `open` again");
    if (p->mode == RUN_SORT_LAST) {
        /* without compositors the master partitions anew for the living nodes at every
         * render; the compositing tree's layout is fixed at open */
        for (int i = 1; p->compositors > 0 && i < m->n; i++)
            if (!m->alive[i])
                return err_set(e, MURAL_EPEER, "%s task t%d was lost and sort-last with "
                               "compositors cannot go on without it; `open` again",
                               i <= m->P ? "render node" : "compositor", m->tids[i]);
        if (p->compositors != m->C)
            return err_set(e, MURAL_EINVAL, "the session was opened with %d compositors, "
                           "the parameters ask for %d; `open` again", m->C, p->compositors);
    } else if (p->compositors) {
        return err_set(e, MURAL_EINVAL, "compositors need sort-last with compose tree");
    }
    return 0;
}

/* Each rank's answer on c after the run; a rank that does not answer within `wait` s or
 * dies is marked dead (ranks map to slots through slot_of). */
static void collect_acks(sess_master *m, comm *c, const int *slot_of, double wait,
                         sess_figures *figs)
{
    int n = comm_size(c), need = n - 1;
    unsigned char *got = mem_calloc((size_t)n, 1);
    if (!got) return;
    double until = clock_now() + wait;
    comm_set_timeout(c, 0.25);
    while (need > 0 && clock_now() < until) {
        void *buf = NULL;
        size_t len = 0;
        int from = -1;
        int rc = comm_recv(c, COMM_ANY, SESS_ACK_TAG, &buf, &len, &from);
        if (rc == MURAL_ETIMEDOUT) continue;
        if (rc == MURAL_EPEER && from > 0 && from < n) {
            if (!got[from]) { got[from] = 1; need--; }
            m->alive[slot_of[from]] = 0;
            continue;
        }
        if (rc) break;
        if (from > 0 && from < n && !got[from]) {
            got[from] = 1;
            need--;
            wire_reader r;
            wire_reader_init(&r, buf, len);
            sess_figures f;
            if (sess_get_figures(&r, &f) == 0 && figs) figs[slot_of[from]] = f;
        }
        mem_free(buf);
    }
    for (int r = 1; r < n; r++)
        if (!got[r] || !comm_peer_alive(c, r)) {
            if (!comm_peer_alive(c, r)) m->alive[slot_of[r]] = 0;
        }
    mem_free(got);
}

int sess_master_render(sess_master *m, const run_params *p, const run_source *src,
                       const run_sink *sink, const run_hooks *h, run_result *res,
                       sess_figures *figs, mural_error *e)
{
    int rc = sess_master_can_render(m, p, e);
    if (rc) return rc;
    for (int i = 0; figs && i < m->n; i++) { memset(&figs[i], 0, sizeof figs[i]); figs[i].code = -1; }
    /* ranks: 0 this launcher, 1 the collector, then the living nodes, then compositors */
    int *tids = mem_calloc((size_t)m->n + 1, sizeof *tids);
    int *slot_of = mem_calloc((size_t)m->n + 1, sizeof *slot_of);
    if (!tids || !slot_of) {
        mem_free(tids);
        mem_free(slot_of);
        return err_set(e, MURAL_ENOMEM, "out of memory");
    }
    int nr = 0;
    tids[nr++] = vm_mytid(m->ses);
    for (int i = 0; i < m->n; i++)
        if (m->alive[i]) { slot_of[nr] = i; tids[nr++] = m->tids[i]; }
    m->epoch = m->epoch % COMM_VM_EPOCH_MAX + 1;
    for (int r = 1; r < nr; r++) {
        wire_buf *b = vm_initsend(m->ses);
        wire_put_i32(b, m->epoch);
        wire_put_i32(b, nr);
        for (int k = 0; k < nr; k++) wire_put_i32(b, tids[k]);
        if (vm_send(m->ses, tids[r], SESS_A_RENDER) != 0) {
            m->alive[slot_of[r]] = 0;           /* gone since we looked: try again */
            mem_free(tids);
            mem_free(slot_of);
            return err_set(e, MURAL_EPEER, "task t%d is gone; render again to go on without "
                           "it", tids[r]);
        }
    }
    comm *c = NULL;
    rc = comm_vm_create_epoch(m->ses, tids, nr, 0, 1.0, m->epoch, &c);
    if (rc) {
        err_set(e, rc, "cannot set up the render: %s", err_str(rc));
    } else {
        rc = run_master_ex(c, p, src, sink, h, res, e);
        collect_acks(m, c, slot_of, p->timeout < 10 ? p->timeout : 10, figs);
        comm_destroy(c);
    }
    mem_free(tids);
    mem_free(slot_of);
    return rc;
}

int sess_master_figures(sess_master *m, int drop, sess_figures *figs)
{
    read_deaths(m);
    int asked = 0, answered = 0;
    for (int i = 0; i < m->n; i++) {
        memset(&figs[i], 0, sizeof figs[i]);
        figs[i].code = -1;
        if (!m->alive[i]) continue;
        vm_initsend(m->ses);
        if (vm_send(m->ses, m->tids[i], drop ? SESS_A_DROP : SESS_A_STATS) == 0) asked++;
        else m->alive[i] = 0;
    }
    for (int i = 0; i < m->n; i++) {
        if (!m->alive[i]) continue;
        vm_msg *msg;
        if (vm_recv(m->ses, m->tids[i], SESS_REPLY_TAG, 5.0, &msg) != 0) continue;
        if (sess_get_figures(&msg->rd, &figs[i]) == 0) answered++;
        vm_msg_free(m->ses, msg);
    }
    (void)asked;
    return answered;
}
