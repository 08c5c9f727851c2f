/* The view of a scene frame for the volume caster.  Its own file so programs that do not use
 * scenes do not link the scene module. */
#include "render/volume/vr_internal.h"

#include <string.h>

void vr_view_from_scene(const scene *s, int frame, vr_view *view)
{
    memset(view, 0, sizeof *view);
    view->cam = scene_camera(s, frame);
    view->width = s->width;
    view->height = s->height;
    view->ambient = s->ambient;
    view->nlights = s->nlights < 0 ? 0 : s->nlights > SCENE_MAX_LIGHTS ? SCENE_MAX_LIGHTS
                                                                       : s->nlights;
    memcpy(view->light, s->light, sizeof view->light);
}
