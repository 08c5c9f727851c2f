/* Fuzz target: the hostfile parser on arbitrary bytes.  Accepted files must hold 1..255 hosts
 * with non-empty names, ports 1..65535 and slots 1..HOSTFILE_MAX_SLOTS. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "net/hostfile.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    hostfile hf = { 0 };
    mural_error e = { 0 };
    if (hostfile_parse((const char *)data, size, "fuzz", &hf, &e) != 0) return 0;
    if (hf.n < 1 || hf.n > HOSTFILE_MAX_HOSTS) abort();
    for (int i = 0; i < hf.n; i++) {
        const hostfile_entry *h = &hf.hosts[i];
        if (!h->name[0] || strlen(h->name) >= sizeof h->name) abort();
        if (h->port < 1 || h->port > 65535 || h->slots < 1 || h->slots > HOSTFILE_MAX_SLOTS) abort();
    }
    hostfile_free(&hf);
    return 0;
}
