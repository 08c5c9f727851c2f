/* The daemon's program directory: where it is by default, which directory and which files in
 * it murald trusts, and how a spawn name becomes the path that is executed.
 *
 * Trusted means owned by murald's effective user or by root, and not writable by group or
 * others: anyone else who could write there could make murald run their code.  A program may
 * be a symlink only if it resolves to a file in the same directory (the install tree never
 * needs more), and never to murald itself (a spawned murald with its own --programs would run
 * anything).  The directory's ancestors are not checked (doc/murald.md says why). */
#define _XOPEN_SOURCE 700   /* realpath is XSI in POSIX.1-2008 */
#include "net/daemon.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int trusted(const struct stat *st)
{
    return (st->st_uid == geteuid() || st->st_uid == 0) && !(st->st_mode & (S_IWGRP | S_IWOTH));
}

int daemon_progdir_default(char *buf, size_t cap, mural_error *e)
{
    char self[PATH_MAX], path[PATH_MAX + 32];
    if (!realpath("/proc/self/exe", self))
        return err_set(e, MURAL_ENOENT, "cannot find murald's own path (/proc/self/exe: %s); "
                       "give --programs", strerror(errno));
    char *slash = strrchr(self, '/');
    if (slash) *slash = 0;
    snprintf(path, sizeof path, "%s/../%s", self, DAEMON_LIBEXEC);
    if (strlen(path) >= cap) return err_set(e, MURAL_ERANGE, "%s: path too long", path);
    snprintf(buf, cap, "%s", path);
    return 0;
}

int daemon_progdir_check(const char *dir, char *real, size_t cap, mural_error *e)
{
    char r[PATH_MAX];
    struct stat st;
    if (!realpath(dir, r)) return err_set(e, MURAL_ENOENT, "program directory %s: %s", dir, strerror(errno));
    if (strlen(r) >= cap) return err_set(e, MURAL_ERANGE, "program directory %s: path too long", r);
    if (stat(r, &st) != 0) return err_set(e, MURAL_ENOENT, "program directory %s: %s", r, strerror(errno));
    if (!S_ISDIR(st.st_mode)) return err_set(e, MURAL_EINVAL, "program directory %s: not a directory", r);
    if (!trusted(&st))
        return err_set(e, MURAL_EAUTH, "program directory %s: %s (mode %03o, owner uid %ld); "
                       "it must belong to uid %ld or root and not be writable by group or others",
                       r, st.st_mode & (S_IWGRP | S_IWOTH) ? "writable by group or others"
                                                          : "owned by another user",
                       (unsigned)(st.st_mode & 07777), (long)st.st_uid, (long)geteuid());
    snprintf(real, cap, "%s", r);
    return 0;
}

int daemon_prog_resolve(const char *dir, const char *name, char *path, size_t cap, mural_error *e)
{
    char rdir[PATH_MAX], joined[PATH_MAX + 260], r[PATH_MAX];
    struct stat st, me;
    if (!daemon_program_ok(name)) return err_set(e, MURAL_EINVAL, "'%s' is not a program name", name ? name : "");
    int rc = daemon_progdir_check(dir, rdir, sizeof rdir, e);
    if (rc) return rc;
    snprintf(joined, sizeof joined, "%s/%s", rdir, name);
    if (!realpath(joined, r)) return err_set(e, MURAL_ENOENT, "%s: %s", joined, strerror(errno));
    size_t nd = strlen(rdir);
    if (strncmp(r, rdir, nd) != 0 || r[nd] != '/' || strchr(r + nd + 1, '/'))
        return err_set(e, MURAL_EAUTH, "%s: leads out of the program directory (to %s)", joined, r);
    if (stat(r, &st) != 0) return err_set(e, MURAL_ENOENT, "%s: %s", r, strerror(errno));
    if (!S_ISREG(st.st_mode)) return err_set(e, MURAL_ENOENT, "%s: not a regular file", r);
    if (!trusted(&st))
        return err_set(e, MURAL_EAUTH, "%s: %s (mode %03o, owner uid %ld)", r,
                       st.st_mode & (S_IWGRP | S_IWOTH) ? "writable by group or others"
                                                      : "owned by another user",
                       (unsigned)(st.st_mode & 07777), (long)st.st_uid);
    if (stat("/proc/self/exe", &me) == 0 && me.st_dev == st.st_dev && me.st_ino == st.st_ino)
        return err_set(e, MURAL_EAUTH, "%s: is murald itself", r);
    if (access(r, X_OK) != 0) return err_set(e, MURAL_ENOENT, "%s: not executable", r);
    if (strlen(r) >= cap) return err_set(e, MURAL_ERANGE, "%s: path too long", r);
    snprintf(path, cap, "%s", r);
    return 0;
}
