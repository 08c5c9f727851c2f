/* kd tree plumbing shared by the volume and mesh partitions: allocation, the
 * front-to-back visibility order, ghost boxes and world-to-index conversion. */
#include "render/partition/partition_int.h"

#include "core/mem.h"

#include <string.h>

int part_tree_alloc(part_tree *t, int parts)
{
    memset(t, 0, sizeof *t);
    t->nodes = mem_calloc((size_t)(2 * parts - 1), sizeof *t->nodes);
    t->leaf_node = mem_calloc((size_t)parts, sizeof *t->leaf_node);
    if (!t->nodes || !t->leaf_node) {
        part_tree_fini(t);
        return MURAL_ENOMEM;
    }
    t->nleaves = parts;
    return 0;
}

int part_tree_new_node(part_tree *t)
{
    int i = t->nnodes++;
    part_node *n = &t->nodes[i];
    n->axis = -1;
    n->cut = 0;
    n->child[0] = n->child[1] = -1;
    n->leaf = -1;
    n->parts = 0;
    n->weight = 0;
    return i;
}

void part_tree_fini(part_tree *t)
{
    if (!t) return;
    mem_free(t->nodes);
    mem_free(t->leaf_node);
    mem_free(t->box);
    mem_free(t->need);
    mem_free(t->bounds);
    memset(t, 0, sizeof *t);
}

void part_order(const part_tree *t, const double eye[3], int *order)
{
    /* Explicit stack: push the far child first so the near child is visited first.  The
     * stack never holds more than depth + 1 <= nleaves entries. */
    int stack[PART_MAX_PARTS + 1];
    int top = 0, out = 0;
    if (!t->nnodes) return;
    stack[top++] = 0;
    while (top > 0) {
        const part_node *n = &t->nodes[stack[--top]];
        if (n->axis < 0) {
            order[out++] = n->leaf;
            continue;
        }
        int near = eye[n->axis] > n->cut ? 1 : 0;   /* on the plane: low side first */
        stack[top++] = n->child[1 - near];
        stack[top++] = n->child[near];
    }
}

void part_world_to_index(const double origin[3], const double spacing[3], vec3 world,
                         double out[3])
{
    for (int a = 0; a < 3; a++) out[a] = ((double)v3_get(world, a) - origin[a]) / spacing[a];
}

void part_ghost_box(const int box[6], const int dim[3], int out[6])
{
    int tmp[6];
    for (int a = 0; a < 3; a++) {
        tmp[a] = box[a] > 0 ? box[a] - 1 : 0;
        tmp[3 + a] = box[3 + a] < dim[a] ? box[3 + a] + 1 : dim[a];
    }
    memcpy(out, tmp, sizeof tmp);
}
