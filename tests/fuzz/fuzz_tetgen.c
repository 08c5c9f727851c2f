/* libFuzzer target for the TetGen .node/.ele reader (core/tetmesh.h): the input is the .node
 * text, a NUL byte, then the .ele text (no NUL: all .node, an empty .ele); the first byte
 * picks the attribute (0-3).  Every success must pass tetmesh_validate. */
#include "core/tetmesh.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    int attr = data[0] & 3;
    data++;
    size--;
    const uint8_t *z = memchr(data, 0, size);
    size_t nlen = z ? (size_t)(z - data) : size;
    const uint8_t *ele = z ? z + 1 : data + size;
    size_t elen = z ? size - nlen - 1 : 0;
    tetmesh m;
    mural_error e = { 0 };
    if (tetmesh_parse_tetgen(data, nlen, ele, elen, "fuzz.node", attr, &m, &e) == 0) {
        if (tetmesh_validate(&m) != 0) abort();
        tetmesh_fini(&m);
    } else if (m.pos || m.cell || m.val) {
        abort();
    }
    return 0;
}
