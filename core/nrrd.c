/* NRRD header parsing (nrrd_parse_header, nrrd_read_header).
 *
 * The header is line oriented: a magic line "NRRD000N", then "field: value" lines,
 * "key:=value" lines and "#" comments, ended by an empty line (attached data follows it) or
 * by the end of a detached .nhdr file.  Each line is copied into a bounded local buffer
 * before it is tokenised, so nothing here reads past the caller's buffer or allocates.
 * Loading the samples is in core/nrrd_load.c. */
#include "core/nrrd.h"
#include "core/err.h"
#include "core/mem.h"
#include "core/volume.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define LINE_MAX_LEN 4096

/* Parse state shared by the field handlers. */
typedef struct hdr {
    const char *name;
    int         line;
    nrrd_info  *out;
    mural_error *e;
    int         ndim;          /* 0 until "dimension" is seen */
    unsigned    seen;          /* bit per field, to catch duplicates */
    int         have_endian;
    int         sizes_line;    /* where "sizes" was, for the grid-size message */
} hdr;

enum { F_TYPE = 1, F_DIM = 2, F_SIZES = 4, F_SPACINGS = 8, F_DIRS = 16, F_ORIGIN = 32,
       F_ENDIAN = 64, F_ENC = 128, F_DATAFILE = 256, F_BYTESKIP = 512, F_LINESKIP = 1024 };

static int bad(hdr *h, int code, const char *expected, const char *got)
{
    return err_set(h->e, code, "%s:%d: expected %s, got '%.80s'", h->name, h->line, expected,
                   got);
}

static const char *skip_ws(const char *p)
{
    while (*p == ' ' || *p == '\t') p++;
    return p;
}

/* Reads one integer token from *p; advances *p.  0 or -1 if there is no integer there. */
static int read_ll(const char **p, long long *v)
{
    const char *s = skip_ws(*p);
    char *end;
    errno = 0;
    long long x = strtoll(s, &end, 10);
    if (end == s || errno == ERANGE || (*end && *end != ' ' && *end != '\t')) return -1;
    *v = x;
    *p = end;
    return 0;
}

/* Reads one floating-point token (NaN allowed: NRRD uses it for "unknown"). */
static int read_d(const char **p, double *v, const char *stops)
{
    const char *s = skip_ws(*p);
    char *end;
    double x = strtod(s, &end);
    if (end == s) return -1;
    if (*end && *end != ' ' && *end != '\t' && !strchr(stops, *end)) return -1;
    if (isinf(x)) return -1;
    *v = x;
    *p = end;
    return 0;
}

static int at_end(const char *p) { return *skip_ws(p) == '\0'; }

/* Reads "(a,b,c)" with 1..3 components into v; *n gets the count.  "none" gives *n = 0. */
static int read_vec(const char **p, double v[3], int *n)
{
    const char *s = skip_ws(*p);
    if (strncmp(s, "none", 4) == 0) { *p = s + 4; *n = 0; return 0; }
    if (*s != '(') return -1;
    s++;
    int k = 0;
    for (;;) {
        if (k == 3) return -1;
        if (read_d(&s, &v[k], ",)") != 0 || isnan(v[k])) return -1;
        k++;
        s = skip_ws(s);
        if (*s == ',') { s++; continue; }
        if (*s == ')') { s++; break; }
        return -1;
    }
    *p = s;
    *n = k;
    return 0;
}

static int once(hdr *h, unsigned bit, const char *field)
{
    if (h->seen & bit) return bad(h, MURAL_EFORMAT, "each field once", field);
    h->seen |= bit;
    return 0;
}

static int need_dim(hdr *h, const char *field)
{
    if (!h->ndim) return bad(h, MURAL_EFORMAT, "'dimension' before per-axis fields", field);
    return 0;
}

