/* Frame file names.  The pattern is scanned by hand: literal text, %%, and one conversion
 * of the form %[0][width]d with width < 20. */
#include "tools/lib/frameout.h"
#include "tools/lib/imgfile.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* Finds the conversion: OUT *at (index of '%'), *end (index after 'd'), *zero, *width.
 * Returns the number of conversions, or -1 for a bad one. */
static int scan(const char *p, size_t *at, size_t *end, int *zero, int *width)
{
    int n = 0;
    for (size_t i = 0; p[i]; i++) {
        if (p[i] != '%') continue;
        if (p[i + 1] == '%') { i++; continue; }
        size_t j = i + 1;
        int z = 0, w = 0;
        if (p[j] == '0') { z = 1; j++; }
        while (p[j] >= '0' && p[j] <= '9') {
            w = w * 10 + (p[j] - '0');
            if (w > 19) return -1;
            j++;
        }
        if (p[j] != 'd') return -1;
        *at = i; *end = j + 1; *zero = z; *width = w;
        n++;
        i = j;
    }
    return n;
}

int frameout_check(const char *pattern, int single, mural_error *e)
{
    size_t at, end;
    int zero, width;
    if (!pattern || !pattern[0]) return err_set(e, MURAL_EINVAL, "empty output name");
    int n = scan(pattern, &at, &end, &zero, &width);
    if (n < 0)
        return err_set(e, MURAL_EINVAL, "output name '%s': only %%d, %%0Nd and %%%% may follow %%",
                       pattern);
    if (n > 1) return err_set(e, MURAL_EINVAL, "output name '%s' has %d frame numbers, expected one", pattern, n);
    if (n == 0 && !single)
        return err_set(e, MURAL_EINVAL, "output name '%s' needs a frame number such as %%04d", pattern);
    return 0;
}

int frameout_check_output(const char *pattern, int single, mural_error *e)
{
    int rc = frameout_check(pattern, single, e);
    if (!rc) rc = imgfile_check_name(pattern, e);
    if (rc) return rc;
    char dir[4096];
    size_t n = strlen(pattern);
    if (n >= sizeof dir) return err_set(e, MURAL_EINVAL, "output name too long");
    memcpy(dir, pattern, n + 1);
    char *cut = strchr(dir, '%');          /* the folders before the frame number's part */
    if (cut) *cut = '\0';
    char *slash = strrchr(dir, '/');
    if (!slash) snprintf(dir, sizeof dir, ".");
    else if (slash == dir) dir[1] = '\0';
    else *slash = '\0';
    for (;;) {
        struct stat st;
        if (stat(dir, &st) == 0) {
            if (!S_ISDIR(st.st_mode))
                return err_set(e, MURAL_EIO, "output '%s': %s is not a folder", pattern, dir);
            if (access(dir, W_OK | X_OK) != 0)
                return err_set(e, MURAL_EIO, "output '%s': cannot write in folder %s: %s",
                               pattern, dir, strerror(errno));
            return 0;
        }
        if ((errno != ENOENT && errno != ENOTDIR) || !strcmp(dir, ".") || !strcmp(dir, "/"))
            return err_set(e, MURAL_EIO, "output '%s': %s: %s", pattern, dir, strerror(errno));
        char *up = strrchr(dir, '/');
        if (!up) snprintf(dir, sizeof dir, ".");
        else if (up == dir) dir[1] = '\0';
        else *up = '\0';
    }
}

int frameout_path(const char *pattern, int frame, char *buf, size_t size, mural_error *e)
{
    size_t at = 0, end = 0;
    int zero = 0, width = 0;
    int n = scan(pattern, &at, &end, &zero, &width);
    if (n < 0 || n > 1) return frameout_check(pattern, 0, e);
    size_t k = 0;
    for (size_t i = 0; pattern[i]; i++) {
        char num[32];
        const char *piece = NULL;
        size_t len = 1;
        if (n == 1 && i == at) {
            snprintf(num, sizeof num, zero ? "%0*d" : "%*d", width, frame);
            piece = num;
            len = strlen(num);
            i = end - 1;
        } else if (pattern[i] == '%' && pattern[i + 1] == '%') {
            piece = "%";
            i++;
        } else {
            piece = pattern + i;
        }
        if (k + len >= size) return err_set(e, MURAL_ERANGE, "output name too long");
        memcpy(buf + k, piece, len);
        k += len;
    }
    buf[k] = '\0';
    return 0;
}

int frameout_mkdirs(const char *path, mural_error *e)
{
    char dir[4096];
    size_t n = strlen(path);
    if (n >= sizeof dir) return err_set(e, MURAL_ERANGE, "path too long");
    memcpy(dir, path, n + 1);
    char *slash = strrchr(dir, '/');
    if (!slash || slash == dir) return 0;
    *slash = '\0';
    for (char *p = dir + 1; ; p++) {
        char c = *p;
        if (c == '/' || c == '\0') {
            *p = '\0';
            if (mkdir(dir, 0777) != 0 && errno != EEXIST)
                return err_set(e, MURAL_EIO, "cannot create folder %s: %s", dir, strerror(errno));
            *p = c;
        }
        if (c == '\0') break;
    }
    return 0;
}
