/* The murald daemon: accepts launcher connections, forks one handler per session (as PVR's
 * pvrld does), and in the handler authenticates the launcher, spawns tasks from the program
 * directory, forwards their output line by line, reports their exits and kills the whole
 * session when it ends.  tools/murald.c parses the command line, installs the signal
 * handlers (which only set the two flags below), daemonizes and calls daemon_run. */
#ifndef MURAL_NET_DAEMON_H
#define MURAL_NET_DAEMON_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "core/err.h"

#define DAEMON_PORT          7421   /* the well-known default port */
#define DAEMON_MAX_SESSIONS  16     /* default concurrent sessions (handlers) */
#define DAEMON_MAX_TASKS     256    /* default tasks per session */
#define DAEMON_LINE          4096   /* forwarded lines longer than this are split */
#define DAEMON_MAX_ARGS      64     /* arguments per spawned program */
#define DAEMON_HANDLER_DONE  1      /* daemon_run's value in a handler child that finished */
#define DAEMON_MAX_PREAUTH   8      /* default connections still authenticating, in total */
#define DAEMON_PREAUTH_ADDR  4      /* ... and from one source address */
#define DAEMON_LIBEXEC       "libexec/mural"  /* node programs, relative to the install prefix */

typedef struct daemon_cfg {
    const char *programs;                 /* directory of spawnable programs */
    const uint8_t *secret;                /* cluster secret (auth_load_secret) */
    size_t secret_len;
    const char *name;                     /* host name announced in WELCOME */
    int max_sessions;                     /* concurrent sessions; more are refused */
    int max_tasks;                        /* tasks a session may start in total */
    double handshake_timeout;             /* seconds for a client to authenticate */
    int max_preauth;                      /* connections authenticating at once (0: default) */
    int preauth_per_addr;                 /* ... of them from one source address (0: default) */
    volatile sig_atomic_t *stop;          /* set by SIGTERM/SIGINT: end everything */
    volatile sig_atomic_t *child;         /* set by SIGCHLD: reap */
} daemon_cfg;

/* Serves connections on the listening socket lfd until *cfg->stop is set, then stops every
 * session (their tasks are killed and reaped) and returns 0.  In a forked handler child it
 * returns DAEMON_HANDLER_DONE once its session is over: the caller must then _exit(0) without
 * doing anything else.  MURAL_ESYS if the listener fails. */
int daemon_run(const daemon_cfg *cfg, int lfd, mural_error *e);

/* Runs one session on the connected socket fd (already accepted), in the current process:
 * handshake, then spawn/kill/forward/report until the session ends; kills and reaps all of its
 * tasks before returning.  Closes fd.  Returns 0 or the code that ended the session. */
int daemon_session(const daemon_cfg *cfg, int fd);

/* 1 if name is an acceptable program name (no '/', not "." or "..", no leading '.', 1..255
 * bytes), else 0. */
int daemon_program_ok(const char *name);

/* The default program directory: DAEMON_LIBEXEC next to the bin/ directory murald runs from
 * (dirname of /proc/self/exe, resolved, then ../libexec/mural).  MURAL_ENOENT if murald cannot
 * find its own executable. */
int daemon_progdir_default(char *buf, size_t cap, mural_error *e);
/* Resolves dir (realpath into real, cap bytes) and checks it is a directory owned by the
 * effective user or root and not writable by group or others (MURAL_EAUTH otherwise). */
int daemon_progdir_check(const char *dir, char *real, size_t cap, mural_error *e);
/* The path to execute for the spawn name `name` in program directory dir (checked as above):
 * the resolved file must be a regular executable file directly in dir (a symlink may point
 * only to another file of dir), owned by the effective user or root, not writable by group or
 * others, and not murald itself.  MURAL_EINVAL for a bad name, MURAL_ENOENT for a missing or
 * non-executable file, MURAL_EAUTH for an untrusted one. */
int daemon_prog_resolve(const char *dir, const char *name, char *path, size_t cap, mural_error *e);

#endif
