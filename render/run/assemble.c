/* Frame assembly.  Each frame in flight owns a full-frame image and a received flag per
 * piece; pieces are blitted into place when they arrive.  Tiling is checked once, at
 * collect_begin, with a per-pixel coverage count, so later pieces only need their rectangle
 * compared with the declared one. */
#include "render/run/assemble.h"
#include "core/mem.h"

#include <string.h>

typedef struct slot {
    int       used;
    int       frame;
    int       n, got;
    img_rect *rects;
    unsigned char *have;
    image     img;
} slot;

struct collector {
    int     width, height, max;
    unsigned planes;
    slot   *slots;
    collect_stats st;
};

int collect_create(int width, int height, unsigned planes, int max_frames, collector **out)
{
    *out = NULL;
    int rc = image_check_size(width, height);
    if (rc) return rc;
    if (max_frames < 1 || max_frames > 1024 || !planes) return MURAL_EINVAL;
    collector *c = mem_calloc(1, sizeof *c);
    if (!c) return MURAL_ENOMEM;
    c->slots = mem_calloc((size_t)max_frames, sizeof *c->slots);
    if (!c->slots) { mem_free(c); return MURAL_ENOMEM; }
    c->width = width; c->height = height; c->max = max_frames; c->planes = planes;
    *out = c;
    return 0;
}

static void slot_clear(slot *s)
{
    mem_free(s->rects);
    mem_free(s->have);
    image_fini(&s->img);
    memset(s, 0, sizeof *s);
}

void collect_destroy(collector *c)
{
    if (!c) return;
    for (int i = 0; i < c->max; i++) slot_clear(&c->slots[i]);
    mem_free(c->slots);
    mem_free(c);
}

static slot *find(const collector *c, int frame)
{
    for (int i = 0; i < c->max; i++)
        if (c->slots[i].used && c->slots[i].frame == frame) return &c->slots[i];
    return NULL;
}

int collect_check_tiling(int width, int height, const img_rect *r, int n, mural_error *e)
{
    if (n < 1) return err_set(e, MURAL_EINVAL, "frame layout has no pieces");
    unsigned char *cover = mem_calloc((size_t)width * (size_t)height, 1);
    if (!cover) return err_set(e, MURAL_ENOMEM, "no memory for coverage map");
    int rc = 0;
    long area = 0;
    for (int i = 0; i < n && !rc; i++) {
        if (r[i].w <= 0 || r[i].h <= 0 || r[i].x < 0 || r[i].y < 0 || r[i].x > width - r[i].w ||
            r[i].y > height - r[i].h) {
            rc = err_set(e, MURAL_EINVAL, "piece %d (%d,%d %dx%d) lies outside the %dx%d frame",
                         i, r[i].x, r[i].y, r[i].w, r[i].h, width, height);
            break;
        }
        for (int y = r[i].y; y < r[i].y + r[i].h && !rc; y++)
            for (int x = r[i].x; x < r[i].x + r[i].w; x++) {
                unsigned char *p = &cover[(size_t)y * (size_t)width + (size_t)x];
                if (*p) {
                    rc = err_set(e, MURAL_EINVAL, "piece %d overlaps another at pixel (%d,%d)",
                                 i, x, y);
                    break;
                }
                *p = 1;
            }
        area += (long)r[i].w * r[i].h;
    }
    if (!rc && area != (long)width * height)
        rc = err_set(e, MURAL_EINVAL, "pieces cover %ld of %ld pixels", area,
                     (long)width * height);
    mem_free(cover);
    return rc;
}

int collect_begin(collector *c, int frame, const img_rect *rects, int n, mural_error *e)
{
    if (frame < 0) return err_set(e, MURAL_EINVAL, "frame number %d < 0", frame);
    if (find(c, frame)) return err_set(e, MURAL_EINVAL, "frame %d already declared", frame);
    slot *s = NULL;
    for (int i = 0; i < c->max && !s; i++)
        if (!c->slots[i].used) s = &c->slots[i];
    if (!s) return err_set(e, MURAL_ELIMIT, "%d frames already in flight", c->max);
    int rc = collect_check_tiling(c->width, c->height, rects, n, e);
    if (rc) return rc;
    s->rects = mem_alloc_array((size_t)n, sizeof *rects);
    s->have = mem_calloc((size_t)n, 1);
    if (!s->rects || !s->have ||
        image_init(&s->img, c->width, c->height, c->planes) != 0) {
        slot_clear(s);
        return err_set(e, MURAL_ENOMEM, "no memory for frame %d", frame);
    }
    memcpy(s->rects, rects, (size_t)n * sizeof *rects);
    s->n = n;
    s->frame = frame;
    s->used = 1;
    return 0;
}

int collect_add(collector *c, int frame, int piece, const image *im, mural_error *e)
{
    slot *s = find(c, frame);
    if (!s) { c->st.rejected++; return err_set(e, MURAL_ENOENT, "frame %d not expected", frame); }
    if (piece < 0 || piece >= s->n) {
        c->st.rejected++;
        return err_set(e, MURAL_EINVAL, "frame %d has no piece %d", frame, piece);
    }
    img_rect r = s->rects[piece];
    if (im->x != r.x || im->y != r.y || im->width != r.w || im->height != r.h) {
        c->st.rejected++;
        return err_set(e, MURAL_EINVAL,
                       "frame %d piece %d is %d,%d %dx%d, expected %d,%d %dx%d", frame, piece,
                       im->x, im->y, im->width, im->height, r.x, r.y, r.w, r.h);
    }
    if ((im->planes & c->planes) != c->planes) {
        c->st.rejected++;
        return err_set(e, MURAL_EINVAL, "frame %d piece %d lacks image planes", frame, piece);
    }
    if (s->have[piece]) { c->st.duplicates++; return 1; }
    image_blit(&s->img, im);
    s->have[piece] = 1;
    s->got++;
    c->st.pieces++;
    return 0;
}

int collect_complete(const collector *c, int frame)
{
    const slot *s = find(c, frame);
    if (!s) return MURAL_ENOENT;
    return s->got == s->n;
}

int collect_missing(const collector *c, int frame, int *missing, int cap)
{
    const slot *s = find(c, frame);
    if (!s) return MURAL_ENOENT;
    int k = 0;
    for (int i = 0; i < s->n; i++)
        if (!s->have[i]) {
            if (k < cap) missing[k] = i;
            k++;
        }
    return k;
}

int collect_take(collector *c, int frame, image *out)
{
    slot *s = find(c, frame);
    if (!s) return MURAL_ENOENT;
    if (s->got != s->n) return MURAL_EAGAIN;
    *out = s->img;
    memset(&s->img, 0, sizeof s->img);
    slot_clear(s);
    c->st.frames++;
    return 0;
}

int collect_drop(collector *c, int frame)
{
    slot *s = find(c, frame);
    if (!s) return MURAL_ENOENT;
    slot_clear(s);
    return 0;
}

collect_stats collect_get_stats(const collector *c) { return c->st; }
