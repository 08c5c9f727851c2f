/* Command-line helpers the programs share (tools/lib/opts.h). */
#include "tools/lib/opts.h"
#include "core/fileio.h"
#include "core/mem.h"
#include "core/version.h"
#include "render/scene/scenes.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

void opt_keep_heap(void)
{
#ifdef __GLIBC__
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
}

void opt_version(const char *prog)
{
    printf("%s %s (stats format %d)\n", prog, MURAL_VERSION, MURAL_STATS_FORMAT);
}

int opt_has_version(int argc, char **argv)
{
    for (int i = 1; i < argc && strcmp(argv[i], "--"); i++)
        if (!strcmp(argv[i], "--version")) return 1;
    return 0;
}

void opt_utc_now(char *buf, size_t n)
{
    struct timespec ts;
    struct tm tm;
    clock_gettime(CLOCK_REALTIME, &ts);
    gmtime_r(&ts.tv_sec, &tm);
    snprintf(buf, n, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
             tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, (int)(ts.tv_nsec / 1000000));
}

void opt_json_str(FILE *f, const char *s)
{
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') fprintf(f, "\\%c", c);
        else if (c < 0x20) fprintf(f, "\\u%04x", c);
        else fputc(c, f);
    }
}

int opt_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || end == s || *end || v < lo || v > hi) return -1;
    *out = v;
    return 0;
}

int opt_orbit(const char *s, camera_path *p)
{
    char axis;
    float a, b;
    int n, used = 0;
    if (sscanf(s, "%c:%f:%f:%d%n", &axis, &a, &b, &n, &used) != 4 || s[used]) return -1;
    if (axis < 'x' || axis > 'z' || n < 1 || n > 100000) return -1;
    p->axis = axis - 'x';
    p->start_deg = a;
    p->end_deg = b;
    p->frames = n;
    return 0;
}

int opt_scene_source(const char *arg, run_source *src, char **text, mural_error *e)
{
    memset(src, 0, sizeof *src);
    *text = NULL;
    scene probe;
    if (scenes_get(arg, &probe) == 0) {
        snprintf(src->builtin, sizeof src->builtin, "%s", arg);
        return 0;
    }
    size_t len;
    uint8_t *bytes;
    int rc = file_read_all(arg, SCENE_FILE_MAX, &bytes, &len, e);
    if (rc) {
        char why[sizeof e->msg];
        snprintf(why, sizeof why, "%s", e && e->msg[0] ? e->msg : err_str(rc));
        return err_set(e, rc, "not a built-in scene, and %s", why);
    }
    /* the scene's folder, absolute, so nodes started elsewhere resolve the same paths */
    char dir[sizeof src->dir * 2], cwd[sizeof src->dir];
    const char *slash = strrchr(arg, '/');
    int dl = slash ? (int)(slash - arg) : 0;
    if (arg[0] == '/') snprintf(dir, sizeof dir, "%.*s", dl, arg);
    else if (getcwd(cwd, sizeof cwd)) snprintf(dir, sizeof dir, "%s%s%.*s", cwd, dl ? "/" : "", dl, arg);
    else dir[0] = '\0';
    if (strlen(dir) >= sizeof src->dir) {
        mem_free(bytes);
        return err_set(e, MURAL_ERANGE, "%s: path too long", arg);
    }
    memcpy(src->dir, dir, strlen(dir) + 1);
    *text = (char *)bytes;
    src->text = *text;
    src->len = len;
    snprintf(src->name, sizeof src->name, "%s", arg);
    return 0;
}
