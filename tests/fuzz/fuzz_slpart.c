/* Fuzz target: the sort-last partition on the wire (render/run/sl_part.c, M_SLPART), the
 * first message a render node trusts from the master.  Byte 0 picks the part count (1..16)
 * and the kind (even: a volume kd tree over a 64 x 48 x 40 grid; odd: a mesh grid and
 * tree); the rest is the message body.  Whatever unpacks must be a tree part_order can
 * walk from any eye without reading out of bounds, with every leaf listed once, and boxes
 * (and needs) inside the grid. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "render/run/common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    int parts = 1 + (data[0] >> 1) % 16, mesh_kind = data[0] & 1;
    const int dim[3] = { 64, 48, 40 };
    wire_reader r;
    wire_reader_init(&r, data + 1, size - 1);
    part_tree t;
    ms_grid g;
    memset(&t, 0, sizeof t);
    mural_error e = { 0, "" };
    int rc = mesh_kind ? run_sl_unpack_mesh_part(&r, parts, &g, &t, &e)
                       : run_sl_unpack_tree(&r, parts, dim, &t, &e);
    if (rc) {
        if (t.nodes || t.box || t.need) abort();      /* nothing left allocated */
        return 0;
    }
    if (t.nleaves != parts) abort();
    const double eyes[4][3] = { { -1e9, 5, 5 }, { 31.5, 23.5, 19.5 }, { 1e9, -1e9, 7 },
                                { NAN, 0, 0 } };
    for (int k = 0; k < 4; k++) {
        int order[PART_MAX_PARTS], seen[16] = { 0 };
        part_order(&t, eyes[k], order);
        for (int l = 0; l < parts; l++) {
            if (order[l] < 0 || order[l] >= parts || seen[order[l]]++) abort();
        }
    }
    if (!mesh_kind)
        for (int l = 0; l < parts; l++)
            for (int a = 0; a < 3; a++)
                if (t.box[l][a] < 0 || t.box[l][3 + a] > dim[a] || t.box[l][a] >= t.box[l][3 + a])
                    abort();
    part_tree_fini(&t);
    return 0;
}
