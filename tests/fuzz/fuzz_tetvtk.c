/* libFuzzer target for the VTK legacy unstructured-grid reader (core/tetmesh.h): every
 * success must give a mesh that passes tetmesh_validate. */
#include "core/tetmesh.h"

#include <stdint.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    tetmesh m;
    mural_error e = { 0 };
    if (tetmesh_parse_vtk(data, size, "fuzz.vtk", NULL, &m, &e) == 0) {
        if (tetmesh_validate(&m) != 0) abort();
        tetmesh_fini(&m);
    } else if (m.pos || m.cell || m.val) {
        abort();   /* a failed parse holds nothing */
    }
    return 0;
}