static int field_type(hdr *h, const char *v)
{
    /* the spellings of the NRRD specification */
    static const struct { const char *name; sample_type t; } types[] = {
        { "uint8", SMP_U8 }, { "uchar", SMP_U8 }, { "unsigned char", SMP_U8 },
        { "uint8_t", SMP_U8 }, { "int8", SMP_I8 }, { "signed char", SMP_I8 },
        { "int8_t", SMP_I8 }, { "uint16", SMP_U16 }, { "ushort", SMP_U16 },
        { "unsigned short", SMP_U16 }, { "unsigned short int", SMP_U16 },
        { "uint16_t", SMP_U16 }, { "int16", SMP_I16 }, { "short", SMP_I16 },
        { "short int", SMP_I16 }, { "signed short", SMP_I16 }, { "signed short int", SMP_I16 },
        { "int16_t", SMP_I16 }, { "uint32", SMP_U32 }, { "uint", SMP_U32 },
        { "unsigned int", SMP_U32 }, { "uint32_t", SMP_U32 }, { "int32", SMP_I32 },
        { "int", SMP_I32 }, { "signed int", SMP_I32 }, { "int32_t", SMP_I32 },
        { "float", SMP_F32 }, { "double", SMP_F64 },
    };
    static const char *const other[] = {
        "int64", "longlong", "long long", "long long int", "signed long long",
        "signed long long int", "int64_t", "uint64", "ulonglong", "unsigned long long",
        "unsigned long long int", "uint64_t", "block", NULL };
    for (size_t k = 0; k < sizeof types / sizeof types[0]; k++)
        if (!strcmp(v, types[k].name)) {
            h->out->stored = types[k].t;
            h->out->type = sample_vol_type(types[k].t);
            return 0;
        }
    for (int i = 0; other[i]; i++)
        if (!strcmp(v, other[i]))
            return bad(h, MURAL_EUNSUP, "type int8, uint8, int16, uint16, int32, uint32, float "
                       "or double (64-bit integers and block unsupported)", v);
    return bad(h, MURAL_EFORMAT, "a NRRD type (uint8, int16, float, double, ...)", v);
}

static int field_dimension(hdr *h, const char *v)
{
    long long d;
    const char *p = v;
    if (read_ll(&p, &d) != 0 || !at_end(p) || d < 1 || d > 16)
        return bad(h, MURAL_EFORMAT, "dimension 1..16", v);
    if (d != 3) return bad(h, MURAL_EUNSUP, "dimension 3 (only 3-D volumes are read)", v);
    h->ndim = 3;
    return 0;
}

static int field_sizes(hdr *h, const char *v)
{
    const char *p = v;
    for (int a = 0; a < 3; a++) {
        long long s;
        if (read_ll(&p, &s) != 0 || s < 1) return bad(h, MURAL_EFORMAT, "3 sizes >= 1", v);
        if (s > VOLUME_MAX_DIM)
            return err_set(h->e, MURAL_ERANGE, "%s:%d: expected sizes <= %d, got %lld", h->name,
                           h->line, VOLUME_MAX_DIM, s);
        h->out->dim[a] = (int)s;
    }
    h->sizes_line = h->line;
    if (!at_end(p)) return bad(h, MURAL_EFORMAT, "exactly 3 sizes", v);
    return 0;
}

static int field_spacings(hdr *h, const char *v)
{
    const char *p = v;
    for (int a = 0; a < 3; a++) {
        double s;
        if (read_d(&p, &s, "") != 0 || s == 0.0)
            return bad(h, MURAL_EFORMAT, "3 non-zero finite spacings", v);
        h->out->spacing[a] = isnan(s) ? 1.0 : fabs(s);
    }
    if (!at_end(p)) return bad(h, MURAL_EFORMAT, "exactly 3 spacings", v);
    return 0;
}

static int field_directions(hdr *h, const char *v)
{
    const char *p = v;
    for (int a = 0; a < 3; a++) {
        double d[3];
        int n;
        if (read_vec(&p, d, &n) != 0)
            return bad(h, MURAL_EFORMAT, "3 vectors like (1,0,0) or 'none'", v);
        if (n == 0) { h->out->spacing[a] = 1.0; continue; }
        double len = 0;
        for (int k = 0; k < n; k++) len += d[k] * d[k];
        len = sqrt(len);
        if (!(len > 0) || !isfinite(len))
            return bad(h, MURAL_EFORMAT, "non-zero finite direction vectors", v);
        h->out->spacing[a] = len;
    }
    if (!at_end(p)) return bad(h, MURAL_EFORMAT, "exactly 3 direction vectors", v);
    return 0;
}

