/* A single-threaded event loop over poll(2), in the style of redis's ae.
 *
 * File events: (fd, mask, callback, user data) with separate callbacks for readable and
 * writable; a callback may add or delete events on any fd, including its own, and the loop
 * re-checks the registered mask before each callback.  Timers fire on the monotonic clock and
 * return the delay in milliseconds until they fire again, or EV_NOMORE; deletion is lazy (a
 * deleted timer is unlinked on the next pass).  A before-sleep hook runs before each wait.
 * The loop is owned by one thread; nothing here is thread-safe.  The loop struct is opaque. */
#ifndef MURAL_NET_EV_H
#define MURAL_NET_EV_H

#define EV_NONE     0
#define EV_READABLE 1
#define EV_WRITABLE 2
#define EV_NOMORE   (-1)

typedef struct ev_loop ev_loop;
/* Called when fd is ready for mask (one of EV_READABLE/EV_WRITABLE). */
typedef void ev_file_fn(ev_loop *l, int fd, void *ud, int mask);
/* Called when a timer is due; returns milliseconds to the next firing or EV_NOMORE. */
typedef int ev_timer_fn(ev_loop *l, long long id, void *ud);
typedef void ev_hook_fn(ev_loop *l, void *ud);

/* A loop with room for descriptors 0..setsize-1 at first (it grows for higher ones); NULL
 * when out of memory or setsize <= 0. */
ev_loop *ev_create(int setsize);
/* Frees the loop (not the descriptors).  NULL is fine. */
void ev_destroy(ev_loop *l);
/* Registers fn for the bits of mask on fd (adds to what is there).  MURAL_ERANGE when fd is
 * negative, MURAL_EINVAL for an empty mask, MURAL_ENOMEM if the set cannot grow to fd. */
int  ev_add_file(ev_loop *l, int fd, int mask, ev_file_fn *fn, void *ud);
/* Removes the bits of mask from fd's events. */
void ev_del_file(ev_loop *l, int fd, int mask);
/* The registered mask of fd (EV_NONE if none or out of range). */
int  ev_get_mask(const ev_loop *l, int fd);
/* Adds a timer due in ms milliseconds; returns its id (>= 0) or MURAL_ENOMEM. */
long long ev_add_timer(ev_loop *l, long long ms, ev_timer_fn *fn, void *ud);
/* Deletes a timer; MURAL_ENOENT if no live timer has that id. */
int  ev_del_timer(ev_loop *l, long long id);
/* Sets a hook run before every wait (NULL for none). */
void ev_set_before_sleep(ev_loop *l, ev_hook_fn *fn, void *ud);
/* Waits at most max_ms (-1: until the next timer or an event) and processes what is ready.
 * Returns the number of callbacks run, or MURAL_ESYS if poll failed (EINTR is not a failure:
 * it returns 0 so the caller can look at its signal flags).  Not reentrant: called from one
 * of its own file or timer callbacks it returns MURAL_EINVAL at once (the before-sleep hook
 * runs outside, so it may).  There is no ev_run: both users (murald, the task library) run
 * one pass at a time, checking their own flags and deadlines between passes. */
int  ev_run_once(ev_loop *l, int max_ms);

#endif
