/* The view page's look at a session (tools/lib/session_cmds.h: msess_state_json,
 * msess_last_png, msess_stats_json). */
#include "tools/lib/session_int.h"
#include "core/mem.h"
#include "core/png.h"

#include <stdio.h>
#include <string.h>

int msess_state_json(msess *s, char *out, size_t cap)
{
    camera c = s->scam;
    if (s->cam.have_eye) { c.eye.x = (float)s->cam.eye[0]; c.eye.y = (float)s->cam.eye[1]; c.eye.z = (float)s->cam.eye[2]; }
    if (s->cam.have_center) { c.center.x = (float)s->cam.center[0]; c.center.y = (float)s->cam.center[1]; c.center.z = (float)s->cam.center[2]; }
    if (s->cam.have_up) { c.up.x = (float)s->cam.up[0]; c.up.y = (float)s->cam.up[1]; c.up.z = (float)s->cam.up[2]; }
    double fov = s->cam.have_fov ? s->cam.fov : c.fovy_deg;
    const double *tf = s->ntf[0] ? s->tf[0] : s->stf;
    int ntf = s->ntf[0] ? s->ntf[0] : s->stf_n;
    size_t k = (size_t)snprintf(out, cap, "{\"seq\": %d, \"busy\": %d, \"loaded\": %d, \"open\": %d, "
        "\"volumes\": %d, \"eye\": [%g, %g, %g], \"center\": [%g, %g, %g], \"up\": [%g, %g, %g], "
        "\"fov\": %g, \"nodes\": %d, \"live\": %d, \"tf\": [", s->seq, s->busy, s->base != NULL,
        s->m != NULL, s->base ? s->nvol : 0, c.eye.x, c.eye.y, c.eye.z, c.center.x, c.center.y,
        c.center.z, c.up.x, c.up.y, c.up.z, fov, s->m ? sess_master_nodes(s->m) : 0,
        s->m && !s->busy ? sess_master_living_nodes(s->m) : 0);
    for (int i = 0; s->base && s->nvol > 0 && i < ntf && k < cap; i++)
        k += (size_t)snprintf(out + k, cap - k, "%s[%g, %g, %g, %g, %g]", i ? ", " : "", tf[5 * i],
                              tf[5 * i + 1], tf[5 * i + 2], tf[5 * i + 3], tf[5 * i + 4]);
    if (k < cap) k += (size_t)snprintf(out + k, cap - k, "]}");
    return k < cap ? 0 : MURAL_ERANGE;
}

int msess_last_png(msess *s, unsigned char **png, size_t *len)
{
    if (!s->last.rgba8) return MURAL_ENOENT;
    return png_encode(&s->last, 1, 1, png, len, NULL);
}

int msess_stats_json(msess *s, char **out)
{
    size_t n = 3;
    int first = s->nstats > 64 ? s->nstats - 64 : 0;
    for (int i = first; i < s->nstats; i++) if (s->stats[i % 64]) n += strlen(s->stats[i % 64]) + 2;
    char *b = mem_alloc(n);
    if (!b) return MURAL_ENOMEM;
    size_t k = 0;
    b[k++] = '[';
    for (int i = first; i < s->nstats; i++) {
        const char *l = s->stats[i % 64];
        if (!l) continue;
        if (k > 1) b[k++] = ',';
        memcpy(b + k, l, strlen(l));
        k += strlen(l);
    }
    b[k++] = ']';
    b[k] = 0;
    *out = b;
    return 0;
}
