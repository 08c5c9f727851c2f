/* The hookable allocator.  The countdown is guarded by a mutex only while a test has armed it,
 * so production allocation costs one relaxed read of a flag. */
#include "core/mem.h"

#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static pthread_mutex_t mem_lock = PTHREAD_MUTEX_INITIALIZER;
static volatile int mem_armed;
static long mem_left;

static int mem_may(void)
{
    if (!mem_armed) return 1;
    pthread_mutex_lock(&mem_lock);
    int ok = 1;
    if (mem_armed) {
        if (mem_left > 0) mem_left--;
        else ok = 0;
    }
    pthread_mutex_unlock(&mem_lock);
    return ok;
}

void mem_fail_after(long k)
{
    pthread_mutex_lock(&mem_lock);
    mem_left = k;
    mem_armed = k >= 0;
    pthread_mutex_unlock(&mem_lock);
}

int mem_mul_ok(size_t a, size_t b, size_t *out)
{
    if (a != 0 && b > SIZE_MAX / a) return 0;
    *out = a * b;
    return 1;
}

void *mem_alloc(size_t size)
{
    if (!mem_may()) return NULL;
    return malloc(size ? size : 1);
}

void *mem_calloc(size_t n, size_t size)
{
    size_t t;
    if (!mem_mul_ok(n, size, &t) || !mem_may()) return NULL;
    return calloc(t ? n : 1, t ? size : 1);
}

void *mem_alloc_array(size_t n, size_t size)
{
    size_t t;
    if (!mem_mul_ok(n, size, &t)) return NULL;
    return mem_alloc(t);
}

void *mem_realloc(void *p, size_t size)
{
    if (size == 0) { free(p); return NULL; }
    if (!mem_may()) return NULL;
    return realloc(p, size);
}

void mem_free(void *p) { free(p); }

char *mem_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = mem_alloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

void *mem_zalloc(void *opaque, unsigned items, unsigned size)
{
    (void)opaque;
    return mem_calloc(items, size);
}

void mem_zfree(void *opaque, void *p)
{
    (void)opaque;
    mem_free(p);
}
