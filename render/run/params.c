/* Run parameters and the small helpers both sides of a run use: defaults and checks of the
 * parameters (the master checks them, every worker checks them again), loading the scene a
 * setup names, the frame range, the fault-injection knob, the plane set of pieces, the
 * receive of run messages and the CPU clock a node charges its work to. */
#include "render/run/common.h"
#include "core/aa.h"
#include "core/clock.h"
#include "core/prec.h"
#include "render/balance/balance.h"
#include "render/compose/compose.h"
#include "render/scene/fit.h"
#include "render/scene/job.h"
#include "render/scene/scenes.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

void run_params_default(run_params *p)
{
    memset(p, 0, sizeof *p);
    p->mode = RUN_SORT_FIRST;
    snprintf(p->balance, sizeof p->balance, "dynamic");
    snprintf(p->compose, sizeof p->compose, "bswap");
    p->in_flight = 2;
    p->zlib = -1;
    p->threads = 1;
    p->timeout = 60.0;
    p->fail_rank = -1;
}

int run_check_params(const run_params *p, mural_error *e)
{
    if (p->mode != RUN_SORT_FIRST && p->mode != RUN_SORT_LAST)
        return err_set(e, MURAL_EINVAL, "mode must be sort-first or sort-last");
    if (p->renderer[0] && !renderer_find(p->renderer))
        return err_set(e, MURAL_EINVAL, "unknown renderer '%s' (raster, osmesa, volume, mixed)", p->renderer);
    if (p->mode == RUN_SORT_FIRST && !lb_strategy_find(p->balance))
        return err_set(e, MURAL_EINVAL, "unknown balance '%s' (static, dynamic, adaptive, reactive)", p->balance);
    if (p->mode == RUN_SORT_LAST && !comp_strategy_find(p->compose))
        return err_set(e, MURAL_EINVAL, "unknown compose '%s' (direct, bswap, tree)", p->compose);
    if (p->tile_w < 0 || p->tile_h < 0 || (p->tile_w > 0) != (p->tile_h > 0))
        return err_set(e, MURAL_EINVAL, "tiles must be WxH with both positive");
    if (p->granularity < 0 || p->granularity > 4096)
        return err_set(e, MURAL_EINVAL, "granularity must be in 0..4096");
    if (p->in_flight < 1 || p->in_flight > 64)
        return err_set(e, MURAL_EINVAL, "frames in flight must be 1..64");
    if (p->precision && !prec_pixel_size(p->precision))
        return err_set(e, MURAL_EINVAL, "precision must be float, half or u8");
    if (p->zlib < -1 || p->zlib > 9) return err_set(e, MURAL_EINVAL, "zlib level must be -1..9");
    if (p->threads < 0 || p->threads > 256) return err_set(e, MURAL_EINVAL, "threads must be 0..256");
    if (p->first < 0 || p->count < 0) return err_set(e, MURAL_EINVAL, "bad frame range");
    if (p->aa < 0 || p->aa > AA_MAX)
        return err_set(e, MURAL_EINVAL, "supersampling --aa must be 1..%d", AA_MAX);
    if (!(p->timeout > 0)) return err_set(e, MURAL_EINVAL, "timeout must be > 0");
    if (p->compositors < 0 || p->compositors > 4096)
        return err_set(e, MURAL_EINVAL, "compositors must be 0..4096");
    if (p->compositors > 0 && (p->mode != RUN_SORT_LAST || strcmp(p->compose, "tree") != 0))
        return err_set(e, MURAL_EINVAL, "compositors need sort-last with compose tree");
    if (p->fail_mode < RUN_FAULT_STOP || p->fail_mode > RUN_FAULT_TRUNC_ALL ||
        (p->fail_mode == RUN_FAULT_SLOW && (p->fail_after < 0 || p->fail_after > 10000)) ||
        (p->fail_mode == RUN_FAULT_TRUNC_ALL && p->mode != RUN_SORT_FIRST))
        return err_set(e, MURAL_EINVAL, "fault mode must be 0..4 (slow: 0..10000 ms; 4: "
                       "sort-first)");
    return 0;
}

int run_check_layout(const run_params *p, int render_nodes, mural_error *e)
{
    int rc = run_check_params(p, e);
    return rc ? rc : run_sl_compositors_check(p, render_nodes, e);
}

