/* The scene options (tools/lib/sceneopts.h): each becomes a scene line applied after the
 * scene's last line. */
#include "tools/lib/sceneopts.h"
#include "core/fileio.h"
#include "core/image.h"
#include "core/mem.h"
#include "render/scene/scenes.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const names[] = { "--size", "--eye", "--center", "--up", "--fov", "--set" };

int sceneopt_is(const char *a)
{
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (!strcmp(a, names[i])) return 1;
    return 0;
}

int sceneopt_line(scene_opts *so, const char *line, const char *from)
{
    size_t n = strlen(line);
    if (so->n >= SCENEOPT_MAX_LINES || so->len + n + 2 > sizeof so->text || strchr(line, '\n'))
        return -1;
    memcpy(so->text + so->len, line, n);
    so->text[so->len + n] = '\n';
    so->len += n + 1;
    so->text[so->len] = '\0';
    snprintf(so->from[so->n], sizeof so->from[0], "%s", from);
    so->n++;
    return 0;
}

/* s as "X,Y,Z" (three finite numbers) into "X Y Z" in buf (the numbers as written, so they
 * read as they would in a scene file); 0 or -1. */
static int triple(const char *s, char *buf, size_t n)
{
    if (strlen(s) >= n) return -1;
    double v[3];
    const char *q = s;
    for (int k = 0; k < 3; k++) {
        char *end;
        errno = 0;
        v[k] = strtod(q, &end);
        if (end == q || errno || !isfinite(v[k]) || fabs(v[k]) > 1e30) return -1;
        if (*end != (k < 2 ? ',' : '\0')) return -1;
        q = end + (k < 2);
    }
    snprintf(buf, n, "%s", s);
    for (char *c = buf; *c; c++)
        if (*c == ',') *c = ' ';
    return 0;
}

int sceneopt_add(scene_opts *so, const char *a, const char *val, char *why, size_t whylen)
{
    char line[2100], from[96];
    snprintf(from, sizeof from, !strcmp(a, "--set") ? "%s '%.60s%s'" : "%s %.60s%s", a, val,
             strlen(val) > 60 ? "..." : "");
    if (!strcmp(a, "--size")) {
        int w, h, used = 0;
        if (sscanf(val, "%dx%d%n", &w, &h, &used) != 2 || val[used] || image_check_size(w, h)) {
            snprintf(why, whylen, "expected WxH, e.g. 640x480: 1..32768 a side, at most 2^28 pixels");
            return -1;
        }
        snprintf(line, sizeof line, "image %d %d", w, h);
    } else if (!strcmp(a, "--eye") || !strcmp(a, "--center") || !strcmp(a, "--up")) {
        char xyz[128];
        if (triple(val, xyz, sizeof xyz)) {
            snprintf(why, whylen, "expected X,Y,Z: three numbers separated by commas, e.g. 0,0.5,3");
            return -1;
        }
        snprintf(line, sizeof line, "%s %s", a + 2, xyz);
    } else if (!strcmp(a, "--fov")) {
        char *end;
        errno = 0;
        double d = strtod(val, &end);
        if (end == val || *end || errno || !(d > 0 && d < 180)) {
            snprintf(why, whylen, "expected a vertical field of view in degrees, 0 < DEG < 180");
            return -1;
        }
        snprintf(line, sizeof line, "fov %s", val);
    } else {   /* --set: a scene line, or KEY=V1,V2,... for "KEY V1 V2 ..." */
        size_t n = strlen(val), key = strcspn(val, " \t=");
        if (n == 0 || n >= 2048 || strchr(val, '\n') || strchr(val, '\r') || key == 0) {
            snprintf(why, whylen, "expected a scene line under 2048 bytes, e.g. 'fov 30' or fov=30");
            return -1;
        }
        snprintf(line, sizeof line, "%s", val);
        if (line[key] == '=') {
            line[key] = ' ';
            for (char *c = line + key + 1; *c; c++)
                if (*c == ',') *c = ' ';
        }
    }
    if (sceneopt_line(so, line, from) != 0) {
        snprintf(why, whylen, "at most %d scene lines and %zu bytes from options",
                 SCENEOPT_MAX_LINES, sizeof so->text - 1);
        return -1;
    }
    return 0;
}

