/* The per-cell cost map of adaptive sort-first balancing.
 *
 * Estimate (after Mueller's MAHD): a primitive costs about the same to transform and set up
 * wherever it lands, so its cost is shared by the cells its screen bounding box overlaps,
 * each getting 1/n of it (small primitives concentrate cost, large ones spread it); an
 * optional per-pixel term models fill.  Sums over rectangles come from a summed-area table
 * (sat[(j)*(cw+1) + i] = cost of cells [0,i) x [0,j)) in O(1) for cell-aligned rectangles;
 * other rectangles take fractional border cells, each cell's cost spread evenly over its
 * pixels. */
#include "render/balance/balance.h"

#include "core/mem.h"

#include <string.h>

int lb_costmap_init(lb_costmap *m, int width, int height, int cell)
{
    memset(m, 0, sizeof *m);
    if (image_check_size(width, height) || cell < 1) return MURAL_EINVAL;
    m->width = width;
    m->height = height;
    m->cell = cell;
    m->cw = (width + cell - 1) / cell;
    m->ch = (height + cell - 1) / cell;
    m->cost = mem_calloc((size_t)m->cw * (size_t)m->ch, sizeof *m->cost);
    m->sat = mem_calloc((size_t)(m->cw + 1) * (size_t)(m->ch + 1), sizeof *m->sat);
    if (!m->cost || !m->sat) {
        lb_costmap_fini(m);
        return MURAL_ENOMEM;
    }
    m->finished = 1;
    return 0;
}

void lb_costmap_fini(lb_costmap *m)
{
    if (!m) return;
    mem_free(m->cost);
    mem_free(m->sat);
    memset(m, 0, sizeof *m);
}

void lb_costmap_clear(lb_costmap *m)
{
    memset(m->cost, 0, (size_t)m->cw * (size_t)m->ch * sizeof *m->cost);
    memset(m->sat, 0, (size_t)(m->cw + 1) * (size_t)(m->ch + 1) * sizeof *m->sat);
    m->finished = 1;
}

void lb_costmap_add(lb_costmap *m, img_rect r, double prim_cost, double pixel_cost)
{
    img_rect screen = { 0, 0, m->width, m->height };
    r = rect_intersect(r, screen);
    if (rect_empty(r)) return;
    int c = m->cell;
    int cx0 = r.x / c, cx1 = (r.x + r.w - 1) / c, cy0 = r.y / c, cy1 = (r.y + r.h - 1) / c;
    double share = prim_cost / ((double)(cx1 - cx0 + 1) * (double)(cy1 - cy0 + 1));
    for (int j = cy0; j <= cy1; j++) {
        int py0 = j * c > r.y ? j * c : r.y;
        int py1 = (j + 1) * c < r.y + r.h ? (j + 1) * c : r.y + r.h;
        for (int i = cx0; i <= cx1; i++) {
            int px0 = i * c > r.x ? i * c : r.x;
            int px1 = (i + 1) * c < r.x + r.w ? (i + 1) * c : r.x + r.w;
            m->cost[(size_t)j * (size_t)m->cw + (size_t)i] +=
                share + pixel_cost * (double)(px1 - px0) * (double)(py1 - py0);
        }
    }
    m->finished = 0;
}

void lb_costmap_finish(lb_costmap *m)
{
    size_t W1 = (size_t)m->cw + 1;
    for (int j = 0; j < m->ch; j++) {
        double row = 0;
        for (int i = 0; i < m->cw; i++) {
            row += m->cost[(size_t)j * (size_t)m->cw + (size_t)i];
            m->sat[(size_t)(j + 1) * W1 + (size_t)(i + 1)] = m->sat[(size_t)j * W1 + (size_t)(i + 1)] + row;
        }
    }
    m->finished = 1;
}

/* Cost of cells [i0,i1) x [j0,j1). */
static double cells(const lb_costmap *m, int i0, int j0, int i1, int j1)
{
    if (i1 <= i0 || j1 <= j0) return 0;
    size_t W1 = (size_t)m->cw + 1;
    return m->sat[(size_t)j1 * W1 + (size_t)i1] - m->sat[(size_t)j0 * W1 + (size_t)i1] -
           m->sat[(size_t)j1 * W1 + (size_t)i0] + m->sat[(size_t)j0 * W1 + (size_t)i0];
}

/* Pixels of cell index k (on an axis of `len` pixels) inside [a, b). */
static int overlap(int k, int c, int len, int a, int b)
{
    int p0 = k * c, p1 = (k + 1) * c < len ? (k + 1) * c : len;
    if (a > p0) p0 = a;
    if (b < p1) p1 = b;
    return p1 > p0 ? p1 - p0 : 0;
}

static int cell_px(int k, int c, int len) { return (k + 1) * c < len ? c : len - k * c; }

double lb_costmap_sum(const lb_costmap *m, img_rect r)
{
    img_rect screen = { 0, 0, m->width, m->height };
    r = rect_intersect(r, screen);
    if (rect_empty(r)) return 0;
    int c = m->cell;
    int cx0 = r.x / c, cx1 = (r.x + r.w - 1) / c, cy0 = r.y / c, cy1 = (r.y + r.h - 1) / c;
    int x1 = r.x + r.w, y1 = r.y + r.h;
    if (r.x % c == 0 && r.y % c == 0 && (x1 % c == 0 || x1 == m->width) &&
        (y1 % c == 0 || y1 == m->height))
        return cells(m, cx0, cy0, cx1 + 1, cy1 + 1);     /* cell-aligned: O(1) */
    /* each row of cells: fractional end cells plus the whole ones between */
    double s = 0;
    for (int j = cy0; j <= cy1; j++) {
        double fy = (double)overlap(j, c, m->height, r.y, r.y + r.h) / cell_px(j, c, m->height);
        if (fy == 0) continue;
        double row = 0;
        double fx0 = (double)overlap(cx0, c, m->width, r.x, r.x + r.w) / cell_px(cx0, c, m->width);
        row += fx0 * cells(m, cx0, j, cx0 + 1, j + 1);
        if (cx1 > cx0) {
            double fx1 = (double)overlap(cx1, c, m->width, r.x, r.x + r.w) / cell_px(cx1, c, m->width);
            row += fx1 * cells(m, cx1, j, cx1 + 1, j + 1) + cells(m, cx0 + 1, j, cx1, j + 1);
        }
        s += fy * row;
    }
    return s;
}
