/* mural up / mural down over ssh (tools/lib/remote.h): the remote command line, one ssh per
 * host name, and the per-port results read back from the script's lines. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/mem.h"
#include "tools/lib/remote.h"
#include "tools/lib/sshrun.h"

const char *remote_state_name(int state)
{
    switch (state) {
    case REMOTE_STARTED: return "started";
    case REMOTE_RUNNING: return "already running";
    case REMOTE_STOPPED: return "stopped";
    case REMOTE_NOT_RUNNING: return "not running";
    default: return "failed";
    }
}

/* Appends s single-quoted for a POSIX shell ('it'\''s') to the buffer at *b (grown). */
static int quote(char **b, size_t *len, size_t *cap, const char *s)
{
    size_t need = *len + 4 * strlen(s) + 4;
    if (need > *cap) {
        size_t c = need * 2;
        char *nb = mem_realloc(*b, c);
        if (!nb) return -1;
        *b = nb;
        *cap = c;
    }
    char *p = *b + *len;
    *p++ = ' ';
    *p++ = '\'';
    for (; *s; s++) {
        if (*s == '\'') { memcpy(p, "'\\''", 4); p += 4; }
        else *p++ = *s;
    }
    *p++ = '\'';
    *p = 0;
    *len = (size_t)(p - *b);
    return 0;
}

char *remote_command(remote_action a, const remote_opts *o, const int *ports, int n)
{
    size_t len = 5, cap = 64;
    char *b = mem_alloc(cap);
    const char *fixed[] = { remote_script, "mural-remote", a == REMOTE_UP ? "up" : "down",
                            o->prefix, o->run_dir ? o->run_dir : "", o->bind ? o->bind : "" };
    if (!b) return NULL;
    memcpy(b, "sh -c", 6);
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++)
        if (quote(&b, &len, &cap, fixed[i]) != 0) { mem_free(b); return NULL; }
    for (int i = 0; i < n; i++) {
        char num[16];
        snprintf(num, sizeof num, "%d", ports[i]);
        if (quote(&b, &len, &cap, num) != 0) { mem_free(b); return NULL; }
    }
    return b;
}

static int state_of(const char *w, size_t n)
{
    static const struct { const char *name; int state; } t[] = {
        { "started", REMOTE_STARTED }, { "running", REMOTE_RUNNING }, { "stopped", REMOTE_STOPPED },
        { "not-running", REMOTE_NOT_RUNNING }, { "failed", REMOTE_FAILED },
    };
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++)
        if (strlen(t[i].name) == n && !memcmp(w, t[i].name, n)) return t[i].state;
    return -1;
}

/* One "mural-remote: PORT STATE DETAIL" line into the results of the ports it names. */
static void take_line(const char *l, size_t n, const int *ports, int np, remote_result *res, char *seen)
{
    static const char tag[] = "mural-remote: ";
    if (n < sizeof tag - 1 || memcmp(l, tag, sizeof tag - 1)) return;
    l += sizeof tag - 1;
    n -= sizeof tag - 1;
    size_t a = 0;
    while (a < n && l[a] != ' ') a++;
    int all = a == 1 && l[0] == '*', port = all ? 0 : atoi(l);
    size_t b = a + (a < n), c = b;
    while (c < n && l[c] != ' ') c++;
    int st = state_of(l + b, c - b);
    if (st < 0) return;
    size_t d = c + (c < n);
    const char *detail = l + d;
    int dlen = (int)(n - d);
    for (int i = 0; i < np; i++) {
        if (!all && ports[i] != port) continue;
        if (seen[i] && all) continue;
        seen[i] = 1;
        res[i].state = st;
        res[i].pid = 0;
        res[i].why[0] = 0;
        if (st == REMOTE_STARTED || st == REMOTE_RUNNING || st == REMOTE_STOPPED) {
            char *end;
            res[i].pid = strtol(detail, &end, 10);
            while (*end == ' ' && end < detail + dlen) end++;
            int rest = (int)(detail + dlen - end);
            if (rest > 0) snprintf(res[i].why, sizeof res[i].why, "%.*s", rest, end);
        } else snprintf(res[i].why, sizeof res[i].why, "%.*s", dlen, detail);
    }
}

