/*
 * obs.c: the observation file reader and writer (obs.h). The reader is a
 * small state machine over lines: header, then image and views; inside a
 * view the four "side" headers in order, each followed by its points.
 */
#include "obs.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

#include "atomic.h"
#include "cnum.h"

static const char *const side_names[4] = {"AB", "BC", "CD", "DA"};

void obs_init(obs_set_t *set)
{
    memset(set, 0, sizeof(*set));
}

static void free_view(rectcal_view_t *v)
{
    int s;
    for (s = 0; s < 4; s++) {
        free((void *)v->pts[s]);
        v->pts[s] = NULL;
        v->n[s] = 0;
    }
}

void obs_free(obs_set_t *set)
{
    int i;
    for (i = 0; i < set->n_views; i++) {
        free_view(&set->views[i]);
        free(set->names[i]);
    }
    for (i = 0; i < set->n_files; i++)
        free(set->files[i]);
    free(set->views);
    free(set->names);
    free(set->origins);
    free(set->files);
    obs_init(set);
}

int obs_max_points_per_side(const obs_set_t *set)
{
    int i, s, m = 0;
    for (i = 0; i < set->n_views; i++)
        for (s = 0; s < 4; s++)
            if (set->views[i].n[s] > m)
                m = set->views[i].n[s];
    return m;
}

int obs_name_valid(const char *name)
{
    size_t i;
    if (!name || !*name)
        return 0;
    for (i = 0; name[i]; i++) {
        char c = name[i];
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
              c == '.' || c == '_' || c == '-'))
            return 0;
        if (i + 1 >= OBS_NAME_MAX)
            return 0;
    }
    return 1;
}

static int is_digit(char c)
{
    return c >= '0' && c <= '9';
}

/* A strict C-locale decimal (cnum.h): no nan, inf, hex or decimal comma. */
int obs_parse_number(const char *tok, double *value)
{
    return cnum_double(tok, value) == 0;
}

/* A non-negative decimal integer, digits only, at most max. */
static int parse_count(const char *tok, long max, long *value)
{
    long v = 0;
    const char *p = tok;
    if (!*p)
        return 0;
    for (; *p; p++) {
        if (!is_digit(*p))
            return 0;
        v = v * 10 + (*p - '0');
        if (v > max)
            return 0;
    }
    *value = v;
    return 1;
}

/* ---- reader ------------------------------------------------------------- */

#define MAX_TOKENS 4

typedef enum { ST_HEADER, ST_TOP, ST_SIDE, ST_POINTS } state_t;

typedef struct {
    obs_set_t *set;
    obs_error_t *err;
    const char *name;
    int file;      /* index of this file in set->files */
    int line;      /* current line number */
    state_t state;
    int side;      /* side being read (0..3) */
    int have;      /* points of that side read so far */
    int has_image; /* this file gave its image line */
    int view_line; /* line of the current view's "view" line */
    double *pts;   /* points of the side being read */
} reader_t;

static obs_status_t fail(reader_t *r, obs_status_t st, int line, const char *fmt, ...)
{
    va_list ap;
    int n;
    obs_error_t *e = r->err;
    e->status = st;
    e->line = line;
    snprintf(e->file, sizeof(e->file), "%s", r->name);
    if (line > 0)
        n = snprintf(e->message, sizeof(e->message), "%s:%d: ", r->name, line);
    else
        n = snprintf(e->message, sizeof(e->message), "%s: ", r->name);
    if (n < 0 || (size_t)n >= sizeof(e->message))
        return st;
    va_start(ap, fmt);
    vsnprintf(e->message + n, sizeof(e->message) - (size_t)n, fmt, ap);
    va_end(ap);
    return st;
}

/* The view being read is the last one in the set. */
static rectcal_view_t *current(reader_t *r)
{
    return &r->set->views[r->set->n_views - 1];
}

static const char *current_name(reader_t *r)
{
    return r->set->names[r->set->n_views - 1];
}

