/* The session's command language (doc/session.md): splitting a command line into words and
 * the parsers of the arguments that are more than one word, plus the scene text a render
 * sends (the loaded scene with the session's changes).  No I/O: every function fills its
 * outputs or returns MURAL_EFORMAT / MURAL_EINVAL with what was expected in e. */
#ifndef MURAL_RENDER_SESSION_LANG_H
#define MURAL_RENDER_SESSION_LANG_H

#include <stddef.h>

#include "core/err.h"

#define SESS_MAX_ARGS  400
#define SESS_LINE_MAX  8192
#define SESS_TF_MAX    64

/* Splits line (changed in place) into at most max words: blanks separate, "..." groups (no
 * escapes), # starts a comment.  Returns the word count (0 for a blank line) or
 * MURAL_EFORMAT (unclosed quote, too many words). */
int sess_split(char *line, char **argv, int max, mural_error *e);

/* A number word (finite, |x| <= 1e30). */
int sess_number(const char *w, double *out, mural_error *e);
/* An integer word in [lo, hi]. */
int sess_int(const char *w, long lo, long hi, long *out, mural_error *e);
/* "WxH", each 1..32768. */
int sess_size(const char *w, int *width, int *height, mural_error *e);
/* `render rotation AXIS START,END:N`: axis x|y|z, degrees, N frames 1..100000. */
int sess_rotation(const char *axis, const char *spec, char *ax, double *start, double *end,
                  int *frames, mural_error *e);

/* What `camera` sets; have_* say which parts were named (the others keep the scene's). */
typedef struct sess_camera {
    int    have_eye, have_center, have_up, have_fov;
    double eye[3], center[3], up[3], fov;
} sess_camera;
/* `camera [eye X Y Z] [center X Y Z] [up X Y Z] [fov D]` (argv[0] is "camera"): the named
 * parts into *c (others unchanged).  At least one part. */
int sess_camera_parse(int argc, char **argv, sess_camera *c, mural_error *e);

/* `tf VOLUME VALUE R G B A ...` (argv[0] is "tf"): volume index, then 2..SESS_TF_MAX points
 * of five numbers (colour and opacity 0..1, values non-decreasing).  OUT: pts (5 each). */
int sess_tf_parse(int argc, char **argv, int *volume, double *pts, int *npts, mural_error *e);

/* The scene text of a render: `base` (len bytes) with the tf lines of each volume v that has
 * ntf[v] > 0 replaced by tf[v] (ntf[v] points of five numbers), then `extra` (lines, may be
 * NULL) appended.  OUT: *out (mem_alloc'd, NUL-terminated), *outlen.  MURAL_ENOMEM. */
int sess_scene_text(const char *base, size_t len, int nvol, const int *ntf,
                    const double *const *tf, const char *extra, char **out, size_t *outlen,
                    mural_error *e);

/* The tf points of volume vol in scene text (its `tf VALUE R G B A` lines) into pts (cap
 * points of five numbers).  Returns how many (0: none or no such volume). */
int sess_scene_tf_points(const char *text, size_t len, int vol, double *pts, int cap);

#endif
