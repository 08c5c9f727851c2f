/* Whole-file reads.  Regular files are sized with fstat and read in one allocation; other
 * readable files (pipes, character devices) grow a buffer up to max. */
#include "core/fileio.h"
#include "core/mem.h"

#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

static pthread_mutex_t read_mu = PTHREAD_MUTEX_INITIALIZER;
static uint64_t read_total;

void file_count_read(size_t n)
{
    pthread_mutex_lock(&read_mu);
    read_total += n;
    pthread_mutex_unlock(&read_mu);
}

uint64_t file_bytes_read(void)
{
    pthread_mutex_lock(&read_mu);
    uint64_t n = read_total;
    pthread_mutex_unlock(&read_mu);
    return n;
}

int file_read_all(const char *path, size_t max, uint8_t **out, size_t *len, mural_error *e)
{
    *out = NULL;
    *len = 0;
    FILE *f = fopen(path, "rb");
    if (!f)
        return err_set(e, errno == ENOENT ? MURAL_ENOENT : MURAL_EIO, "%s: %s", path,
                       strerror(errno));
    struct stat st;
    int rc = 0;
    uint8_t *b = NULL;
    size_t n = 0, cap;
    if (fstat(fileno(f), &st) != 0 || S_ISDIR(st.st_mode)) {
        rc = err_set(e, MURAL_EIO, "%s: not a readable file", path);
        goto done;
    }
    if (S_ISREG(st.st_mode)) {
        if (st.st_size < 0 || (unsigned long long)st.st_size > max) {
            rc = err_set(e, MURAL_ERANGE, "%s: %lld bytes, expected at most %zu", path,
                         (long long)st.st_size, max);
            goto done;
        }
        cap = (size_t)st.st_size + 1;
    } else {
        cap = 1 << 16;
    }
    b = mem_alloc(cap);
    if (!b) { rc = err_set(e, MURAL_ENOMEM, "%s: out of memory for %zu bytes", path, cap); goto done; }
    for (;;) {
        if (n + 1 >= cap) {                      /* keep room for the NUL */
            if (cap > max) {
                rc = err_set(e, MURAL_ERANGE, "%s: larger than %zu bytes", path, max);
                goto done;
            }
            uint8_t *nb = mem_realloc(b, cap * 2);
            if (!nb) { rc = err_set(e, MURAL_ENOMEM, "%s: out of memory", path); goto done; }
            b = nb;
            cap *= 2;
        }
        size_t got = fread(b + n, 1, cap - 1 - n, f);
        n += got;
        if (got == 0) {
            if (ferror(f)) rc = err_set(e, MURAL_EIO, "%s: read failed: %s", path, strerror(errno));
            break;
        }
    }
    if (!rc && n > max) rc = err_set(e, MURAL_ERANGE, "%s: larger than %zu bytes", path, max);
done:
    fclose(f);
    if (rc) { mem_free(b); return rc; }
    b[n] = '\0';
    file_count_read(n);
    *out = b;
    *len = n;
    return 0;
}

int file_has_suffix(const char *path, const char *suffix)
{
    size_t n = strlen(path), k = strlen(suffix);
    if (n < k) return 0;
    for (size_t i = 0; i < k; i++) {
        char c = path[n - k + i];
        if (c >= 'A' && c <= 'Z') c = (char)(c - 'A' + 'a');
        if (c != suffix[i]) return 0;
    }
    return 1;
}
