/* The view page of `mural session --view` (tools/lib/session_view.c): one HTML document with
 * its script and style inline, no external assets. */
#ifndef MURAL_TOOLS_LIB_SESSION_PAGE_H
#define MURAL_TOOLS_LIB_SESSION_PAGE_H

/* Pieces of the page (each under C99's 4095-character literal limit), then NULL. */
extern const char *const session_page_html[];

#endif
