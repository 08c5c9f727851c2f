/* Internal to render/partition/: the tree allocation shared by the volume and mesh
 * builders. */
#ifndef MURAL_RENDER_PARTITION_PARTITION_INT_H
#define MURAL_RENDER_PARTITION_PARTITION_INT_H

#include "render/partition/partition.h"

/* Allocates nodes (2*parts-1) and leaf_node (parts) of a zeroed tree; nnodes = 0,
 * nleaves = parts.  Errors: MURAL_ENOMEM (t left zeroed). */
int  part_tree_alloc(part_tree *t, int parts);
/* Takes the next node index (nnodes++), initialised as a leaf-less inner node. */
int  part_tree_new_node(part_tree *t);

#endif
