/* mural-imgdiff: compares two images (RMSE, PSNR, max abs difference, differing pixels) and
 * exits by a threshold, for scripts and tests.  The numbers come from tools/lib/imgdiff.c. */
#include "tools/lib/imgdiff.h"
#include "tools/lib/imgfile.h"
#include "tools/lib/exitcodes.h"
#include "tools/lib/opts.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *f)
{
    fprintf(f,
            "usage: mural-imgdiff A B [--max-diff N] [--heatmap OUT.png] [--offset X,Y]\n"
            "Compares images A and B (.png or .ppm, same size) over R, G, B and A and prints\n"
            "RMSE, PSNR (dB), the largest absolute channel difference and the number of\n"
            "differing pixels.\n"
            "  --max-diff N     largest channel difference still accepted (0..255, default 0)\n"
            "  --heatmap FILE   write a heat map of the differences\n"
            "  --offset X,Y     compare B with the B-sized rectangle of A at X,Y (a tile\n"
            "                   against the full frame)\n"
            "  --version        print the version\n"
            "Exit status: 0 if max difference <= N, 1 if over, 2 on error (an image missing,\n"
            "unreadable or of another size).\n"
            EXIT_CODES_HELP);
}

int main(int argc, char **argv)
{
    const char *pa = NULL, *pb = NULL, *heat = NULL;
    long maxd = 0;
    int have_off = 0, ox = 0, oy = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { usage(stdout); return 0; }
        if (!strcmp(a, "--version")) { opt_version("mural-imgdiff"); return 0; }
        if (!strcmp(a, "--max-diff") || !strcmp(a, "--heatmap") || !strcmp(a, "--offset")) {
            if (i + 1 >= argc) { fprintf(stderr, "mural-imgdiff: %s needs a value (see --help)\n", a); return 2; }
            const char *v = argv[++i];
            if (!strcmp(a, "--heatmap")) { heat = v; continue; }
            if (!strcmp(a, "--offset")) {
                char extra;
                if (sscanf(v, "%d,%d%c", &ox, &oy, &extra) != 2 || ox < 0 || oy < 0) {
                    fprintf(stderr, "mural-imgdiff: bad --offset '%s' (expected X,Y)\n", v);
                    return 2;
                }
                have_off = 1;
                continue;
            }
            char *end;
            errno = 0;
            maxd = strtol(v, &end, 10);
            if (errno || end == v || *end || maxd < 0 || maxd > 255) {
                fprintf(stderr, "mural-imgdiff: bad --max-diff '%s' (expected 0..255)\n", v);
                return 2;
            }
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "mural-imgdiff: unknown option %s (see --help)\n", a);
            return 2;
        } else if (!pa) pa = a;
        else if (!pb) pb = a;
        else { fprintf(stderr, "mural-imgdiff: more than two images given ('%s')\n", a); return 2; }
    }
    if (!pa || !pb) { usage(stderr); return 2; }
    image a = { 0 }, b = { 0 }, h = { 0 };
    mural_error e = { 0 };
    imgdiff_stats st;
    int rc = imgfile_read(pa, &a, &e);
    if (!rc) rc = imgfile_read(pb, &b, &e);
    if (!rc && have_off) {
        img_rect r = { ox, oy, b.width, b.height };
        image c;
        if (ox > a.width - b.width || oy > a.height - b.height)
            rc = err_set(&e, MURAL_EINVAL, "--offset %d,%d: a %dx%d B does not fit in the %dx%d A",
                         ox, oy, b.width, b.height, a.width, a.height);
        else if ((rc = image_crop(&a, r, &c)) == 0) {
            image_fini(&a);
            a = c;
            a.x = a.y = 0;
        }
    }
    if (!rc) rc = imgdiff_compare(&a, &b, (int)maxd, &st, &e);
    if (!rc && heat) {
        rc = imgdiff_heatmap(&a, &b, &h, &e);
        if (!rc) rc = imgfile_write(heat, &h, &e);
    }
    int status = 2;
    if (rc) {
        fprintf(stderr, "mural-imgdiff: %s\n", err_text(&e, rc));
    } else {
        char psnr[32];
        if (isinf(st.psnr)) snprintf(psnr, sizeof psnr, "inf");
        else snprintf(psnr, sizeof psnr, "%.3f", st.psnr);
        printf("rmse %.6f psnr %s max_abs %d differing_pixels %ld of %ld\n", st.rmse, psnr,
               st.max_abs, st.ndiff, st.npixels);
        status = st.max_abs <= maxd ? 0 : 1;
    }
    image_fini(&a);
    image_fini(&b);
    image_fini(&h);
    return status;
}