static int field_origin(hdr *h, const char *v)
{
    const char *p = v;
    double o[3] = { 0, 0, 0 };
    int n;
    if (read_vec(&p, o, &n) != 0 || n < 2 || !at_end(p))
        return bad(h, MURAL_EFORMAT, "an origin vector like (0,0,0)", v);
    for (int a = 0; a < 3; a++) h->out->origin[a] = a < n ? o[a] : 0.0;
    return 0;
}

static int field_endian(hdr *h, const char *v)
{
    if (!strcmp(v, "little")) h->out->big_endian = 0;
    else if (!strcmp(v, "big")) h->out->big_endian = 1;
    else return bad(h, MURAL_EFORMAT, "endian little or big", v);
    h->have_endian = 1;
    return 0;
}

static int field_encoding(hdr *h, const char *v)
{
    if (!strcmp(v, "raw")) { h->out->gzip = 0; return 0; }
    if (!strcmp(v, "gzip") || !strcmp(v, "gz")) { h->out->gzip = 1; return 0; }
    if (!strcmp(v, "ascii") || !strcmp(v, "text") || !strcmp(v, "txt") || !strcmp(v, "hex") ||
        !strcmp(v, "bzip2") || !strcmp(v, "bz2") || !strcmp(v, "zrl"))
        return bad(h, MURAL_EUNSUP, "encoding raw or gzip (others unsupported)", v);
    return bad(h, MURAL_EFORMAT, "a NRRD encoding (raw, gzip, ...)", v);
}

static int field_datafile(hdr *h, const char *v)
{
    if (!*v) return bad(h, MURAL_EFORMAT, "a data file name", v);
    if (!strncmp(v, "LIST", 4) || strchr(v, '%'))
        return bad(h, MURAL_EUNSUP, "a single data file (lists and patterns unsupported)", v);
    size_t n = strlen(v);
    if (n >= NRRD_PATH_MAX)
        return err_set(h->e, MURAL_ERANGE, "%s:%d: expected a data file name under %d bytes, "
                       "got %zu bytes", h->name, h->line, NRRD_PATH_MAX, n);
    memcpy(h->out->data_file, v, n + 1);
    return 0;
}

static int field_skip(hdr *h, const char *v, long long *dst, long long min)
{
    const char *p = v;
    long long s;
    if (read_ll(&p, &s) != 0 || !at_end(p) || s < min || s > (1LL << 50))
        return bad(h, MURAL_EFORMAT, min < 0 ? "byte skip -1 or >= 0" : "line skip >= 0", v);
    *dst = s;
    return 0;
}

/* Fields we accept and ignore: they describe the data but do not change how it is read. */
static const char *const ignored[] = {
    "kinds", "centers", "centerings", "labels", "units", "content", "min", "max", "old min",
    "oldmin", "old max", "oldmax", "space", "space dimension", "space units",
    "measurement frame", "thicknesses", "axis mins", "axismins", "axis maxs", "axismaxs",
    "sample units", "sampleunits", "block size", "blocksize", "number", NULL };