void remote_parse(const char *out, int status, int timed_out, const int *ports, int n,
                  remote_result *res)
{
    char seen[HOSTFILE_MAX_HOSTS + 1] = { 0 };
    const char *last = NULL;
    size_t lastn = 0;
    for (const char *l = out; *l;) {
        const char *nl = strchr(l, '\n');
        size_t len = nl ? (size_t)(nl - l) : strlen(l);
        size_t use = len && l[len - 1] == '\r' ? len - 1 : len;
        if (!strncmp(l, "mural-remote: ", 14)) take_line(l, use, ports, n, res, seen);
        else if (use) { last = l; lastn = use; }
        l += len + (nl != NULL);
    }
    for (int i = 0; i < n; i++) {
        if (seen[i]) continue;
        res[i].state = REMOTE_FAILED;
        res[i].pid = 0;
        if (timed_out) snprintf(res[i].why, sizeof res[i].why, "no answer before the timeout (killed)");
        else if (last) snprintf(res[i].why, sizeof res[i].why, "%.*s", (int)lastn, last);
        else if (status == -1) snprintf(res[i].why, sizeof res[i].why, "the ssh command could not start");
        else snprintf(res[i].why, sizeof res[i].why, "the ssh command exited %d without a word", status);
    }
}

int remote_run(const hostfile *hf, remote_action a, const remote_opts *o, const uint8_t *secret,
               size_t slen, remote_result *res, mural_error *e)
{
    int n = hf->n, groups = 0, rc = 0;
    int *group = mem_calloc((size_t)n, sizeof *group), *ports = mem_calloc((size_t)n, sizeof *ports);
    int *first = mem_calloc((size_t)n, sizeof *first);
    sshrun_job *jobs = mem_calloc((size_t)n, sizeof *jobs);
    char **cmds = mem_calloc((size_t)n, sizeof *cmds);
    char *(*argvs)[7] = mem_calloc((size_t)n, sizeof *argvs);
    if (!group || !ports || !first || !jobs || !cmds || !argvs) {
        rc = err_set(e, MURAL_ENOMEM, "out of memory");
        goto out;
    }
    /* one job per host name, in the order of first appearance */
    for (int i = 0; i < n; i++) {
        if (hf->hosts[i].name[0] == '-') {
            rc = err_set(e, MURAL_EINVAL, "host name '%s' starts with '-' (refused: ssh would "
                         "take it for an option)", hf->hosts[i].name);
            goto out;
        }
        int g = 0;
        while (g < groups && strcmp(hf->hosts[first[g]].name, hf->hosts[i].name)) g++;
        if (g == groups) first[groups++] = i;
        group[i] = g;
    }
    char dash_c[] = "-c", shell[] = "/bin/sh", name[] = "mural-ssh";
    char *sshline = NULL;
    size_t sl = strlen(o->ssh) + 8;
    if (!(sshline = mem_alloc(sl))) { rc = err_set(e, MURAL_ENOMEM, "out of memory"); goto out; }
    snprintf(sshline, sl, "%s \"$@\"", o->ssh);   /* the shell splits --ssh as the user wrote it */
    for (int g = 0; g < groups; g++) {
        int np = 0;
        for (int i = 0; i < n; i++) if (group[i] == g) ports[np++] = hf->hosts[i].port;
        if (!(cmds[g] = remote_command(a, o, ports, np))) { rc = err_set(e, MURAL_ENOMEM, "out of memory"); break; }
        char **v = argvs[g];
        v[0] = shell; v[1] = dash_c; v[2] = sshline; v[3] = name;
        v[4] = (char *)hf->hosts[first[g]].name; v[5] = cmds[g]; v[6] = NULL;
        jobs[g].argv = v;
        jobs[g].in = a == REMOTE_UP ? secret : NULL;
        jobs[g].inlen = a == REMOTE_UP ? slen : 0;
    }
    if (!rc) rc = sshrun_all(jobs, groups, o->timeout, e);
    for (int g = 0; g < groups && !rc; g++) {
        int np = 0;
        remote_result r[HOSTFILE_MAX_HOSTS];
        for (int i = 0; i < n; i++) if (group[i] == g) ports[np++] = hf->hosts[i].port;
        remote_parse(jobs[g].out, jobs[g].status, jobs[g].timed_out, ports, np, r);
        np = 0;
        for (int i = 0; i < n; i++) if (group[i] == g) res[i] = r[np++];
    }
    mem_free(sshline);
out:
    if (cmds) for (int g = 0; g < n; g++) mem_free(cmds[g]);
    mem_free(cmds);
    mem_free(argvs);
    mem_free(jobs);
    mem_free(first);
    mem_free(ports);
    mem_free(group);
    return rc;
}
