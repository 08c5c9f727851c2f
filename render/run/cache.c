/* The worker's kept job (render/run/cache.h).  The key is what the loaded data depends on:
 * renderer, threads, the data the scene names, and the share (a hash of the bytes that name
 * it, with their length). */
#include "render/run/cache.h"
#include "core/mem.h"
#include "render/scene/loadvol.h"

#include <stdio.h>
#include <string.h>

struct run_cache {
    job            *j;
    char            renderer[32];
    int             threads;
    uint64_t        share_hash;
    size_t          share_len;
    scene          *data;          /* the scene the job was loaded for (its data names) */
    int             info_ok;
    volume          info;          /* volume 0's grid, no samples */
    scene          *info_scene;
    run_cache_stats st;
};

int run_cache_create(run_cache **out)
{
    *out = mem_calloc(1, sizeof **out);
    if (!*out) return MURAL_ENOMEM;
    (*out)->data = mem_calloc(2, sizeof *(*out)->data);
    if (!(*out)->data) { mem_free(*out); *out = NULL; return MURAL_ENOMEM; }
    (*out)->info_scene = (*out)->data + 1;
    return 0;
}

void run_cache_drop(run_cache *k)
{
    if (!k) return;
    job_close(k->j);
    k->j = NULL;
    k->st.data_bytes = 0;
}

void run_cache_destroy(run_cache *k)
{
    if (!k) return;
    run_cache_drop(k);
    mem_free(k->data);
    mem_free(k);
}

void run_cache_get_stats(const run_cache *k, run_cache_stats *st)
{
    if (!k) { memset(st, 0, sizeof *st); return; }
    *st = k->st;
}

static uint64_t fnv(const void *p, size_t n)
{
    const unsigned char *b = p;
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; i++) { h ^= b[i]; h *= 1099511628211ull; }
    return h;
}

static const char *renderer_of(const scene *s, const job_opts *o)
{
    return o->renderer ? o->renderer : job_default_renderer(s);
}

/* The share key: the caller's bytes plus the volume box of o. */
static uint64_t share_key(const job_opts *o, const void *share, size_t slen)
{
    uint64_t h = fnv(share, share ? slen : 0);
    int box[7] = { o->has_box, o->box_lo[0], o->box_lo[1], o->box_lo[2], o->box_hi[0],
                   o->box_hi[1], o->box_hi[2] };
    return h ^ (fnv(box, sizeof box) * 31u);
}

int run_cache_find(run_cache *k, const scene *s, const job_opts *o, const void *share,
                   size_t slen, job **out, mural_error *e)
{
    *out = NULL;
    if (!k || !k->j) return 0;
    int fits = !strcmp(k->renderer, renderer_of(s, o)) && k->threads == o->threads &&
               k->share_hash == share_key(o, share, slen) && k->share_len == slen &&
               job_same_data(k->data, s);
    if (!fits) { run_cache_drop(k); return 0; }
    int again = 0;
    int rc = job_retarget(k->j, s, &again, e);
    if (rc) { run_cache_drop(k); return rc; }
    k->st.reuses++;
    k->st.reprepares += again;
    *out = k->j;
    return 1;
}

int run_cache_open(run_cache *k, const scene *s, const job_opts *o, const void *share,
                   size_t slen, job **out, mural_error *e)
{
    if (!k) return job_open(s, o, out, e);
    run_cache_drop(k);
    int rc = job_open(s, o, out, e);
    if (rc) return rc;
    k->j = *out;
    snprintf(k->renderer, sizeof k->renderer, "%s", renderer_of(s, o));
    k->threads = o->threads;
    k->share_hash = share_key(o, share, slen);
    k->share_len = slen;
    *k->data = *s;
    k->st.loads++;
    k->st.data_bytes = job_data_bytes(*out);
    return 0;
}

void run_cache_release(run_cache *k, job *j)
{
    if (!j || (k && k->j == j)) return;
    job_close(j);
}

int run_cache_volume_info(run_cache *k, const scene *s, volume *info, mural_error *e)
{
    if (k && k->info_ok && job_same_data(k->info_scene, s)) {
        *info = k->info;
        return 0;
    }
    int rc = load_volume_info(s, 0, info, e);
    if (rc || !k) return rc;
    k->info = *info;
    *k->info_scene = *s;
    k->info_ok = 1;
    return 0;
}