static int field(hdr *h, const char *f, const char *v)
{
    int r;
    if (!strcmp(f, "type"))
        return (r = once(h, F_TYPE, f)) ? r : field_type(h, v);
    if (!strcmp(f, "dimension"))
        return (r = once(h, F_DIM, f)) ? r : field_dimension(h, v);
    if (!strcmp(f, "sizes"))
        return (r = once(h, F_SIZES, f)) || (r = need_dim(h, f)) ? r : field_sizes(h, v);
    if (!strcmp(f, "spacings")) {
        if (h->seen & F_DIRS) return bad(h, MURAL_EFORMAT, "spacings or space directions", f);
        return (r = once(h, F_SPACINGS, f)) || (r = need_dim(h, f)) ? r : field_spacings(h, v);
    }
    if (!strcmp(f, "space directions")) {
        if (h->seen & F_SPACINGS)
            return bad(h, MURAL_EFORMAT, "spacings or space directions", f);
        return (r = once(h, F_DIRS, f)) || (r = need_dim(h, f)) ? r : field_directions(h, v);
    }
    if (!strcmp(f, "space origin"))
        return (r = once(h, F_ORIGIN, f)) ? r : field_origin(h, v);
    if (!strcmp(f, "endian"))
        return (r = once(h, F_ENDIAN, f)) ? r : field_endian(h, v);
    if (!strcmp(f, "encoding"))
        return (r = once(h, F_ENC, f)) ? r : field_encoding(h, v);
    if (!strcmp(f, "data file") || !strcmp(f, "datafile"))
        return (r = once(h, F_DATAFILE, f)) ? r : field_datafile(h, v);
    if (!strcmp(f, "byte skip") || !strcmp(f, "byteskip"))
        return (r = once(h, F_BYTESKIP, f)) ? r : field_skip(h, v, &h->out->byte_skip, -1);
    if (!strcmp(f, "line skip") || !strcmp(f, "lineskip"))
        return (r = once(h, F_LINESKIP, f)) ? r : field_skip(h, v, &h->out->line_skip, 0);
    for (int i = 0; ignored[i]; i++)
        if (!strcmp(f, ignored[i])) return 0;
    return bad(h, MURAL_EFORMAT, "a known NRRD field", f);
}

static int check_magic(hdr *h, const char *l)
{
    if (strncmp(l, "NRRD000", 7) != 0 || l[7] < '1' || l[7] > '5' || !at_end(l + 8))
        return bad(h, MURAL_EFORMAT, "magic NRRD0001..NRRD0005", l);
    h->out->version = l[7] - '0';
    return 0;
}

static int finish(hdr *h)
{
    static const struct { unsigned bit; const char *name; } req[] = {
        { F_TYPE, "type" }, { F_DIM, "dimension" }, { F_SIZES, "sizes" },
        { F_ENC, "encoding" } };
    for (size_t i = 0; i < sizeof req / sizeof req[0]; i++)
        if (!(h->seen & req[i].bit))
            return err_set(h->e, MURAL_EFORMAT, "%s:%d: expected a '%s' field, got end of "
                           "header", h->name, h->line, req[i].name);
    nrrd_info *o = h->out;
    size_t es = sample_size(o->stored);
    if (es > 1 && !h->have_endian)
        return err_set(h->e, MURAL_EFORMAT, "%s:%d: expected an 'endian' field for %zu-byte "
                       "samples, got end of header", h->name, h->line, es);
    /* the larger of the stored and the loaded sample: a load briefly needs both widths */
    size_t ls = volume_type_size(o->type);
    if (ls > es) es = ls;
    long long n = (long long)es * o->dim[0] * o->dim[1];
    if (n > VOLUME_MAX_BYTES || n * o->dim[2] > VOLUME_MAX_BYTES)
        return err_set(h->e, MURAL_ERANGE, "%s:%d: expected at most %lld bytes of samples, "
                       "got %d x %d x %d samples of %zu bytes", h->name, h->sizes_line,
                       (long long)VOLUME_MAX_BYTES, o->dim[0], o->dim[1], o->dim[2], es);
    if (o->gzip && o->byte_skip < 0)
        return err_set(h->e, MURAL_EFORMAT, "%s: expected byte skip >= 0 with gzip encoding, "
                       "got -1", h->name);
    return 0;
}