int run_load_scene(const run_source *src, const run_params *p, scene *s, mural_error *e)
{
    if (src->builtin[0]) {
        if (scenes_get(src->builtin, s) != 0)
            return err_set(e, MURAL_ENOENT, "no built-in scene '%s'", src->builtin);
        /* with a built-in, text is the launcher's scene lines (--set, --eye, ...) */
        int rc = src->text && src->len ? scene_apply(s, src->text, src->len, "option", e) : 0;
        if (rc) return rc;
    } else {
        int rc = scene_parse(src->text ? src->text : "", src->text ? src->len : 0, src->name, s, e);
        if (rc) return rc;
        snprintf(s->dir, sizeof s->dir, "%s", src->dir);
    }
    if (p->orbit_set) {
        if (p->orbit.axis < 0 || p->orbit.axis > 2 || p->orbit.frames < 1 || p->orbit.frames > 100000)
            return err_set(e, MURAL_EINVAL, "orbit: axis must be x, y or z and frames 1..100000");
        s->path = p->orbit;
    }
    int rc = fit_scene_camera(s, e);   /* no `eye`: every rank fits the same camera */
    if (rc) return rc;
    if (p->aa > 1) {
        if (image_check_size((long)s->width * p->aa, (long)s->height * p->aa) != 0)
            return err_set(e, MURAL_ERANGE, "--aa %d: a %dx%d frame supersampled is over the "
                           "image limits", p->aa, s->width, s->height);
        if (p->mode == RUN_SORT_LAST) { s->width *= p->aa; s->height *= p->aa; }
        else s->aa = p->aa;
    }
    return 0;
}

int run_finish_frame(const run_params *p, const scene *s, image *full, image *out,
                     mural_error *e)
{
    if (p->mode == RUN_SORT_LAST && p->aa > 1) {
        image small;
        int rc = aa_downsample(full, p->aa, &small);
        image_fini(full);
        if (rc) {
            memset(out, 0, sizeof *out);
            return err_set(e, rc, "cannot box-filter a supersampled frame");
        }
        *full = small;
    }
    return job_finish_move(s, full, 0, out, e);
}

void run_out_size(const run_params *p, const scene *s, int *width, int *height)
{
    int n = p->mode == RUN_SORT_LAST && p->aa > 1 ? p->aa : 1;
    *width = s->width / n;
    *height = s->height / n;
}

void run_frame_range(const run_params *p, const scene *s, int *first, int *count)
{
    int total = s->path.frames > 0 ? s->path.frames : 1;
    int f = p->first < total ? p->first : total - 1;
    int n = p->count > 0 ? p->count : total - f;
    if (n > total - f) n = total - f;
    *first = f;
    *count = n;
}

int run_fail_here(const run_params *p, int rank, int nth)
{
    if (rank != p->fail_rank || p->fail_after <= 0) return 0;
    if (p->fail_mode == RUN_FAULT_TRUNC_ALL) return nth >= p->fail_after;
    return p->fail_mode <= RUN_FAULT_TRUNC && nth == p->fail_after;
}

void run_straggle(const run_params *p, int rank, int nth)
{
    if (rank != p->fail_rank) return;
    double s = 0;
    if (p->fail_mode == RUN_FAULT_SLOW) s = p->fail_after / 1000.0;
    else if (p->fail_mode == RUN_FAULT_HANG && nth == p->fail_after)
        s = 3 * p->timeout < 60 ? 3 * p->timeout : 60;
    if (!(s > 0)) return;
    struct timespec ts = { (time_t)s, (long)((s - (double)(time_t)s) * 1e9) };
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {}
}

unsigned run_piece_planes(const run_params *p, const scene *s)
{
    const renderer *r = renderer_find(p->renderer[0] ? p->renderer : job_default_renderer(s));
    return r && (r->planes & IMG_RGBAF) ? IMG_RGBAF : IMG_RGBA8;
}

int run_is_mixed(const run_params *p, const scene *s)
{
    return renderer_find(p->renderer[0] ? p->renderer : job_default_renderer(s)) == &renderer_mixed;
}

int run_recv(comm *c, int src, void **buf, size_t *len, int *from)
{
    return comm_recv(c, src, RUN_TAG, buf, len, from);
}

double run_cpu_now(const run_params *p)
{
    /* With one render thread the calling thread's clock is exact and unaffected by other
     * nodes sharing the process (in-process runs); with more, the process clock. */
    return p->threads == 1 ? clock_thread_cpu() : clock_process_cpu();
}
