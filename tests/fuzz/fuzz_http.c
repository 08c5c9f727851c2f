/* Fuzz target: the view page's HTTP request parser (net/http.h) on arbitrary bytes, and the
 * query decoder on the query it finds.  A complete request must have GET or POST, a path
 * starting with '/', and a body inside the input of exactly Content-Length bytes. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "net/http.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    http_req r;
    mural_error e = { 0, "" };
    const char *b = (const char *)data;
    int rc = http_parse(b, size, &r, &e);
    if (rc == 1 && size >= HTTP_MAX) abort();           /* never waits past the bound */
    if (rc != 0) return 0;
    if (strcmp(r.method, "GET") && strcmp(r.method, "POST")) abort();
    if (r.path[0] != '/' || strlen(r.path) >= sizeof r.path) abort();
    if (r.body_len != r.content_length || r.body < b || r.body + r.body_len > b + size) abort();
    char v[64];
    if (http_query_get(r.query, "t", v, sizeof v) == 0 && strlen(v) >= sizeof v) abort();
    return 0;
}