static int grow(obs_set_t *set)
{
    int cap;
    void *v, *n, *o;
    if (set->n_views < set->cap)
        return 0;
    cap = set->cap ? 2 * set->cap : 8;
    v = realloc(set->views, (size_t)cap * sizeof(*set->views));
    if (v)
        set->views = v;
    n = realloc(set->names, (size_t)cap * sizeof(*set->names));
    if (n)
        set->names = n;
    o = realloc(set->origins, (size_t)cap * sizeof(*set->origins));
    if (o)
        set->origins = o;
    if (!v || !n || !o)
        return -1;
    set->cap = cap;
    return 0;
}

/* Splits line in place into at most MAX_TOKENS + 1 tokens (one more than
 * any line may have, so extra text is noticed). */
static int tokenize(char *line, char **tok)
{
    int n = 0;
    char *p = line;
    for (;;) {
        while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n')
            p++;
        if (!*p || n > MAX_TOKENS)
            break;
        tok[n++] = p;
        while (*p && *p != ' ' && *p != '\t' && *p != '\r' && *p != '\n')
            p++;
        if (*p)
            *p++ = '\0';
    }
    return n;
}

static obs_status_t start_view(reader_t *r, char **tok, int nt)
{
    obs_set_t *set = r->set;
    int i;
    if (!set->width || !r->has_image)
        return fail(r, OBS_ERR_PARSE, r->line,
                    "'view' before 'image'; give 'image <width> <height>' once, before the "
                    "first view");
    if (nt != 2)
        return fail(r, OBS_ERR_PARSE, r->line,
                    nt < 2 ? "'view' needs a name: 'view <name>'"
                           : "extra text after 'view %s'; a view name has no spaces",
                    nt < 2 ? "" : tok[1]);
    if (!obs_name_valid(tok[1]))
        return fail(r, OBS_ERR_PARSE, r->line,
                    "view name '%.80s' is not valid; use at most %d letters, digits, '.', '_' "
                    "and '-'",
                    tok[1], OBS_NAME_MAX - 1);
    for (i = 0; i < set->n_views; i++)
        if (strcmp(set->names[i], tok[1]) == 0)
            return fail(r, OBS_ERR_PARSE, r->line,
                        "view name '%s' is already used (%s:%d); names must be unique across "
                        "the files of one call",
                        tok[1], set->files[set->origins[i].file], set->origins[i].line);
    if (grow(set) < 0)
        return fail(r, OBS_ERR_MEMORY, r->line, "out of memory");
    set->names[set->n_views] = malloc(strlen(tok[1]) + 1);
    if (!set->names[set->n_views])
        return fail(r, OBS_ERR_MEMORY, r->line, "out of memory");
    strcpy(set->names[set->n_views], tok[1]);
    memset(&set->views[set->n_views], 0, sizeof(set->views[0]));
    set->origins[set->n_views].file = r->file;
    set->origins[set->n_views].line = r->line;
    set->n_views++;
    r->view_line = r->line;
    r->state = ST_SIDE;
    r->side = 0;
    return OBS_OK;
}

static obs_status_t read_image(reader_t *r, char **tok, int nt)
{
    obs_set_t *set = r->set;
    long w, h;
    if (r->has_image)
        return fail(r, OBS_ERR_PARSE, r->line,
                    "a second 'image' line; give the image size once, before the first view");
    if (nt != 3 || !parse_count(tok[1], OBS_MAX_IMAGE_SIDE, &w) ||
        !parse_count(tok[2], OBS_MAX_IMAGE_SIDE, &h) || w < 1 || h < 1)
        return fail(r, OBS_ERR_PARSE, r->line,
                    "'image' needs the width and height in pixels, two integers from 1 to %d, "
                    "e.g. 'image 640 480'",
                    OBS_MAX_IMAGE_SIDE);
    if (set->width && (set->width != w || set->height != h))
        return fail(r, OBS_ERR_PARSE, r->line,
                    "image %ldx%ld differs from %dx%d in %s:%d; all files of one call must come "
                    "from one camera at one frame size",
                    w, h, set->width, set->height, set->files[set->image_file], set->image_line);
    if (!set->width) {
        set->width = (int)w;
        set->height = (int)h;
        set->image_file = r->file;
        set->image_line = r->line;
    }
    r->has_image = 1;
    return OBS_OK;
}

