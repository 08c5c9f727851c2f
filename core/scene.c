/* Scene files: a line-based text format (doc/scene-format.md) parsed into a `scene`.
 *
 * Each line is one keyword and its arguments; '#' starts a comment.  Top-level keywords set
 * the image, camera, camera path and lights; `mesh PATH` and `volume PATH` open an object
 * and the lines after it (transform, colour, shading, transfer-function points, ...) apply
 * to that object until the next one opens.  A line is copied into a bounded buffer and split
 * into at most MAX_TOK tokens, so no input can make the parser read or write out of bounds;
 * every number is checked finite and in range where it is read, and the whole-scene checks
 * (near < far, a usable camera, at least two transfer-function points per volume) run when
 * the object or the file ends.  Errors say "NAME:LINE: expected ..., got ...". */
#include "core/scene.h"
#include "core/err.h"
#include "core/image.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/fileio.h"
#include "core/mem.h"

#define LINE_CAP        2048
#define MAX_TOK         64          /* a `tf` line of 12 points fits */

#define MAX_FRAMES      100000
#define MAX_TF_POINTS   64

enum { CUR_NONE, CUR_MESH, CUR_VOLUME };

typedef struct ps {
    const char  *name;
    int          line;
    scene       *s;
    mural_error *e;
    int          cur;                 /* which kind of object the property lines apply to */
    int          default_lights;      /* 1 until the first `light` line */
    int          vol_line;            /* line of the open volume */
    int          npts;
    int          labels;              /* the points are `label` lines (a categorical tf) */
    tf_point     pts[TF_MAX];         /* MAX_TF_POINTS `tf` points or TF_MAX - 2 labels */
    float        tf_unit;
    int          near_line, far_line, cam_line;
    int          seen;                /* SCENE_FIT_* bits of the camera lines read */
    int          applying;            /* scene_apply: lines on top of a finished scene */
    int          ntok;
    char        *tok[MAX_TOK];
    int          vol_index;           /* scene_volume_set: the volume a line applies to */
    int          keep_tf;             /* scene_apply: the open volume is the scene's own, its
                                         table stays unless tf points are given */
} ps;

static int fail(ps *p, int code, const char *expected, const char *got)
{
    return err_set(p->e, code, "%s:%d: expected %s, got %.100s", p->name, p->line, expected,
                   got);
}

static const char *tok_or_eol(ps *p, int i) { return i < p->ntok ? p->tok[i] : "end of line"; }

/* Checks the line has exactly `n` tokens after the keyword. */
static int nargs(ps *p, int n, const char *what)
{
    if (p->ntok - 1 < n) return fail(p, MURAL_EFORMAT, what, "end of line");
    if (p->ntok - 1 > n) return fail(p, MURAL_EFORMAT, "end of line", p->tok[n + 1]);
    return 0;
}

static int num(ps *p, int i, float *out)
{
    const char *t = tok_or_eol(p, i);
    if (i >= p->ntok) return fail(p, MURAL_EFORMAT, "a number", t);
    char *end;
    errno = 0;
    double d = strtod(t, &end);
    if (end == t || *end) return fail(p, MURAL_EFORMAT, "a number", t);
    if (!isfinite(d) || fabs(d) > 1e30) return fail(p, MURAL_EFORMAT, "a finite number", t);
    *out = (float)d;
    return 0;
}

static int num_in(ps *p, int i, float lo, float hi, int open, const char *what, float *out)
{
    int r = num(p, i, out);
    if (r) return r;
    if (open ? !(*out > lo && *out < hi) : !(*out >= lo && *out <= hi))
        return fail(p, MURAL_EINVAL, what, p->tok[i]);
    return 0;
}

static int integer(ps *p, int i, long lo, long hi, const char *what, long *out)
{
    const char *t = tok_or_eol(p, i);
    if (i >= p->ntok) return fail(p, MURAL_EFORMAT, what, t);
    char *end;
    errno = 0;
    long v = strtol(t, &end, 10);
    if (end == t || *end) return fail(p, MURAL_EFORMAT, what, t);
    if (errno == ERANGE || v < lo || v > hi) return fail(p, MURAL_ERANGE, what, t);
    *out = v;
    return 0;
}

