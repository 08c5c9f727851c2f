/* The same measurements as tools/bench/mural-bench-net, with PVM 3 (Debian's pvm/pvm-dev), for
 * scripts/bench-pvm.sh: round trip of 8 B and 1 KiB, bandwidth 64 KiB .. 64 MiB, spawn latency
 * for 1 and 16 tasks; once with the default route (through the pvmds) and once with
 * PvmRouteDirect.  Best of 3 rounds.  Not built by the Makefile (it needs libpvm3). */
#include <pvm3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

static const int sizes[4] = { 64 << 10, 1 << 20, 16 << 20, 64 << 20 };

static int reps_for(int size)
{
    int r = (int)((512L << 20) / size);
    return r < 4 ? 4 : r > 2000 ? 2000 : r;
}

static int slave(const char *role)
{
    int parent = pvm_parent();
    if (!strcmp(role, "hi")) {
        pvm_initsend(PvmDataRaw);
        pvm_send(parent, 5);
        pvm_exit();
        return 0;
    }
    if (!strcmp(role, "direct")) pvm_setopt(PvmRoute, PvmRouteDirect);
    char *buf = malloc(64 << 20);
    memset(buf, 1, 64 << 20);
    for (;;) {
        int bid = pvm_recv(parent, -1), len, tag, src;
        pvm_bufinfo(bid, &len, &tag, &src);
        if (tag == 1) {
            pvm_upkbyte(buf, len, 1);
            pvm_initsend(PvmDataRaw);
            pvm_pkbyte(buf, len, 1);
            pvm_send(parent, 1);
        } else if (tag == 2) {
            pvm_upkbyte(buf, len, 1);
        } else if (tag == 3) {
            pvm_initsend(PvmDataRaw);
            pvm_send(parent, 3);
        } else {
            break;
        }
    }
    free(buf);
    pvm_exit();
    return 0;
}

static void measure(int tid, char *buf, double *res)
{
    int small[2] = { 8, 1024 };
    for (int s = 0; s < 2; s++) {
        int n = 2000;
        double t0 = now();
        for (int i = 0; i < n; i++) {
            pvm_initsend(PvmDataRaw);
            pvm_pkbyte(buf, small[s], 1);
            pvm_send(tid, 1);
            pvm_recv(tid, 1);
        }
        res[s] = (now() - t0) / n;
    }
    for (int s = 0; s < 4; s++) {
        int r = reps_for(sizes[s]);
        double t0 = now();
        for (int i = 0; i < r; i++) {
            pvm_initsend(PvmDataInPlace);
            pvm_pkbyte(buf, sizes[s], 1);
            pvm_send(tid, 2);
        }
        pvm_initsend(PvmDataRaw);
        pvm_send(tid, 3);
        pvm_recv(tid, 3);
        res[2 + s] = (double)sizes[s] * r / (now() - t0);
    }
}

static double spawn_latency(const char *self, int n)
{
    int tids[16];
    char *args[] = { (char *)"hi", NULL };
    double t0 = now();
    if (pvm_spawn((char *)self, args, PvmTaskDefault, "", n, tids) != n) return -1;
    for (int i = 0; i < n; i++) pvm_recv(-1, 5);
    return now() - t0;
}

int main(int argc, char **argv)
{
    if (pvm_parent() >= 0 || pvm_parent() == PvmParentNotSet) {
        if (pvm_parent() >= 0) return slave(argc > 1 ? argv[1] : "hi");
    }
    const char *self = argc > 1 ? argv[1] : argv[0];
    char *buf = malloc(64 << 20);
    memset(buf, 1, 64 << 20);
    const char *route[2] = { "default", "direct" };
    for (int ro = 0; ro < 2; ro++) {
        pvm_setopt(PvmRoute, ro ? PvmRouteDirect : PvmDontRoute);
        if (!ro) pvm_setopt(PvmRoute, PvmAllowDirect);
        int tid;
        char *args[] = { (char *)(ro ? "direct" : "default"), NULL };
        if (pvm_spawn((char *)self, args, PvmTaskDefault, "", 1, &tid) != 1) {
            fprintf(stderr, "pvm-bench: spawn failed\n");
            return 1;
        }
        double best[6] = { 1e9, 1e9, 0, 0, 0, 0 }, res[6];
        for (int k = 0; k < 3; k++) {
            measure(tid, buf, res);
            for (int s = 0; s < 2; s++) if (res[s] < best[s]) best[s] = res[s];
            for (int s = 2; s < 6; s++) if (res[s] > best[s]) best[s] = res[s];
        }
        pvm_initsend(PvmDataRaw);
        pvm_send(tid, 9);
        printf("pvm %s rtt8 %.2f\n", route[ro], best[0] * 1e6);
        printf("pvm %s rtt1k %.2f\n", route[ro], best[1] * 1e6);
        for (int s = 0; s < 4; s++) printf("pvm %s bw%d %.0f\n", route[ro], sizes[s] >> 10, best[2 + s] / 1e6);
    }
    double s1 = 1e9, s16 = 1e9;
    for (int k = 0; k < 3; k++) {
        double a = spawn_latency(self, 1), b = spawn_latency(self, 16);
        if (a >= 0 && a < s1) s1 = a;
        if (b >= 0 && b < s16) s16 = b;
    }
    printf("pvm spawn1 %.1f\npvm spawn16 %.1f\n", s1 * 1e3, s16 * 1e3);
    free(buf);
    pvm_exit();
    return 0;
}