static obs_status_t read_side(reader_t *r, char **tok, int nt)
{
    long n;
    const char *want = side_names[r->side];
    if (strcmp(tok[0], "side") != 0 || nt < 2 || strcmp(tok[1], want) != 0) {
        if (r->side > 0 && obs_parse_number(tok[0], &(double){0}))
            return fail(r, OBS_ERR_PARSE, r->line,
                        "side %s of view '%s' has more points than the %d it declares; correct "
                        "the count",
                        side_names[r->side - 1], current_name(r), current(r)->n[r->side - 1]);
        if (r->side > 0 && (strcmp(tok[0], "view") == 0 || strcmp(tok[0], "image") == 0))
            return fail(r, OBS_ERR_PARSE, r->line,
                        "view '%s' (line %d) ends after side %s; each view needs the sides AB, "
                        "BC, CD, DA",
                        current_name(r), r->view_line, side_names[r->side - 1]);
        return fail(r, OBS_ERR_PARSE, r->line,
                    "expected 'side %s <n>' for view '%s'; each view lists its sides in the order "
                    "AB, BC, CD, DA, once each",
                    want, current_name(r));
    }
    if (nt != 3 || !parse_count(tok[2], OBS_MAX_POINTS_PER_SIDE, &n) || n < 2)
        return fail(r, OBS_ERR_PARSE, r->line,
                    "'side %s' needs its point count, an integer from 2 to %d, e.g. 'side %s 9'",
                    want, OBS_MAX_POINTS_PER_SIDE, want);
    r->pts = malloc(2 * (size_t)n * sizeof(double));
    if (!r->pts)
        return fail(r, OBS_ERR_MEMORY, r->line, "out of memory for %ld points", n);
    current(r)->pts[r->side] = r->pts;
    current(r)->n[r->side] = (int)n;
    r->have = 0;
    r->state = ST_POINTS;
    return OBS_OK;
}

static obs_status_t read_point(reader_t *r, char **tok, int nt)
{
    rectcal_view_t *v = current(r);
    double u, w;
    int i, bad = -1;
    if (nt >= 1 && (strcmp(tok[0], "side") == 0 || strcmp(tok[0], "view") == 0 ||
                    strcmp(tok[0], "image") == 0))
        return fail(r, OBS_ERR_PARSE, r->line,
                    "side %s of view '%s' has %d of the %d points it declares; give %d points "
                    "or correct the count",
                    side_names[r->side], current_name(r), r->have, v->n[r->side], v->n[r->side]);
    if (nt != 2)
        return fail(r, OBS_ERR_PARSE, r->line,
                    "expected a point 'u v' (two numbers, one point per line) of side %s of view "
                    "'%s'",
                    side_names[r->side], current_name(r));
    for (i = 0; i < 2 && bad < 0; i++)
        if (!obs_parse_number(tok[i], i ? &w : &u))
            bad = i;
    if (bad >= 0)
        return fail(r, OBS_ERR_PARSE, r->line,
                    "'%.40s' is not a finite C-locale decimal number (nan, inf, hex floats and "
                    "decimal commas are not allowed); write coordinates like 123.25",
                    tok[bad]);
    r->pts[2 * r->have] = u;
    r->pts[2 * r->have + 1] = w;
    if (++r->have == v->n[r->side]) {
        r->pts = NULL;
        if (++r->side == 4)
            r->state = ST_TOP;
        else
            r->state = ST_SIDE;
    }
    return OBS_OK;
}