static int vec(ps *p, int i, vec3 *v)
{
    int r;
    if ((r = num(p, i, &v->x)) || (r = num(p, i + 1, &v->y)) || (r = num(p, i + 2, &v->z)))
        return r;
    return 0;
}

static int color(ps *p, int i, int n, float *c)
{
    for (int k = 0; k < n; k++) {
        int r = num_in(p, i + k, 0, 1, 0, "a colour component in 0..1", &c[k]);
        if (r) return r;
    }
    return 0;
}

static int on_off(ps *p, const char *on, const char *off, int *out)
{
    char what[64];
    snprintf(what, sizeof what, "'%s' or '%s'", on, off);
    int r = nargs(p, 1, what);
    if (r) return r;
    if (!strcmp(p->tok[1], on)) *out = 1;
    else if (!strcmp(p->tok[1], off)) *out = 0;
    else return fail(p, MURAL_EFORMAT, what, p->tok[1]);
    return 0;
}

static int path_arg(ps *p, char *dst)
{
    int r = nargs(p, 1, "a path");
    if (r) return r;
    size_t n = strlen(p->tok[1]);
    if (n == 0) return fail(p, MURAL_EFORMAT, "a path", "\"\"");
    if (n >= SCENE_PATH_MAX)
        return err_set(p->e, MURAL_ERANGE, "%s:%d: expected a path under %d bytes, got %zu bytes",
                       p->name, p->line, SCENE_PATH_MAX, n);
    memcpy(dst, p->tok[1], n + 1);
    return 0;
}

/* Finishes the open volume: builds its transfer function from the collected points. */
static int close_volume(ps *p)
{
    if (p->cur != CUR_VOLUME) return 0;
    p->cur = CUR_NONE;
    scene_volume *v = &p->s->vol[p->s->nvolumes - 1];
    if (p->keep_tf && p->npts == 0) return 0;
    if (p->labels) {
        int r = tf_from_labels(&v->tf, p->pts, p->npts, p->tf_unit);
        if (r == MURAL_ERANGE)
            return err_set(p->e, r, "%s:%d: expected visible 'label' values (opacity > 0) "
                           "spanning at most %d consecutive integers", p->name, p->vol_line, TF_MAX - 2);
        if (r)
            return err_set(p->e, MURAL_EINVAL, "%s:%d: expected a valid label table",
                           p->name, p->vol_line);
        return 0;
    }
    if (p->npts < 2)
        return err_set(p->e, MURAL_EFORMAT, "%s:%d: expected at least 2 'tf' points for this "
                       "volume, got %d", p->name, p->vol_line, p->npts);
    if (!(p->pts[p->npts - 1].value > p->pts[0].value))
        return err_set(p->e, MURAL_EINVAL, "%s:%d: expected 'tf' values spanning a range, got "
                       "all equal to %g", p->name, p->vol_line, (double)p->pts[0].value);
    if (tf_from_points(&v->tf, p->pts, p->npts, TF_MAX, p->tf_unit) != 0)
        return err_set(p->e, MURAL_EINVAL, "%s:%d: expected a valid transfer function",
                       p->name, p->vol_line);
    return 0;
}

static int kw_mesh(ps *p)
{
    int r;
    if ((r = close_volume(p))) return r;
    if (p->s->nmeshes >= SCENE_MAX_MESHES)
        return err_set(p->e, MURAL_ERANGE, "%s:%d: expected at most %d meshes, got more",
                       p->name, p->line, SCENE_MAX_MESHES);
    scene_mesh *m = &p->s->mesh[p->s->nmeshes];
    memset(m, 0, sizeof *m);
    if ((r = path_arg(p, m->path))) return r;
    m->xform = mat4_identity();
    m->color[0] = m->color[1] = m->color[2] = 0.8f;
    m->color[3] = 1.0f;
    m->shading = SHADE_GOURAUD;
    m->cull_back = 0;
    p->s->nmeshes++;
    p->cur = CUR_MESH;
    return 0;
}

