/* The allocator every Mural library allocates through, so tests can make allocation fail.
 *
 * mem_alloc/mem_calloc/mem_realloc/mem_free behave like malloc/calloc/realloc/free, except:
 * mem_calloc and mem_alloc_array check n*size for overflow; mem_realloc(p, 0) frees and returns
 * NULL.  Thread-safe.  Tests use mem_fail_after(k): the next k allocations succeed, every one
 * after fails, until mem_fail_after(-1) (sqlite's countdown allocator). */
#ifndef MURAL_CORE_MEM_H
#define MURAL_CORE_MEM_H

#include <stddef.h>

void *mem_alloc(size_t size);
void *mem_calloc(size_t n, size_t size);
void *mem_alloc_array(size_t n, size_t size);          /* uninitialised, overflow-checked */
void *mem_realloc(void *p, size_t size);
void  mem_free(void *p);
char *mem_strdup(const char *s);
/* zlib's allocator hooks (z_stream.zalloc / zfree) over mem_calloc / mem_free, so zlib's
 * allocations fail under mem_fail_after too; opaque is unused. */
void *mem_zalloc(void *opaque, unsigned items, unsigned size);
void  mem_zfree(void *opaque, void *p);

/* Test hook: k >= 0 lets k more allocations succeed then fails all; k < 0 turns it off. */
void  mem_fail_after(long k);

/* Returns 1 and stores a*b in *out if it fits in size_t, else 0. */
int   mem_mul_ok(size_t a, size_t b, size_t *out);

#endif