static obs_status_t read_line(reader_t *r, char *line, size_t len)
{
    char *tok[MAX_TOKENS + 1], *hash, *first;
    int nt;
    if (strlen(line) != len)
        return fail(r, OBS_ERR_PARSE, r->line, "NUL byte in the line; is this a text file?");
    /* No token of the grammar holds a '#' (names are [A-Za-z0-9._-]+,
     * numbers are decimal): one after the line's first character starts a
     * trailing comment, which the format does not allow (obs.h); say so
     * rather than that the data before it is wrong. */
    hash = strchr(line, '#');
    first = line + strspn(line, " \t\r\n");
    if (hash && hash != first && *first) {
        size_t n = strcspn(hash, "\r\n");
        return fail(r, OBS_ERR_PARSE, r->line,
                    "text after the data ('%.*s%s'): comments must be on their own line, "
                    "starting with '#'; move it to a line of its own",
                    (int)(n > 40 ? 40 : n), hash, n > 40 ? "..." : "");
    }
    nt = tokenize(line, tok);
    if (nt == 0 || tok[0][0] == '#')
        return OBS_OK;
    switch (r->state) {
    case ST_HEADER: {
        long version;
        if (strcmp(tok[0], "rectcal-obs") != 0)
            return fail(r, OBS_ERR_PARSE, r->line,
                        "expected the header 'rectcal-obs 1', got '%.40s'; is this an observation "
                        "file?",
                        tok[0]);
        if (nt != 2 || !parse_count(tok[1], INT_MAX, &version))
            return fail(r, OBS_ERR_PARSE, r->line,
                        "the header is 'rectcal-obs <version>', e.g. 'rectcal-obs 1'");
        if (version != 1)
            return fail(r, OBS_ERR_PARSE, r->line,
                        "observation format version %ld is not supported; this rectcal reads "
                        "version 1",
                        version);
        r->state = ST_TOP;
        return OBS_OK;
    }
    case ST_TOP:
        if (strcmp(tok[0], "image") == 0)
            return read_image(r, tok, nt);
        if (strcmp(tok[0], "view") == 0)
            return start_view(r, tok, nt);
        if (strcmp(tok[0], "side") == 0)
            return fail(r, OBS_ERR_PARSE, r->line,
                        r->view_line ? "a fifth side; a view has exactly the sides AB, BC, CD, "
                                       "DA, then the next 'view <name>' follows"
                                     : "'side' before 'view'; start a view with 'view <name>'");
        if (obs_parse_number(tok[0], &(double){0}))
            return fail(r, OBS_ERR_PARSE, r->line,
                        r->view_line ? "side DA of view '%s' has more points than it declares; "
                                       "correct the count"
                                     : "a point outside any side; points follow a 'side XY <n>' "
                                       "line",
                        r->view_line ? current_name(r) : "");
        return fail(r, OBS_ERR_PARSE, r->line,
                    "unknown line starting '%.40s'; expected 'image <width> <height>' or 'view "
                    "<name>' (comments start with '#')",
                    tok[0]);
    case ST_SIDE:
        return read_side(r, tok, nt);
    case ST_POINTS:
        return read_point(r, tok, nt);
    }
    return OBS_OK;
}

/* What the file lacks when it ends in state r->state. */
static obs_status_t at_end(reader_t *r)
{
    switch (r->state) {
    case ST_HEADER:
        return fail(r, OBS_ERR_PARSE, r->line ? r->line : 1,
                    "%s; an observation file starts with the line 'rectcal-obs 1'",
                    r->line ? "no header before the end of the file" : "the file is empty");
    case ST_TOP:
        if (!r->has_image)
            return fail(r, OBS_ERR_PARSE, r->line,
                        "the file ends before 'image <width> <height>'; add the image size and "
                        "the views after the header");
        if (!r->view_line)
            return fail(r, OBS_ERR_PARSE, r->line,
                        "the file has no view; add 'view <name>' followed by its four sides");
        return OBS_OK;
    case ST_SIDE:
        return fail(r, OBS_ERR_PARSE, r->line,
                    "the file ends inside view '%s' (line %d) before side %s; each view needs "
                    "the sides AB, BC, CD, DA",
                    current_name(r), r->view_line, side_names[r->side]);
    case ST_POINTS:
        return fail(r, OBS_ERR_PARSE, r->line,
                    "the file ends inside view '%s': side %s has %d of the %d points it "
                    "declares; is the file truncated?",
                    current_name(r), side_names[r->side], r->have, current(r)->n[r->side]);
    }
    return OBS_OK;
}