static int kw_volume(ps *p)
{
    int r;
    if ((r = close_volume(p))) return r;
    if (p->s->nvolumes >= SCENE_MAX_VOLUMES)
        return err_set(p->e, MURAL_ERANGE, "%s:%d: expected at most %d volumes, got more",
                       p->name, p->line, SCENE_MAX_VOLUMES);
    scene_volume *v = &p->s->vol[p->s->nvolumes];
    memset(v, 0, sizeof *v);
    if ((r = path_arg(p, v->path))) return r;
    v->step = 0.0f;
    v->shade = 0;
    v->skip = 1;
    p->s->nvolumes++;
    p->cur = CUR_VOLUME;
    p->vol_line = p->line;
    p->npts = 0;
    p->labels = 0;
    p->tf_unit = 1.0f;
    p->keep_tf = 0;
    return 0;
}

/* `tetmesh PATH`: a volume whose data is a tetrahedral mesh; the volume property lines
 * (tf, tf_unit, step, preint, reference, ert) apply to it. */
static int kw_tetmesh(ps *p)
{
    int r = kw_volume(p);
    if (!r) p->s->vol[p->s->nvolumes - 1].tet = 1;
    return r;
}

/* Mesh property lines: the open object must be a mesh. */
static int mesh_prop(ps *p, const char *kw)
{
    if (p->cur != CUR_MESH) return fail(p, MURAL_EFORMAT, "a 'mesh PATH' line before", kw);
    scene_mesh *m = &p->s->mesh[p->s->nmeshes - 1];
    int r;
    vec3 v;
    float f;
    if (!strcmp(kw, "translate")) {
        if ((r = nargs(p, 3, "3 numbers")) || (r = vec(p, 1, &v))) return r;
        m->xform = mat4_mul(mat4_translate(v), m->xform);
    } else if (!strcmp(kw, "scale")) {
        if (p->ntok == 2) {
            if ((r = num(p, 1, &f))) return r;
            v = v3(f, f, f);
        } else if ((r = nargs(p, 3, "1 or 3 numbers")) || (r = vec(p, 1, &v))) {
            return r;
        }
        if (v.x == 0 || v.y == 0 || v.z == 0)
            return fail(p, MURAL_EINVAL, "non-zero scale factors", "0");
        m->xform = mat4_mul(mat4_scale(v), m->xform);
    } else if (!strcmp(kw, "rotate")) {
        if ((r = nargs(p, 4, "angle and axis x y z")) || (r = num(p, 1, &f)) ||
            (r = vec(p, 2, &v)))
            return r;
        if (v3_len(v) <= 0) return fail(p, MURAL_EINVAL, "a non-zero rotation axis", "0 0 0");
        m->xform = mat4_mul(mat4_rotate(f, v), m->xform);
    } else if (!strcmp(kw, "color")) {
        if (p->ntok != 4 && p->ntok != 5)
            return fail(p, MURAL_EFORMAT, "r g b [a]", tok_or_eol(p, p->ntok < 4 ? p->ntok : 5));
        m->color[3] = 1.0f;
        if ((r = color(p, 1, p->ntok - 1, m->color))) return r;
        /* The rasterizers write opaque fragments only (no fragment lists in visibility
         * order): a translucent mesh would silently come out opaque, so refuse it. */
        if (m->color[3] < 1.0f)
            return fail(p, MURAL_EUNSUP, "alpha 1 (translucent meshes are not supported: "
                        "doc/scene-format.md)", p->tok[4]);
    } else if (!strcmp(kw, "shading")) {
        int g;
        if ((r = on_off(p, "gouraud", "flat", &g))) return r;
        m->shading = g ? SHADE_GOURAUD : SHADE_FLAT;
    } else {   /* cull */
        if ((r = on_off(p, "back", "none", &m->cull_back))) return r;
    }
    return 0;
}

