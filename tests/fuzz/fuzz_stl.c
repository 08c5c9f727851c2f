/* libFuzzer target for the STL reader: parses the input from memory (binary or ASCII by its
 * size and first word); every success must give a mesh whose indices are all < nverts,
 * whose positions are finite, with no two vertices at bit-identical positions, and the
 * counting visitor must agree on the triangle count. */
#include "core/mesh.h"
#include "core/stl.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mesh m;
    mural_error e = { 0 };
    int rc = stl_parse(data, size, "fuzz.stl", &m, &e);
    if (rc > 0 || rc < -MURAL_ECODES) abort();
    if (rc == 0) {
        if (mesh_validate(&m) != 0 || m.nverts > 3 * m.ntris) abort();
        for (size_t i = 1; i < m.nverts && i < 64; i++)   /* merged: the first few distinct */
            for (size_t k = 0; k < i; k++)
                if (!memcmp(m.pos + 3 * i, m.pos + 3 * k, 12)) abort();
        size_t n = 0;
        if (stl_visit(data, size, "fuzz.stl", NULL, NULL, &n, &e) != 0 || n != m.ntris) abort();
        mesh_fini(&m);
    } else if (m.pos || m.tri) {
        abort();
    }
    return 0;
}
