/* Reading a whole file into memory, for the loaders that parse from a buffer (PLY, OBJ, PNG,
 * PPM, scene files) and the tools.  One place for the checks they all need: the file exists
 * and is readable, is not absurdly large, and is read completely. */
#ifndef MURAL_CORE_FILEIO_H
#define MURAL_CORE_FILEIO_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"

/* Reads path into a new buffer *out (mem_alloc'd, caller mem_free's it) of *len bytes, with
 * one extra NUL byte after the end so text parsers may treat it as a string.  Files larger
 * than max bytes are refused before they are read in full.  Errors, with the path in e:
 * MURAL_ENOENT (no such file), MURAL_EIO (cannot open or read, a directory), MURAL_ERANGE
 * (larger than max), MURAL_ENOMEM.  On error *out is NULL and *len 0. */
int file_read_all(const char *path, size_t max, uint8_t **out, size_t *len, mural_error *e);

/* 1 if path ends with suffix, ignoring ASCII case in path (suffix is lower case, e.g.
 * ".ply"): how the loaders pick a file format. */
int file_has_suffix(const char *path, const char *suffix);

/* Bytes this process has read from data files (whole-file reads, NRRD data, mapped meshes),
 * since it started: what a session node reports to show it did not reload its data.
 * file_count_read adds n (thread-safe); the loaders call it. */
void     file_count_read(size_t n);
uint64_t file_bytes_read(void);

#endif
