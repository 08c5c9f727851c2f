/* The session's command words and the render's scene text (render/session/lang.h). */
#include "render/session/lang.h"
#include "core/mem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int sess_split(char *line, char **argv, int max, mural_error *e)
{
    int n = 0;
    char *p = line;
    for (;;) {
        while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') p++;
        if (!*p || *p == '#') return n;
        if (n >= max) return err_set(e, MURAL_EFORMAT, "expected at most %d words", max);
        if (*p == '"') {
            char *q = strchr(p + 1, '"');
            if (!q) return err_set(e, MURAL_EFORMAT, "expected a closing '\"'");
            argv[n++] = p + 1;
            *q = '\0';
            p = q + 1;
            continue;
        }
        argv[n++] = p;
        while (*p && *p != ' ' && *p != '\t' && *p != '\r' && *p != '\n') p++;
        if (*p) *p++ = '\0';
    }
}

int sess_number(const char *w, double *out, mural_error *e)
{
    char *end;
    double v = strtod(w, &end);
    if (end == w || *end || !isfinite(v) || fabs(v) > 1e30)
        return err_set(e, MURAL_EFORMAT, "expected a number, got '%s'", w);
    *out = v;
    return 0;
}

int sess_int(const char *w, long lo, long hi, long *out, mural_error *e)
{
    char *end;
    long v = strtol(w, &end, 10);
    if (end == w || *end || v < lo || v > hi)
        return err_set(e, MURAL_EINVAL, "expected an integer in %ld..%ld, got '%s'", lo, hi, w);
    *out = v;
    return 0;
}

int sess_size(const char *w, int *width, int *height, mural_error *e)
{
    char *x;
    long a = strtol(w, &x, 10), b;
    if (x == w || *x != 'x') return err_set(e, MURAL_EFORMAT, "expected WxH, got '%s'", w);
    char *end;
    b = strtol(x + 1, &end, 10);
    if (end == x + 1 || *end || a < 1 || b < 1 || a > 32768 || b > 32768)
        return err_set(e, MURAL_EINVAL, "expected WxH with each 1..32768, got '%s'", w);
    *width = (int)a;
    *height = (int)b;
    return 0;
}

int sess_rotation(const char *axis, const char *spec, char *ax, double *start, double *end,
                  int *frames, mural_error *e)
{
    if (strcmp(axis, "x") && strcmp(axis, "y") && strcmp(axis, "z"))
        return err_set(e, MURAL_EINVAL, "expected an axis x, y or z, got '%s'", axis);
    char buf[128];
    if (strlen(spec) >= sizeof buf) return err_set(e, MURAL_EFORMAT, "expected START,END:N");
    snprintf(buf, sizeof buf, "%s", spec);
    char *comma = strchr(buf, ','), *colon = strchr(buf, ':');
    if (!comma || !colon || colon < comma)
        return err_set(e, MURAL_EFORMAT, "expected START,END:N (degrees, frames), got '%s'", spec);
    *comma = '\0';
    *colon = '\0';
    long n;
    int rc = sess_number(buf, start, e);
    if (!rc) rc = sess_number(comma + 1, end, e);
    if (!rc) rc = sess_int(colon + 1, 1, 100000, &n, e);
    if (rc) return err_prefix(e, "render rotation"), rc;
    *ax = axis[0];
    *frames = (int)n;
    return 0;
}

static int three(char **argv, double *v, mural_error *e)
{
    for (int i = 0; i < 3; i++)
        if (sess_number(argv[i], &v[i], e)) return MURAL_EFORMAT;
    return 0;
}

int sess_camera_parse(int argc, char **argv, sess_camera *c, mural_error *e)
{
    sess_camera t = *c;
    if (argc < 2) return err_set(e, MURAL_EFORMAT, "expected camera [eye X Y Z] [center X Y Z] "
                                 "[up X Y Z] [fov D]");
    for (int i = 1; i < argc;) {
        const char *k = argv[i];
        int vec = !strcmp(k, "eye") || !strcmp(k, "center") || !strcmp(k, "up");
        if (vec) {
            if (i + 3 >= argc)
                return err_set(e, MURAL_EFORMAT, "expected three numbers after '%s'", k);
            double *v = !strcmp(k, "eye") ? t.eye : !strcmp(k, "center") ? t.center : t.up;
            if (three(argv + i + 1, v, e)) return MURAL_EFORMAT;
            if (k[0] == 'e') t.have_eye = 1;
            else if (k[0] == 'c') t.have_center = 1;
            else t.have_up = 1;
            i += 4;
        } else if (!strcmp(k, "fov")) {
            if (i + 1 >= argc) return err_set(e, MURAL_EFORMAT, "expected degrees after 'fov'");
            if (sess_number(argv[i + 1], &t.fov, e)) return MURAL_EFORMAT;
            if (!(t.fov > 0 && t.fov < 180))
                return err_set(e, MURAL_EINVAL, "expected a field of view in (0, 180), got %s", argv[i + 1]);
            t.have_fov = 1;
            i += 2;
        } else {
            return err_set(e, MURAL_EFORMAT, "expected eye, center, up or fov, got '%s'", k);
        }
    }
    *c = t;
    return 0;
}

