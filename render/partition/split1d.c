/* One-dimensional splits: the optimal contiguous split by dynamic programming and the
 * equal-length split it is measured against (the slab example of doc/sort-last.md).
 *
 * best[k][j] is the least cost of cutting the first j weights into k runs, with cost the sum
 * of (run sum - mean)^2; best[k][j] = min over i of best[k-1][i] + (S[j] - S[i] - mean)^2,
 * prefix sums S.  Minimising squared deviations from the mean with a fixed total is the
 * same as minimising the sum of squared run sums, so the mean only shifts the values. */
#include "render/partition/partition.h"

#include "core/mem.h"

#include <math.h>

int part_split_1d_equal(int n, int parts, int *cuts)
{
    if (n < 0 || parts < 1) return MURAL_EINVAL;
    for (int i = 0; i <= parts; i++) cuts[i] = (int)((long long)i * n / parts);
    return 0;
}

void part_run_sums(const double *w, const int *cuts, int parts, double *sums)
{
    for (int i = 0; i < parts; i++) {
        double s = 0;
        for (int j = cuts[i]; j < cuts[i + 1]; j++) s += w[j];
        sums[i] = s;
    }
}

int part_split_1d_optimal(const double *w, int n, int parts, int *cuts)
{
    if (!w || parts < 1 || parts > n || n > (1 << 20)) return MURAL_EINVAL;
    for (int i = 0; i < n; i++)
        if (!isfinite(w[i]) || w[i] < 0) return MURAL_EINVAL;
    size_t cells;
    if (!mem_mul_ok((size_t)(parts + 1), (size_t)(n + 1), &cells)) return MURAL_ERANGE;
    double *S = mem_alloc_array((size_t)n + 1, sizeof *S);
    double *best = mem_alloc_array(cells, sizeof *best);
    int *from = mem_alloc_array(cells, sizeof *from);
    if (!S || !best || !from) {
        mem_free(S);
        mem_free(best);
        mem_free(from);
        return MURAL_ENOMEM;
    }
    S[0] = 0;
    for (int i = 0; i < n; i++) S[i + 1] = S[i] + w[i];
    double mean = S[n] / parts;
#define AT(k, j) ((size_t)(k) * (size_t)(n + 1) + (size_t)(j))
    for (int j = 0; j <= n; j++) {
        double d = S[j] - mean;
        best[AT(1, j)] = j >= 1 ? d * d : INFINITY;
        from[AT(1, j)] = 0;
    }
    for (int k = 2; k <= parts; k++)
        for (int j = 0; j <= n; j++) {
            double b = INFINITY;
            int bi = -1;
            /* the previous k-1 runs need at least k-1 weights; this run at least one */
            for (int i = k - 1; i <= j - 1; i++) {
                double d = S[j] - S[i] - mean;
                double c = best[AT(k - 1, i)] + d * d;
                if (c < b) {
                    b = c;
                    bi = i;
                }
            }
            best[AT(k, j)] = b;
            from[AT(k, j)] = bi;
        }
    cuts[parts] = n;
    for (int k = parts; k >= 1; k--) cuts[k - 1] = from[AT(k, cuts[k])];
    cuts[0] = 0;
#undef AT
    mem_free(S);
    mem_free(best);
    mem_free(from);
    return 0;
}
