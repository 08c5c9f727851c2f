/* Internal to the NRRD family (core/nrrd_load.c, core/nrrd_write.c): the I/O chunk and the
 * byte order helpers both directions need. */
#ifndef MURAL_CORE_NRRD_INT_H
#define MURAL_CORE_NRRD_INT_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define NRRD_CHUNK (64 * 1024)   /* bytes per read or write; a multiple of every sample size */

/* 1 on a big-endian host (NRRD data here is little-endian unless the header says big). */
static inline int nrrd_host_big_endian(void)
{
    const uint16_t one = 1;
    unsigned char b[2];
    memcpy(b, &one, 2);
    return b[0] == 0;
}

/* Reverses the bytes of each of `count` samples of es bytes at p, in place. */
static inline void nrrd_swap_bytes(unsigned char *p, size_t count, size_t es)
{
    for (size_t i = 0; i < count; i++, p += es)
        for (size_t a = 0, b = es - 1; a < b; a++, b--) {
            unsigned char t = p[a];
            p[a] = p[b];
            p[b] = t;
        }
}

#endif