static int volume_prop(ps *p, const char *kw)
{
    if (p->cur != CUR_VOLUME) return fail(p, MURAL_EFORMAT, "a 'volume PATH' line before", kw);
    scene_volume *v = &p->s->vol[p->vol_index > 0 ? p->vol_index - 1 : p->s->nvolumes - 1];
    int r;
    if (!strcmp(kw, "tf") || !strcmp(kw, "label")) {
        int lab = !strcmp(kw, "label");
        /* one point adds to the volume's points; a tf line of several is a whole transfer
         * function and replaces the points before it (label lines add to labels); switching
         * between tf and label lines replaces the other kind, so --set 'label ...' turns a
         * scene's volume into a label volume */
        int n = (p->ntok - 1) / 5, cap = lab ? TF_MAX - 2 : MAX_TF_POINTS;
        if (n < 1 || (p->ntok - 1) % 5)
            return fail(p, MURAL_EFORMAT, "value r g b a, once or repeated", "end of line");
        if ((n > 1 && !lab) || lab != p->labels) p->npts = 0;
        p->labels = lab;
        if (p->keep_tf && p->npts == 0) p->vol_line = p->line;   /* scene_apply: name this line */
        for (int k = 0; k < n; k++) {
            int i = 1 + 5 * k;
            if (p->npts >= cap)
                return err_set(p->e, MURAL_ERANGE, "%s:%d: expected at most %d '%s' points, "
                               "got more", p->name, p->line, cap, kw);
            tf_point *t = &p->pts[p->npts];
            if ((r = num(p, i, &t->value)) || (r = color(p, i + 1, 4, &t->r))) return r;
            if (lab) {
                if (!(t->value == floorf(t->value)) || fabsf(t->value) > 16777216.0f)
                    return fail(p, MURAL_EINVAL, "an integer label value", p->tok[i]);
                for (int q = 0; q < p->npts; q++)
                    if (p->pts[q].value == t->value)
                        return fail(p, MURAL_EINVAL, "each label value once", p->tok[i]);
            } else if (p->npts > 0 && t->value < p->pts[p->npts - 1].value) {
                return fail(p, MURAL_EINVAL, "'tf' values in increasing order", p->tok[i]);
            }
            p->npts++;
        }
    } else if (!strcmp(kw, "step")) {
        if (p->ntok >= 2 && !strcmp(p->tok[1], "auto")) {
            if ((r = nargs(p, 2, "'auto' and a PSNR target in dB")) ||
                (r = num_in(p, 2, 10, 200, 0, "a PSNR target in 10..200 dB", &v->step_auto_db)))
                return r;
            v->step = 0.0f;
        } else {
            if ((r = nargs(p, 1, "a step")) ||
                (r = num_in(p, 1, 0, 1e30f, 0, "a step >= 0 (0: automatic)", &v->step)))
                return r;
            v->step_auto_db = 0.0f;
        }
    } else if (!strcmp(kw, "ert")) {
        if ((r = nargs(p, 1, "a threshold")) ||
            (r = num_in(p, 1, 0, 1, 0, "a termination threshold in 0..1 (1: off)", &v->ert)))
            return r;
        if (!(v->ert > 0)) return fail(p, MURAL_EINVAL, "a termination threshold > 0", p->tok[1]);
    } else if (!strcmp(kw, "brick")) {
        long b;
        if ((r = nargs(p, 1, "a brick side")) ||
            (r = integer(p, 1, 4, 32, "a brick side 4, 8, 16 or 32", &b)))
            return r;
        if (b != 4 && b != 8 && b != 16 && b != 32)
            return fail(p, MURAL_EINVAL, "a brick side 4, 8, 16 or 32", p->tok[1]);
        v->brick = (int)b;
    } else if (!strcmp(kw, "skip")) {
        if ((r = on_off(p, "on", "off", &v->skip))) return r;
    } else if (!strcmp(kw, "reference")) {
        if ((r = on_off(p, "on", "off", &v->reference))) return r;
    } else if (!strcmp(kw, "preint")) {
        if ((r = on_off(p, "on", "off", &v->preint))) return r;
    } else if (!strcmp(kw, "sample")) {
        if ((r = on_off(p, "nearest", "linear", &v->nearest))) return r;
    } else if (!strcmp(kw, "tf_unit")) {
        if ((r = nargs(p, 1, "a length")) ||
            (r = num_in(p, 1, 0, 1e30f, 1, "a length > 0", &p->tf_unit)))
            return r;
    } else {   /* shade */
        if ((r = on_off(p, "on", "off", &v->shade))) return r;
    }
    return 0;
}

