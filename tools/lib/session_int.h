/* The state of one `mural session` (private to tools/lib/session_cmds.c and
 * session_state.c). */
#ifndef MURAL_TOOLS_LIB_SESSION_INT_H
#define MURAL_TOOLS_LIB_SESSION_INT_H

#include "core/camera.h"
#include "core/image.h"
#include "core/scene.h"
#include "render/session/lang.h"
#include "render/session/master.h"
#include "tools/lib/framewriter.h"
#include "tools/lib/renderopts.h"
#include "tools/lib/session_cmds.h"

struct msess {
    vm          *ses;
    sess_master *m;
    int          verbose;
    long         nodes;              /* asked for (set -nodes), 0: the live slots */
    render_opts  o;                  /* the run's parameters (set) */
    char        *base;               /* the loaded scene's text */
    size_t       blen;
    char         scene_name[256], scene_dir[512];
    int          nvol, nmesh;
    int          ntf[SCENE_MAX_VOLUMES];
    double       tf[SCENE_MAX_VOLUMES][5 * SESS_TF_MAX];
    sess_camera  cam;
    int          img_w, img_h;
    char         out[1024];          /* "" = frames discarded */
    int          rendered, last_frames;
    double       last_s, last_first_s;
    int        (*poll)(void *ud);
    void        *poll_ud;
    frame_writer *fw;
    double       t_render;
    double       t_first;
    camera       scam;               /* the loaded scene's camera */
    int          stf_n;              /* the loaded scene's tf points of volume 0 */
    double       stf[5 * SESS_TF_MAX];
    image        last;               /* the last frame delivered (view page) */
    int          seq;                /* frames delivered so far */
    int          busy;
    char        *stats[64];          /* the last frames' stats lines, a ring */
    int          nstats;
};

#endif
