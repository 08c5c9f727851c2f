/* A small HTTP/1.x request parser for the session's view page (doc/session.md): one request
 * per connection, bounded in size, no I/O here.  Only what the page needs: the method (GET,
 * POST), the path, the query string, Content-Length and the body.  Anything else in the
 * header is skipped; chunked bodies, header lines over HTTP_LINE_MAX and requests over
 * HTTP_MAX bytes are refused.  Fuzzed (tests/fuzz/fuzz_http.c). */
#ifndef MURAL_NET_HTTP_H
#define MURAL_NET_HTTP_H

#include <stddef.h>

#include "core/err.h"

#define HTTP_MAX      65536
#define HTTP_LINE_MAX 4096

typedef struct http_req {
    char        method[8];        /* "GET" or "POST" */
    char        path[256];        /* before '?', not decoded */
    char        query[1024];      /* after '?', not decoded ("" if none) */
    size_t      content_length;
    const char *body;             /* into the buffer given to http_parse */
    size_t      body_len;
} http_req;

/* Parses the request at buf (len bytes so far).  Returns 0 when it is complete (*r filled),
 * 1 when more bytes are needed, MURAL_EFORMAT (malformed: e says what was expected),
 * MURAL_ERANGE (over the bounds) or MURAL_EUNSUP (another method, chunked). */
int http_parse(const char *buf, size_t len, http_req *r, mural_error *e);

/* The value of key in a query string (form-decoded: '+' and %XX) into out (cap bytes).
 * 0, or MURAL_ENOENT (no such key), MURAL_EFORMAT (bad escape), MURAL_ERANGE (too long). */
int http_query_get(const char *query, const char *key, char *out, size_t cap);

#endif