static int kw_light(ps *p)
{
    scene *s = p->s;
    if (p->default_lights) { s->nlights = 0; p->default_lights = 0; }
    if (p->ntok == 2 && !strcmp(p->tok[1], "none")) { s->nlights = 0; return 0; }
    if (s->nlights >= SCENE_MAX_LIGHTS)
        return err_set(p->e, MURAL_ERANGE, "%s:%d: expected at most %d lights, got more",
                       p->name, p->line, SCENE_MAX_LIGHTS);
    scene_light *l = &s->light[s->nlights];
    float c[3];
    int r;
    if ((r = nargs(p, 6, "direction x y z and colour r g b")) || (r = vec(p, 1, &l->dir)) ||
        (r = color(p, 4, 3, c)))
        return r;
    if (v3_len(l->dir) <= 0) return fail(p, MURAL_EINVAL, "a non-zero light direction", "0 0 0");
    l->dir = v3_norm(l->dir);
    l->color = v3(c[0], c[1], c[2]);
    s->nlights++;
    return 0;
}

static int kw_orbit(ps *p)
{
    camera_path *cp = &p->s->path;
    int r = nargs(p, 4, "axis start end frames");
    if (r) return r;
    const char *a = p->tok[1];
    if (!strcmp(a, "x")) cp->axis = 0;
    else if (!strcmp(a, "y")) cp->axis = 1;
    else if (!strcmp(a, "z")) cp->axis = 2;
    else return fail(p, MURAL_EFORMAT, "axis x, y or z", a);
    long frames;
    if ((r = num(p, 2, &cp->start_deg)) || (r = num(p, 3, &cp->end_deg)) ||
        (r = integer(p, 4, 1, MAX_FRAMES, "frames 1..100000", &frames)))
        return r;
    cp->frames = (int)frames;
    return 0;
}

static int top_level(ps *p, const char *kw)
{
    scene *s = p->s;
    camera *c = &s->cam;
    int r;
    if (!strcmp(kw, "image")) {
        long w, h;
        if ((r = nargs(p, 2, "width height")) ||
            (r = integer(p, 1, 1, IMAGE_MAX_DIM, "a width 1..32768", &w)) ||
            (r = integer(p, 2, 1, IMAGE_MAX_DIM, "a height 1..32768", &h)))
            return r;
        if (image_check_size(w, h) != 0)
            return fail(p, MURAL_ERANGE, "an image of at most 2^28 pixels", p->tok[1]);
        s->width = (int)w;
        s->height = (int)h;
    } else if (!strcmp(kw, "background")) {
        if (p->ntok != 4 && p->ntok != 5)
            return fail(p, MURAL_EFORMAT, "r g b [a]", tok_or_eol(p, p->ntok < 4 ? p->ntok : 5));
        s->background[3] = 1.0f;
        return color(p, 1, p->ntok - 1, s->background);
    } else if (!strcmp(kw, "eye") || !strcmp(kw, "center") || !strcmp(kw, "up")) {
        vec3 *v = kw[0] == 'e' ? &c->eye : kw[0] == 'c' ? &c->center : &c->up;
        if ((r = nargs(p, 3, "x y z")) || (r = vec(p, 1, v))) return r;
        p->cam_line = p->line;
        p->seen |= kw[0] == 'e' ? SCENE_FIT_EYE : kw[0] == 'c' ? SCENE_FIT_CENTER : 0;
    } else if (!strcmp(kw, "view")) {
        vec3 v;
        if ((r = nargs(p, 3, "x y z")) || (r = vec(p, 1, &v))) return r;
        if (!(v3_len(v) > 0)) return fail(p, MURAL_EINVAL, "a non-zero view direction", "0 0 0");
        s->view_dir = v3_norm(v);
        p->cam_line = p->line;
    } else if (!strcmp(kw, "fov")) {
        if ((r = nargs(p, 1, "an angle")) ||
            (r = num_in(p, 1, 0, 180, 1, "a field of view in (0, 180) degrees", &c->fovy_deg)))
            return r;
        c->ortho = 0;
    } else if (!strcmp(kw, "ortho")) {
        if ((r = nargs(p, 1, "a height")) ||
            (r = num_in(p, 1, 0, 1e30f, 1, "an ortho height > 0", &c->ortho_height)))
            return r;
        c->ortho = 1;
    } else if (!strcmp(kw, "near")) {
        if ((r = nargs(p, 1, "a distance")) ||
            (r = num_in(p, 1, 0, 1e30f, 1, "a near distance > 0", &c->znear)))
            return r;
        p->near_line = p->line;
        p->seen |= SCENE_FIT_NEAR;
    } else if (!strcmp(kw, "far")) {
        if ((r = nargs(p, 1, "a distance")) ||
            (r = num_in(p, 1, 0, 1e30f, 1, "a far distance > 0", &c->zfar)))
            return r;
        p->far_line = p->line;
        p->seen |= SCENE_FIT_FAR;
    } else if (!strcmp(kw, "orbit")) {
        return kw_orbit(p);
    } else if (!strcmp(kw, "ambient")) {
        if ((r = nargs(p, 1, "an intensity")) ||
            (r = num_in(p, 1, 0, 1, 0, "an ambient intensity in 0..1", &s->ambient)))
            return r;
    } else if (!strcmp(kw, "light")) {
        return kw_light(p);
    } else {
        return 1;   /* not a top-level keyword */
    }
    return 0;
}

