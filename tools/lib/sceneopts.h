/* The scene options every render program takes (mural render, mural-render, mural-mpi):
 * --size WxH, --eye X,Y,Z, --center X,Y,Z, --up X,Y,Z, --fov DEG and --set LINE.  Each
 * becomes one scene line ("image W H", "eye X Y Z", ..., the --set line itself) applied as
 * if it were written after the scene's last line, in the order given (doc/scene-format.md,
 * "Scene lines from the command line").  The launchers' volume knobs (--step ...) are such
 * lines too.  One parser, so every program takes the same spellings and refuses the same
 * bad values with the same message. */
#ifndef MURAL_TOOLS_LIB_SCENEOPTS_H
#define MURAL_TOOLS_LIB_SCENEOPTS_H

#include <stddef.h>

#include "core/err.h"
#include "core/scene.h"
#include "render/run/run.h"

#define SCENEOPT_MAX_LINES 64

typedef struct scene_opts {
    int    n;                              /* lines */
    size_t len;                            /* bytes of text */
    char   text[8192];                     /* the lines, each ending in '\n' */
    char   from[SCENEOPT_MAX_LINES][96];   /* the option each came from, for messages */
} scene_opts;

/* The option help lines of the scene options. */
#define SCENEOPT_HELP \
    "  --size WxH              image size (the scene's 'image W H')\n" \
    "  --eye X,Y,Z, --center X,Y,Z, --up X,Y,Z, --fov DEG   the camera (the scene's\n" \
    "                          'eye', 'center', 'up', 'fov' lines)\n" \
    "  --set LINE              any scene line, e.g. --set 'tf 0 0 0 0 0 255 1 1 1 1' or\n" \
    "                          --set background=1,1,1 (KEY=V1,V2 means 'KEY V1 V2'); taken\n" \
    "                          as the scene's last line, after the options before it;\n" \
    "                          several allowed (doc/scene-format.md)\n"

/* 1 if `a` is a scene option (it takes a value); else 0. */
int sceneopt_is(const char *a);

/* Adds the line of scene option `a` with value `val`.  0; -1 for a bad value, with what was
 * expected in why ("expected WxH ..."). */
int sceneopt_add(scene_opts *so, const char *a, const char *val, char *why, size_t whylen);

/* Adds a scene line as it is (no '\n' in it), `from` naming its option in messages.
 * 0, or -1 when there are too many lines or bytes. */
int sceneopt_line(scene_opts *so, const char *line, const char *from);

/* The scene SCENE argument `arg` names (a built-in or a scene file) with the lines applied:
 * a file's text gets them after its last line, a built-in gets them through scene_apply.
 * Errors as scene_load and scene_parse, MURAL_ENOENT when arg is neither a built-in nor a
 * file; an error in a line from an option names the option ("--fov 200: expected ..."). */
int sceneopt_load(const scene_opts *so, const char *arg, scene *s, mural_error *e);

/* The same for a run's source (tools/lib/opts.h opt_scene_source): the lines appended to a
 * scene file's text, or made the text of a built-in (render/run/run.h), *text (what to
 * mem_free) replaced; the result parsed once as the nodes will.  0, or the error. */
int sceneopt_source(const scene_opts *so, run_source *src, char **text, mural_error *e);

#endif