/* An error "NAME:LINE: rest" in a line past the first `base` ones (those come from the
 * options) becomes "OPTION: rest". */
static void name_option(const scene_opts *so, const char *name, int base, mural_error *e)
{
    if (!e) return;
    size_t nl = strlen(name);
    if (strncmp(e->msg, name, nl) || e->msg[nl] != ':') return;
    char *end;
    long ln = strtol(e->msg + nl + 1, &end, 10);
    if (end == e->msg + nl + 1 || *end != ':' || ln <= base || ln > base + so->n) return;
    char out[sizeof e->msg];
    const char *from = so->from[ln - base - 1];
    size_t fl = strlen(from), rl = strlen(end);          /* end: ": rest" */
    if (fl + rl >= sizeof out) rl = sizeof out - 1 - fl;
    memcpy(out, from, fl);
    memcpy(out + fl, end, rl);
    out[fl + rl] = '\0';
    memcpy(e->msg, out, fl + rl + 1);
}

/* text (len bytes, a scene file's) with the lines after it, in a new buffer; *base gets the
 * number of lines before them.  NULL when out of memory. */
static char *joined(const scene_opts *so, const char *text, size_t len, size_t *olen, int *base)
{
    char *t = mem_alloc(len + so->len + 2);
    if (!t) return NULL;
    int lines = 0;
    for (size_t i = 0; i < len; i++) lines += text[i] == '\n';
    memcpy(t, text, len);
    size_t n = len;
    if (len > 0 && text[len - 1] != '\n') { t[n++] = '\n'; lines++; }
    memcpy(t + n, so->text, so->len + 1);
    *olen = n + so->len;
    *base = lines;
    return t;
}

/* The built-in's scene with the lines. */
static int apply_builtin(const scene_opts *so, scene *s, mural_error *e)
{
    if (so->n == 0) return 0;
    int rc = scene_apply(s, so->text, so->len, "option", e);
    if (rc) name_option(so, "option", 0, e);
    return rc;
}

int sceneopt_load(const scene_opts *so, const char *arg, scene *s, mural_error *e)
{
    if (scenes_get(arg, s) == 0) return apply_builtin(so, s, e);
    int rc = scene_load(arg, s, e);              /* the file's own errors, and its folder */
    if (rc || so->n == 0) return rc;
    char dir[sizeof s->dir];
    memcpy(dir, s->dir, sizeof dir);
    uint8_t *bytes;
    size_t len, tl;
    int base;
    if ((rc = file_read_all(arg, SCENE_FILE_MAX, &bytes, &len, e)) != 0) return rc;
    char *t = joined(so, (const char *)bytes, len, &tl, &base);
    mem_free(bytes);
    if (!t) return err_set(e, MURAL_ENOMEM, "%s: out of memory", arg);
    rc = scene_parse(t, tl, arg, s, e);
    mem_free(t);
    if (rc) { name_option(so, arg, base, e); return rc; }
    memcpy(s->dir, dir, sizeof dir);
    return 0;
}

int sceneopt_source(const scene_opts *so, run_source *src, char **text, mural_error *e)
{
    static scene check;
    if (src->builtin[0]) {
        if (scenes_get(src->builtin, &check) != 0)
            return err_set(e, MURAL_ENOENT, "no built-in scene '%s'", src->builtin);
        int rc = apply_builtin(so, &check, e);
        if (rc || so->n == 0) return rc;
        char *t = mem_alloc(so->len + 1);
        if (!t) return err_set(e, MURAL_ENOMEM, "out of memory");
        memcpy(t, so->text, so->len + 1);
        mem_free(*text);
        *text = t;
        src->text = t;
        src->len = so->len;
        return 0;
    }
    int rc = scene_parse(src->text, src->len, src->name, &check, e);
    if (rc || so->n == 0) return rc;
    size_t tl;
    int base;
    char *t = joined(so, src->text, src->len, &tl, &base);
    if (!t) return err_set(e, MURAL_ENOMEM, "out of memory");
    mem_free(*text);
    *text = t;
    src->text = t;
    src->len = tl;
    rc = scene_parse(src->text, src->len, src->name, &check, e);
    if (rc) name_option(so, src->name, base, e);
    return rc;
}