/* The parser proper; *ended says whether an empty line closed the header. */
static int parse(const char *buf, size_t len, const char *name, nrrd_info *out,
                 mural_error *e, int *ended)
{
    memset(out, 0, sizeof *out);
    for (int a = 0; a < 3; a++) out->spacing[a] = 1.0;
    hdr h = { name ? name : "nrrd", 0, out, e, 0, 0, 0, 0 };
    char l[LINE_MAX_LEN];
    size_t pos = 0;
    *ended = 0;
    out->data_offset = len;
    while (pos < len) {
        const char *nl = memchr(buf + pos, '\n', len - pos);
        size_t end = nl ? (size_t)(nl - buf) : len, n = end - pos;
        h.line++;
        if (n > 0 && buf[pos + n - 1] == '\r') n--;
        if (n >= sizeof l)
            return err_set(e, MURAL_EFORMAT, "%s:%d: expected a line under %d bytes, got %zu",
                           h.name, h.line, LINE_MAX_LEN, n);
        memcpy(l, buf + pos, n);
        l[n] = '\0';
        pos = nl ? end + 1 : len;
        if (strlen(l) != n) return bad(&h, MURAL_EFORMAT, "text without NUL bytes", l);
        int r;
        if (h.line == 1) {
            if ((r = check_magic(&h, l)) != 0) return r;
            continue;
        }
        if (n == 0) {
            *ended = 1;
            out->data_offset = pos;
            h.line--;
            break;
        }
        if (l[0] == '#') continue;
        char *colon = strchr(l, ':');
        if (!colon) return bad(&h, MURAL_EFORMAT, "'field: value' or 'key:=value'", l);
        if (colon[1] == '=') continue;   /* key/value pair: free-form, ignored */
        if (colon[1] != ' ') return bad(&h, MURAL_EFORMAT, "': ' after the field name", l);
        *colon = '\0';
        char *v = colon + 2;
        size_t vl = strlen(v);
        while (vl > 0 && (v[vl - 1] == ' ' || v[vl - 1] == '\t')) v[--vl] = '\0';
        while (*v == ' ' || *v == '\t') v++;
        if ((r = field(&h, l, v)) != 0) return r;
    }
    if (h.line == 0) return err_set(e, MURAL_EFORMAT, "%s:1: expected magic NRRD000N, got "
                                    "empty input", h.name);
    return finish(&h);
}

int nrrd_parse_header(const char *buf, size_t len, const char *name, nrrd_info *out,
                      mural_error *e)
{
    int ended;
    return parse(buf, len, name, out, e, &ended);
}

int nrrd_read_header(const char *path, nrrd_info *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    int fd = open(path, O_RDONLY);
    if (fd < 0) return err_set(e, MURAL_EIO, "%s: cannot open: %s", path, strerror(errno));
    /* Headers are small: first read up to 8 KiB into a stack buffer, so the usual header
     * costs no allocation (a header declaring a huge grid over a short file is then refused
     * before anything is allocated, even under mem_fail_after(0)). */
    char small[8192];
    size_t n = 0;
    while (n < sizeof small) {
        ssize_t got = pread(fd, small + n, sizeof small - n, (off_t)n);
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) {
            int r = err_set(e, MURAL_EIO, "%s: read failed: %s", path, strerror(errno));
            close(fd);
            return r;
        }
        if (got == 0) break;
        n += (size_t)got;
    }
    int ended, r;
    if (n < sizeof small) {   /* the whole file is in `small` */
        close(fd);
        if ((r = parse(small, n, path, out, e, &ended)) != 0) return r;
        if (!ended && !out->data_file[0])
            return err_set(e, MURAL_ETRUNC, "%s: expected an empty line then the attached "
                           "data, got end of file", path);
        return 0;
    }
    if (parse(small, n, path, out, NULL, &ended) == 0 && ended) { close(fd); return 0; }
    memset(out, 0, sizeof *out);
    /* Longer header: read up to the limit (+1 to tell "too long" from "exactly"). */
    static const size_t cap = NRRD_HEADER_MAX + 1;
    char *buf = mem_alloc(cap);
    if (!buf) { close(fd); return err_set(e, MURAL_ENOMEM, "%s: out of memory", path); }
    n = 0;
    while (n < cap) {
        ssize_t got = read(fd, buf + n, cap - n);
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) {
            r = err_set(e, MURAL_EIO, "%s: read failed: %s", path, strerror(errno));
            mem_free(buf);
            close(fd);
            return r;
        }
        if (got == 0) break;
        n += (size_t)got;
    }
    close(fd);
    r = parse(buf, n, path, out, e, &ended);
    mem_free(buf);
    if (r != 0) return r;
    if (!ended && n == cap)
        return err_set(e, MURAL_ERANGE, "%s: expected a header under %d bytes, got a longer "
                       "one", path, NRRD_HEADER_MAX);
    if (!ended && !out->data_file[0])
        return err_set(e, MURAL_ETRUNC, "%s: expected an empty line then the attached data, "
                       "got end of file", path);
    return 0;
}