obs_status_t obs_read_stream(obs_set_t *set, FILE *in, const char *name, obs_error_t *err)
{
    reader_t r;
    obs_error_t err_local;
    char *line = NULL, **files;
    size_t cap = 0;
    ssize_t len;
    int views_before = set->n_views, had_image = set->width != 0;
    obs_status_t st = OBS_OK;

    if (!err)
        err = &err_local;
    memset(err, 0, sizeof(*err));
    memset(&r, 0, sizeof(r));
    r.set = set;
    r.err = err;
    r.name = name ? name : "(stream)";
    files = realloc(set->files, (size_t)(set->n_files + 1) * sizeof(*files));
    if (!files)
        return fail(&r, OBS_ERR_MEMORY, 0, "out of memory");
    set->files = files;
    files[set->n_files] = malloc(strlen(r.name) + 1);
    if (!files[set->n_files])
        return fail(&r, OBS_ERR_MEMORY, 0, "out of memory");
    strcpy(files[set->n_files], r.name);
    r.file = set->n_files++;

    errno = 0;
    while ((len = getline(&line, &cap, in)) >= 0) {
        r.line++;
        st = read_line(&r, line, (size_t)len);
        if (st != OBS_OK)
            break;
    }
    if (st == OBS_OK && ferror(in)) {
        int e = errno;
        if (e == EISDIR)
            st = fail(&r, OBS_ERR_IO, 0, "is a directory; name the observation file(s) (.obs)");
        else
            st = fail(&r, OBS_ERR_IO, r.line,
                      r.line ? "read error after this line: %s" : "read error: %s", strerror(e));
    }
    if (st == OBS_OK)
        st = at_end(&r);
    free(line);
    if (st == OBS_OK)
        return OBS_OK;

    /* Undo this file: the set keeps only what earlier calls read. A side
     * being read is already owned by its view. */
    while (set->n_views > views_before) {
        set->n_views--;
        free_view(&set->views[set->n_views]);
        free(set->names[set->n_views]);
    }
    if (!had_image)
        set->width = set->height = 0;
    set->n_files--;
    free(set->files[set->n_files]);
    return st;
}

obs_status_t obs_read_file(obs_set_t *set, const char *path, obs_error_t *err)
{
    FILE *in = fopen(path, "r");
    obs_error_t err_local;
    obs_status_t st;
    if (!err)
        err = &err_local;
    if (!in) {
        reader_t r;
        int e = errno;
        memset(&r, 0, sizeof(r));
        r.err = err;
        r.name = path;
        memset(err, 0, sizeof(*err));
        return fail(&r, OBS_ERR_IO, 0, "cannot open: %s; check the path", strerror(e));
    }
    st = obs_read_stream(set, in, path, err);
    fclose(in);
    return st;
}

/* ---- writer ------------------------------------------------------------- */

static void write_comment(FILE *out, const char *comment)
{
    const char *p = comment;
    while (*p) {
        const char *nl = strchr(p, '\n');
        size_t n = nl ? (size_t)(nl - p) : strlen(p);
        fprintf(out, "# %.*s\n", (int)n, p);
        p += n;
        if (*p == '\n')
            p++;
    }
}

int obs_write(FILE *out, int width, int height, const rectcal_view_t *views,
              const char *const *names, int n_views, const char *comment)
{
    int i, s, j;
    if (width < 1 || height < 1 || n_views < 1 || !views || !names)
        return -EINVAL;
    for (i = 0; i < n_views; i++) {
        if (!obs_name_valid(names[i]))
            return -EINVAL;
        for (s = 0; s < 4; s++) {
            if (views[i].n[s] < 2 || !views[i].pts[s])
                return -EINVAL;
            for (j = 0; j < 2 * views[i].n[s]; j++)
                if (!isfinite(views[i].pts[s][j]))
                    return -EINVAL;
        }
    }
    if (comment)
        write_comment(out, comment);
    fprintf(out, "rectcal-obs 1\nimage %d %d\n", width, height);
    for (i = 0; i < n_views; i++) {
        fprintf(out, "view %s\n", names[i]);
        for (s = 0; s < 4; s++) {
            fprintf(out, "side %s %d\n", side_names[s], views[i].n[s]);
            for (j = 0; j < views[i].n[s]; j++)
                fprintf(out, "%.17g %.17g\n", views[i].pts[s][2 * j], views[i].pts[s][2 * j + 1]);
        }
    }
    return atomic_stream_error(out);
}
