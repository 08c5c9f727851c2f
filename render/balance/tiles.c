/* Plan helpers shared by the strategies: tile grids, loads, the replay of a plan with
 * true costs (what the unit tests and benchmarks use to measure LB), and the LB ratio. */
#include "render/balance/balance_int.h"

#include "core/mem.h"

#include <math.h>
#include <string.h>

void lb_plan_fini(lb_plan *p)
{
    if (!p) return;
    mem_free(p->tasks);
    memset(p, 0, sizeof *p);
}

void lb_state_fini(lb_state *s)
{
    if (!s) return;
    mem_free(s->smooth);
    mem_free(s->assign);
    memset(s, 0, sizeof *s);
}

void lb_grid_for_count(int width, int height, int count, int *nx, int *ny)
{
    if (count < 1) count = 1;
    /* nx/ny close to width/height so tiles are near-square, nx*ny close to count */
    double ax = sqrt((double)count * width / height);
    int x = (int)lround(ax);
    if (x < 1) x = 1;
    if (x > width) x = width;
    int y = (int)lround((double)count / x);
    if (y < 1) y = 1;
    if (y > height) y = height;
    *nx = x;
    *ny = y;
}

/* Grid with nx x ny tiles: even splits when tw is 0, else tiles of tw x th pixels with the
 * remainder in the last row and column. */
static int grid(int width, int height, int nx, int ny, int tw, int th, const lb_costmap *cost,
                lb_plan *p)
{
    memset(p, 0, sizeof *p);
    if (nx < 1 || ny < 1 || nx > width || ny > height) return MURAL_EINVAL;
    if ((long)nx * ny > LB_MAX_TASKS) return MURAL_ERANGE;
    p->tasks = mem_calloc((size_t)nx * (size_t)ny, sizeof *p->tasks);
    if (!p->tasks) return MURAL_ENOMEM;
    p->ntasks = nx * ny;
    for (int ty = 0; ty < ny; ty++)
        for (int tx = 0; tx < nx; tx++) {
            int x0, x1, y0, y1;
            if (tw > 0) {
                x0 = tx * tw;
                x1 = tx == nx - 1 ? width : x0 + tw;
                y0 = ty * th;
                y1 = ty == ny - 1 ? height : y0 + th;
            } else {
                x0 = (int)((long long)tx * width / nx);
                x1 = (int)((long long)(tx + 1) * width / nx);
                y0 = (int)((long long)ty * height / ny);
                y1 = (int)((long long)(ty + 1) * height / ny);
            }
            lb_task *t = &p->tasks[ty * nx + tx];
            t->rect = (img_rect){ x0, y0, x1 - x0, y1 - y0 };
            t->node = -1;
            t->est = cost ? lb_costmap_sum(cost, t->rect) : (double)t->rect.w * t->rect.h;
        }
    return 0;
}

int lb_grid_plan(int width, int height, int nx, int ny, const lb_costmap *cost, lb_plan *p)
{
    return grid(width, height, nx, ny, 0, 0, cost, p);
}

int lb_tiles_for_input(const lb_input *in, double default_granularity, lb_plan *p, int *nx,
                       int *ny)
{
    if (in->tile_w > 0 || in->tile_h > 0) {
        if (in->tile_w < 1 || in->tile_h < 1) return MURAL_EINVAL;
        *nx = (in->width + in->tile_w - 1) / in->tile_w;
        *ny = (in->height + in->tile_h - 1) / in->tile_h;
        if ((long)*nx * *ny > LB_MAX_TASKS) return MURAL_ERANGE;
        return grid(in->width, in->height, *nx, *ny, in->tile_w, in->tile_h, in->cost, p);
    }
    double g = in->granularity > 0 ? in->granularity : default_granularity;
    double count = g * in->nodes;
    if (!(count <= LB_MAX_TASKS)) return MURAL_ERANGE;
    lb_grid_for_count(in->width, in->height, (int)ceil(count), nx, ny);
    return grid(in->width, in->height, *nx, *ny, 0, 0, in->cost, p);
}

void lb_plan_loads(const lb_plan *p, int nodes, double *loads)
{
    for (int n = 0; n < nodes; n++) loads[n] = 0;
    for (int i = 0; i < p->ntasks; i++)
        if (p->tasks[i].node >= 0 && p->tasks[i].node < nodes) loads[p->tasks[i].node] += p->tasks[i].est;
}

void lb_simulate(const lb_plan *p, const double *cost, int nodes, double *finish)
{
    for (int n = 0; n < nodes; n++) finish[n] = 0;
    for (int i = 0; i < p->ntasks; i++) {
        int n = p->tasks[i].node;
        if (n < 0 || n >= nodes) {
            n = 0;
            for (int k = 1; k < nodes; k++)
                if (finish[k] < finish[n]) n = k;
        }
        finish[n] += cost[i];
    }
}

double lb_ratio(const double *finish, int nodes)
{
    double lo = INFINITY, hi = 0;
    for (int n = 0; n < nodes; n++) {
        if (finish[n] < lo) lo = finish[n];
        if (finish[n] > hi) hi = finish[n];
    }
    return hi > 0 ? lo / hi : 1.0;
}
