/* libFuzzer target for the OBJ reader: parses the input from memory; every success must give a
 * mesh whose indices are all < nverts and whose positions are finite. */
#include "core/mesh.h"
#include "core/obj.h"

#include <stdint.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mesh m;
    mural_error e = { 0 };
    if (obj_parse(data, size, "fuzz.obj", &m, &e) == 0) {
        if (mesh_validate(&m) != 0) abort();
        mesh_fini(&m);
    }
    return 0;
}
