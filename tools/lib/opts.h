/* Command-line helpers the programs share: bounded integers, camera orbits, and the scene a
 * SCENE argument names (a built-in scene or a file, read whole, with its folder made
 * absolute so tasks started elsewhere resolve the same relative paths). */
#ifndef MURAL_TOOLS_LIB_OPTS_H
#define MURAL_TOOLS_LIB_OPTS_H

#include <stddef.h>
#include <stdio.h>

#include "core/err.h"
#include "core/scene.h"
#include "render/run/run.h"

/* The message tag on which the launcher hands every task the run's rank table
 * (net/comm_vm.h comm_vm_share / comm_vm_accept): the launcher and mural-node agree on it. */
#define MURAL_RANKS_TAG 100

/* Keeps freed memory in the heap instead of returning it to the system (glibc's mmap and trim
 * thresholds raised), so a program that allocates a frame's buffers anew every frame does not
 * pay fresh page faults each time (expensive on VMs).  Does nothing elsewhere. */
void opt_keep_heap(void);
/* Prints "PROG VERSION" (core/version.h) on stdout: every program's --version. */
void opt_version(const char *prog);
/* 1 if argv[1..argc) holds --version before any "--" (a value that happens to be --version is
 * taken for the option too, which is harmless). */
int  opt_has_version(int argc, char **argv);
/* The wall-clock time now, UTC, ISO 8601 with milliseconds ("2026-12-23T21:50:01.123Z"),
 * for stats lines. */
void opt_utc_now(char *buf, size_t n);
/* s as the inside of a JSON string (quotes, backslashes and control characters escaped). */
void opt_json_str(FILE *f, const char *s);
/* Decimal integer s, all of it, in [lo, hi]: 0 with *out, else -1 (*out unchanged). */
int opt_int(const char *s, long lo, long hi, long *out);
/* "AXIS:START:END:FRAMES" (axis x, y or z; 1..100000 frames): 0 with *p filled, else -1. */
int opt_orbit(const char *s, camera_path *p);

/* The run source for SCENE argument `arg`: a built-in scene's name, or the file's text (read
 * whole, at most SCENE_FILE_MAX bytes) with its name and absolute folder.  *text is what to
 * mem_free after the run (NULL for a built-in).  Errors: the file reader's (detail in e,
 * which says it is not a built-in either), MURAL_ERANGE for a folder path too long. */
int opt_scene_source(const char *arg, run_source *src, char **text, mural_error *e);

#endif