/* Splits p's line buffer into tokens; a token starting with '"' runs to the next '"'. */
static int tokenize(ps *p, char *l)
{
    p->ntok = 0;
    for (;;) {
        while (*l == ' ' || *l == '\t') l++;
        if (!*l || *l == '#') return 0;
        if (p->ntok == MAX_TOK) return fail(p, MURAL_EFORMAT, "end of line", l);
        if (*l == '"') {
            char *q = strchr(l + 1, '"');
            if (!q) return fail(p, MURAL_EFORMAT, "a closing '\"'", l);
            p->tok[p->ntok++] = l + 1;
            *q = '\0';
            l = q + 1;
            if (*l && *l != ' ' && *l != '\t') return fail(p, MURAL_EFORMAT, "a space", l);
            continue;
        }
        p->tok[p->ntok++] = l;
        while (*l && *l != ' ' && *l != '\t') l++;
        if (*l) *l++ = '\0';
    }
}

static int line(ps *p, char *l)
{
    int r = tokenize(p, l);
    if (r || p->ntok == 0) return r;
    const char *kw = p->tok[0];
    if (!strcmp(kw, "mesh")) return kw_mesh(p);
    if (!strcmp(kw, "volume")) return kw_volume(p);
    if (!strcmp(kw, "tetmesh")) return kw_tetmesh(p);
    if (!strcmp(kw, "translate") || !strcmp(kw, "scale") || !strcmp(kw, "rotate") ||
        !strcmp(kw, "color") || !strcmp(kw, "shading") || !strcmp(kw, "cull"))
        return mesh_prop(p, kw);
    if (!strcmp(kw, "tf") || !strcmp(kw, "step") || !strcmp(kw, "shade") ||
        !strcmp(kw, "tf_unit") || !strcmp(kw, "ert") || !strcmp(kw, "brick") ||
        !strcmp(kw, "skip") || !strcmp(kw, "reference") || !strcmp(kw, "preint") ||
        !strcmp(kw, "label") || !strcmp(kw, "sample"))
        return volume_prop(p, kw);
    r = top_level(p, kw);
    if (r == 1) return fail(p, MURAL_EFORMAT, "a scene keyword (doc/scene-format.md)", kw);
    return r;
}

