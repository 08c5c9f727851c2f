/* The poll(2) event loop.  Registered events live in an array indexed by fd, grown on demand;
 * the pollfd array is rebuilt each iteration from it, up to the highest registered fd (O(that
 * fd), fine for the daemon's and a task's few dozen).  Timers
 * are an unsorted list, as in ae: finding the nearest is O(timers), and there are only a few
 * (handshake deadlines, kill grace periods). */
#include "net/ev.h"

#include <errno.h>
#include <poll.h>

#include "core/clock.h"
#include "core/err.h"
#include "core/mem.h"

typedef struct file_ev {
    int mask;
    ev_file_fn *rfn, *wfn;
    void *rud, *wud;
} file_ev;

typedef struct timer_ev {
    long long id;          /* -1 once deleted */
    double when;           /* clock_now() seconds */
    ev_timer_fn *fn;
    void *ud;
    struct timer_ev *next;
} timer_ev;

struct ev_loop {
    int setsize;              /* entries in ev and pfd (grows on demand) */
    int maxfd;                /* highest fd with a registered mask, or -1 */
    int running;              /* inside ev_run_once (a nested call is refused) */
    file_ev *ev;
    struct pollfd *pfd;
    timer_ev *timers;
    long long next_id;
    ev_hook_fn *before;
    void *before_ud;
};

ev_loop *ev_create(int setsize)
{
    if (setsize <= 0) return NULL;
    ev_loop *l = mem_calloc(1, sizeof *l);
    if (!l) return NULL;
    l->ev = mem_calloc((size_t)setsize, sizeof *l->ev);
    l->pfd = mem_calloc((size_t)setsize, sizeof *l->pfd);
    if (!l->ev || !l->pfd) { ev_destroy(l); return NULL; }
    l->setsize = setsize;
    l->maxfd = -1;
    return l;
}

void ev_destroy(ev_loop *l)
{
    if (!l) return;
    while (l->timers) {
        timer_ev *t = l->timers;
        l->timers = t->next;
        mem_free(t);
    }
    mem_free(l->ev);
    mem_free(l->pfd);
    mem_free(l);
}

/* Makes room for descriptor fd (doubling, at least to fd + 1). */
static int grow(ev_loop *l, int fd)
{
    int n = l->setsize;
    while (n <= fd) n = n > (1 << 28) ? fd + 1 : n * 2;
    file_ev *ev = mem_realloc(l->ev, (size_t)n * sizeof *ev);
    if (!ev) return MURAL_ENOMEM;
    l->ev = ev;
    struct pollfd *pfd = mem_realloc(l->pfd, (size_t)n * sizeof *pfd);
    if (!pfd) return MURAL_ENOMEM;
    l->pfd = pfd;
    for (int i = l->setsize; i < n; i++) l->ev[i] = (file_ev){ 0, NULL, NULL, NULL, NULL };
    l->setsize = n;
    return 0;
}

int ev_add_file(ev_loop *l, int fd, int mask, ev_file_fn *fn, void *ud)
{
    if (fd < 0) return MURAL_ERANGE;
    if (!(mask & (EV_READABLE | EV_WRITABLE))) return MURAL_EINVAL;
    if (fd >= l->setsize && grow(l, fd) != 0) return MURAL_ENOMEM;
    file_ev *f = &l->ev[fd];
    if (mask & EV_READABLE) { f->rfn = fn; f->rud = ud; }
    if (mask & EV_WRITABLE) { f->wfn = fn; f->wud = ud; }
    f->mask |= mask & (EV_READABLE | EV_WRITABLE);
    if (fd > l->maxfd) l->maxfd = fd;
    return 0;
}

void ev_del_file(ev_loop *l, int fd, int mask)
{
    if (fd < 0 || fd >= l->setsize) return;
    l->ev[fd].mask &= ~mask;
    while (l->maxfd >= 0 && !l->ev[l->maxfd].mask) l->maxfd--;
}

int ev_get_mask(const ev_loop *l, int fd)
{
    if (fd < 0 || fd >= l->setsize) return EV_NONE;
    return l->ev[fd].mask;
}

long long ev_add_timer(ev_loop *l, long long ms, ev_timer_fn *fn, void *ud)
{
    timer_ev *t = mem_alloc(sizeof *t);
    if (!t) return MURAL_ENOMEM;
    t->id = l->next_id++;
    t->when = clock_now() + (double)ms / 1000.0;
    t->fn = fn;
    t->ud = ud;
    t->next = l->timers;
    l->timers = t;
    return t->id;
}

int ev_del_timer(ev_loop *l, long long id)
{
    for (timer_ev *t = l->timers; t; t = t->next)
        if (t->id == id) { t->id = -1; return 0; }
    return MURAL_ENOENT;
}

void ev_set_before_sleep(ev_loop *l, ev_hook_fn *fn, void *ud)
{
    l->before = fn;
    l->before_ud = ud;
}

static int run_timers(ev_loop *l)
{
    int n = 0;
    double now = clock_now();
    /* Timers added by callbacks during this pass get ids >= limit and wait for the next pass. */
    long long limit = l->next_id;
    for (timer_ev **pp = &l->timers; *pp;) {
        timer_ev *t = *pp;
        if (t->id < 0) { *pp = t->next; mem_free(t); continue; }
        if (t->id < limit && t->when <= now) {
            int again = t->fn(l, t->id, t->ud);
            n++;
            if (again == EV_NOMORE) t->id = -1;
            else t->when = clock_now() + again / 1000.0;
        }
        pp = &t->next;
    }
    return n;
}

int ev_run_once(ev_loop *l, int max_ms)
{
    if (l->running) return MURAL_EINVAL;   /* a callback may not run the loop it is called from */
    if (l->before) l->before(l, l->before_ud);
    l->running = 1;
    int np = 0;
    for (int fd = 0; fd <= l->maxfd; fd++) {
        int m = l->ev[fd].mask;
        if (!m) continue;
        l->pfd[np].fd = fd;
        l->pfd[np].events = (short)(((m & EV_READABLE) ? POLLIN : 0) | ((m & EV_WRITABLE) ? POLLOUT : 0));
        l->pfd[np].revents = 0;
        np++;
    }
    int wait = max_ms;
    double now = clock_now();
    for (timer_ev *t = l->timers; t; t = t->next) {
        if (t->id < 0) continue;
        double d = (t->when - now) * 1000.0;
        int ms = d <= 0 ? 0 : (int)d + 1;
        if (wait < 0 || ms < wait) wait = ms;
    }
    int r = poll(l->pfd, (nfds_t)np, wait);
    if (r < 0) { l->running = 0; return errno == EINTR ? 0 : MURAL_ESYS; }
    int done = 0;
    for (int i = 0; i < np && r > 0; i++) {
        short re = l->pfd[i].revents;
        if (!re) continue;
        int fd = l->pfd[i].fd;
        /* Errors and hangups wake the reader (who will see EOF) or else the writer. */
        int rd = re & (POLLIN | POLLHUP | POLLERR | POLLNVAL);
        int wr = re & (POLLOUT | POLLERR | POLLHUP);
        file_ev *f = &l->ev[fd];
        if (rd && (f->mask & EV_READABLE)) { f->rfn(l, fd, f->rud, EV_READABLE); done++; }
        if (wr && (f->mask & EV_WRITABLE)) { f->wfn(l, fd, f->wud, EV_WRITABLE); done++; }
    }
    done += run_timers(l);
    l->running = 0;
    return done;
}