int sess_tf_parse(int argc, char **argv, int *volume, double *pts, int *npts, mural_error *e)
{
    if (argc < 2) return err_set(e, MURAL_EFORMAT, "expected tf VOLUME VALUE R G B A ...");
    long v;
    if (sess_int(argv[1], 0, 3, &v, e)) return MURAL_EINVAL;
    int words = argc - 2;
    if (words % 5 || words / 5 < 2 || words / 5 > SESS_TF_MAX)
        return err_set(e, MURAL_EFORMAT, "expected 2..%d points of five numbers (VALUE R G B A), "
                       "got %d numbers", SESS_TF_MAX, words);
    for (int i = 0; i < words; i++) {
        if (sess_number(argv[2 + i], &pts[i], e)) return MURAL_EFORMAT;
        if (i % 5 && !(pts[i] >= 0 && pts[i] <= 1))
            return err_set(e, MURAL_EINVAL, "expected colour and opacity in 0..1, got %s", argv[2 + i]);
        if (i % 5 == 0 && i && pts[i] < pts[i - 5])
            return err_set(e, MURAL_EINVAL, "expected non-decreasing values, got %s after %g",
                           argv[2 + i], pts[i - 5]);
    }
    if (pts[words - 5] <= pts[0])
        return err_set(e, MURAL_EINVAL, "expected tf values that span a range");
    *volume = (int)v;
    *npts = words / 5;
    return 0;
}

/* The first word of a line (after blanks), its length in *n. */
static const char *first_word(const char *p, const char *end, size_t *n)
{
    while (p < end && (*p == ' ' || *p == '\t')) p++;
    const char *q = p;
    while (q < end && *q != ' ' && *q != '\t' && *q != '\r' && *q != '\n' && *q != '#') q++;
    *n = (size_t)(q - p);
    return p;
}

static int put(char **b, size_t *len, size_t *cap, const char *s, size_t n)
{
    if (*len + n + 1 > *cap) {
        size_t nc = (*cap ? *cap : 256);
        while (nc < *len + n + 1) nc *= 2;
        char *nb = mem_realloc(*b, nc);
        if (!nb) return MURAL_ENOMEM;
        *b = nb;
        *cap = nc;
    }
    memcpy(*b + *len, s, n);
    *len += n;
    (*b)[*len] = '\0';
    return 0;
}

static int put_tf(char **b, size_t *len, size_t *cap, const double *pts, int n)
{
    char line[200];
    for (int i = 0; i < n; i++) {
        int k = snprintf(line, sizeof line, "  tf %.9g %.9g %.9g %.9g %.9g\n", pts[5 * i],
                         pts[5 * i + 1], pts[5 * i + 2], pts[5 * i + 3], pts[5 * i + 4]);
        if (put(b, len, cap, line, (size_t)k)) return MURAL_ENOMEM;
    }
    return 0;
}

int sess_scene_text(const char *base, size_t len, int nvol, const int *ntf,
                    const double *const *tf, const char *extra, char **out, size_t *outlen,
                    mural_error *e)
{
    char *b = NULL;
    size_t bl = 0, cap = 0;
    int vol = -1, in_vol = 0, rc = 0;
    const char *p = base, *end = base + len;
    while (!rc && p < end) {
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        const char *le = nl ? nl + 1 : end;
        size_t wn;
        const char *w = first_word(p, le, &wn);
        int is_vol = wn == 6 && !strncmp(w, "volume", 6);
        int is_mesh = wn == 4 && !strncmp(w, "mesh", 4);
        int is_tf = wn == 2 && !strncmp(w, "tf", 2);
        if (is_vol) { vol++; in_vol = 1; }
        else if (is_mesh) in_vol = 0;
        int replaced = in_vol && vol >= 0 && vol < nvol && ntf[vol] > 0;
        if (!(is_tf && replaced)) rc = put(&b, &bl, &cap, p, (size_t)(le - p));
        if (!rc && !nl) rc = put(&b, &bl, &cap, "\n", 1);
        if (!rc && is_vol && replaced) rc = put_tf(&b, &bl, &cap, tf[vol], ntf[vol]);
        p = le;
    }
    if (!rc && extra) rc = put(&b, &bl, &cap, extra, strlen(extra));
    if (!rc && !b) rc = put(&b, &bl, &cap, "", 0);
    if (rc) { mem_free(b); return err_set(e, MURAL_ENOMEM, "out of memory"); }
    *out = b;
    *outlen = bl;
    return 0;
}

int sess_scene_tf_points(const char *text, size_t len, int vol, double *pts, int cap)
{
    int v = -1, in_vol = 0, n = 0;
    const char *p = text, *end = text + len;
    while (p < end) {
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        const char *le = nl ? nl + 1 : end;
        size_t wn;
        const char *w = first_word(p, le, &wn);
        if (wn == 6 && !strncmp(w, "volume", 6)) { v++; in_vol = 1; }
        else if (wn == 4 && !strncmp(w, "mesh", 4)) in_vol = 0;
        else if (wn == 2 && !strncmp(w, "tf", 2) && in_vol && v == vol && n < cap) {
            char line[256];
            size_t ll = (size_t)(le - w) < sizeof line - 1 ? (size_t)(le - w) : sizeof line - 1;
            memcpy(line, w, ll);
            line[ll] = 0;
            double *q = pts + 5 * n;
            if (sscanf(line, "tf %lf %lf %lf %lf %lf", q, q + 1, q + 2, q + 3, q + 4) == 5) n++;
        }
        p = le;
    }
    return n;
}