static int finish(ps *p)
{
    int r = close_volume(p);
    if (r) return r;
    camera *c = &p->s->cam;
    if (!(c->zfar > c->znear)) {
        p->line = p->far_line > p->near_line ? p->far_line : p->near_line;
        return err_set(p->e, MURAL_EINVAL, "%s:%d: expected near < far, got near %g, far %g",
                       p->name, p->line, (double)c->znear, (double)c->zfar);
    }
    if (camera_check(c) != 0)
        return err_set(p->e, MURAL_EINVAL, "%s:%d: expected eye != center and up not parallel "
                       "to the view direction, got an unusable camera", p->name, p->cam_line);
    if (p->applying) {
        /* lines on top of a scene (scene_apply): an eye line ends the fit, center / near /
         * far lines keep what they set; a built-in scene (fit 0) stays as it is */
        if (p->seen & SCENE_FIT_EYE) p->s->fit = 0;
        else if (p->s->fit) p->s->fit &= ~p->seen;
    } else if (!(p->seen & SCENE_FIT_EYE)) {
        /* no eye: render/scene/fit.h places it */
        p->s->fit = SCENE_FIT_EYE | (~p->seen & (SCENE_FIT_CENTER | SCENE_FIT_NEAR | SCENE_FIT_FAR));
    }
    if (p->s->fit & SCENE_FIT_EYE) {
        /* `view` and `up` must make a camera */
        vec3 d = p->s->view_dir, u = v3_norm(c->up);
        if (fabsf(v3_dot(d, u)) > 0.9999f)
            return err_set(p->e, MURAL_EINVAL, "%s:%d: expected an up direction not parallel to "
                           "the view direction (%g %g %g), got an unusable camera", p->name,
                           p->cam_line, (double)d.x, (double)d.y, (double)d.z);
    }
    return 0;
}

void scene_default(scene *s)
{
    memset(s, 0, sizeof *s);
    s->width = s->height = 512;
    s->background[3] = 1.0f;
    camera_default(&s->cam);
    s->path.axis = 1;
    s->path.frames = 1;
    s->ambient = 0.2f;
    s->nlights = 1;
    s->light[0].dir = v3_norm(v3(-1, 1, 1));
    s->light[0].color = v3(1, 1, 1);
    s->view_dir = v3(0, 0, -1);
    s->aa = 1;
}

/* Every line of text through line(), then the closing checks. */
static int parse_lines(ps *p, const char *text, size_t len)
{
    mural_error *e = p->e;
    char l[LINE_CAP];
    size_t pos = 0;
    int r = 0;
    while (r == 0 && pos < len) {
        const char *nl = memchr(text + pos, '\n', len - pos);
        size_t end = nl ? (size_t)(nl - text) : len, n = end - pos;
        p->line++;
        if (n > 0 && text[pos + n - 1] == '\r') n--;
        if (n >= sizeof l) {
            r = err_set(e, MURAL_EFORMAT, "%s:%d: expected a line under %d bytes, got %zu",
                        p->name, p->line, LINE_CAP, n);
            break;
        }
        memcpy(l, text + pos, n);
        l[n] = '\0';
        pos = nl ? end + 1 : len;
        if (strlen(l) != n) {
            r = fail(p, MURAL_EFORMAT, "text", "a NUL byte");
            break;
        }
        r = line(p, l);
    }
    if (r == 0) r = finish(p);
    return r;
}

int scene_parse(const char *text, size_t len, const char *name, scene *out, mural_error *e)
{
    scene_default(out);
    ps *p = mem_calloc(1, sizeof *p);
    if (!p) return err_set(e, MURAL_ENOMEM, "%s: out of memory", name ? name : "scene");
    p->name = name ? name : "scene";
    p->s = out;
    p->e = e;
    p->default_lights = 1;
    int r = parse_lines(p, text, len);
    mem_free(p);
    if (r != 0) scene_default(out);
    return r;
}

int scene_apply(scene *s, const char *text, size_t len, const char *name, mural_error *e)
{
    ps *p = mem_calloc(1, sizeof *p);
    if (!p) return err_set(e, MURAL_ENOMEM, "%s: out of memory", name ? name : "option");
    p->name = name ? name : "option";
    p->s = s;
    p->e = e;
    p->cur = s->nvolumes > 0 ? CUR_VOLUME : s->nmeshes > 0 ? CUR_MESH : CUR_NONE;
    p->keep_tf = p->cur == CUR_VOLUME;
    /* new points keep the volume's tf_unit (its table's reference step) */
    p->tf_unit = p->keep_tf && s->vol[s->nvolumes - 1].tf.ref_step > 0
                     ? s->vol[s->nvolumes - 1].tf.ref_step : 1.0f;
    p->near_line = p->far_line = p->cam_line = p->vol_line = 1;
    p->applying = 1;
    int r = parse_lines(p, text, len);
    mem_free(p);
    return r;
}

int scene_volume_set(scene *s, const char *text, const char *name, mural_error *e)
{
    static const char *const knobs[] = { "step", "ert", "brick", "skip", "reference", "preint",
                                          "shade", "sample" };
    ps *p = mem_calloc(1, sizeof *p);
    if (!p) return err_set(e, MURAL_ENOMEM, "%s: out of memory", name ? name : "option");
    p->name = name ? name : "option";
    p->s = s;
    p->e = e;
    p->line = 1;
    p->cur = CUR_VOLUME;
    char l[LINE_CAP];
    int r = 0;
    if (strlen(text) >= sizeof l) r = fail(p, MURAL_EFORMAT, "a shorter setting", "a long line");
    if (!r) {
        snprintf(l, sizeof l, "%s", text);
        r = tokenize(p, l);
    }
    int known = 0;
    for (size_t i = 0; !r && p->ntok > 0 && i < sizeof knobs / sizeof knobs[0]; i++)
        known |= !strcmp(p->tok[0], knobs[i]);
    if (!r && !known)
        r = fail(p, MURAL_EFORMAT, "step, ert, brick, skip, reference, preint, shade or sample",
                 p->ntok ? p->tok[0] : "nothing");
    for (int i = 0; !r && i < s->nvolumes; i++) {
        p->vol_index = i + 1;
        r = volume_prop(p, p->tok[0]);
    }
    mem_free(p);
    return r;
}

int scene_load(const char *path, scene *out, mural_error *e)
{
    scene_default(out);
    const char *slash = strrchr(path, '/');
    size_t dl = slash ? (slash == path ? 1 : (size_t)(slash - path)) : 1;
    if (dl >= SCENE_PATH_MAX)
        return err_set(e, MURAL_ERANGE, "%s: expected a folder name under %d bytes", path,
                       SCENE_PATH_MAX);
    uint8_t *buf;
    size_t n;
    int r = file_read_all(path, SCENE_FILE_MAX, &buf, &n, e);
    if (r == MURAL_ENOENT) r = MURAL_EIO;
    if (r) return r;
    r = scene_parse((const char *)buf, n, path, out, e);
    mem_free(buf);
    if (r != 0) return r;
    if (!slash) memcpy(out->dir, ".", 2);
    else if (slash == path) memcpy(out->dir, "/", 2);
    else { memcpy(out->dir, path, dl); out->dir[dl] = '\0'; }
    return 0;
}

int scene_resolve(const scene *s, const char *path, char *buf, size_t bufsize)
{
    size_t pl = strlen(path);
    if (path[0] == '/' || !strncmp(path, "builtin:", 8) || !s->dir[0]) {
        if (pl + 1 > bufsize) return MURAL_ERANGE;
        memcpy(buf, path, pl + 1);
        return 0;
    }
    size_t dl = strlen(s->dir);
    int sep = dl > 0 && s->dir[dl - 1] != '/';
    if (dl + (size_t)sep + pl + 1 > bufsize) return MURAL_ERANGE;
    memcpy(buf, s->dir, dl);
    if (sep) buf[dl] = '/';
    memcpy(buf + dl + (size_t)sep, path, pl + 1);
    return 0;
}

camera scene_camera(const scene *s, int frame) { return camera_at(&s->cam, &s->path, frame); }
