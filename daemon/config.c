/*
 * config.c: the settings table, the config-file parser and the printer
 * (see config.h). Defaults are written as text in CFG_KEY_LIST and go
 * through the same parser as the file, so a default can never be a value
 * the file would refuse.
 */
#include "config.h"

#include <errno.h>
#include <pwd.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/un.h>
#include <unistd.h>

#include "aspect.h"
#include "atomic.h"
#include "calfile.h"
#include "capture.h"
#include "cnum.h"
#include "dlog.h"

typedef enum { KIND_STR, KIND_INT, KIND_DBL, KIND_ASPECT, KIND_BOOL, KIND_ENUM } kind_t;

typedef struct {
    const char *name;
    int value;
} choice_t;

static const choice_t sources[] = {
    {"v4l2", CFG_SOURCE_V4L2}, {"libcamera", CFG_SOURCE_LIBCAMERA}, {"replay", CFG_SOURCE_REPLAY},
    {NULL, 0}};

#define FORMAT_CHOICE_(e, fourcc, bpp) {fourcc, e},
static const choice_t formats[] = {{"auto", -1}, CAP_FORMAT_LIST(FORMAT_CHOICE_){NULL, 0}};
#undef FORMAT_CHOICE_

static const choice_t methods[] = {
    {"paper", RECTCAL_METHOD_PAPER}, {"refined", RECTCAL_METHOD_REFINED}, {NULL, 0}};

static const choice_t polarities[] = {{"auto", RECTCAL_POLARITY_AUTO},
                                      {"bright-on-dark", RECTCAL_POLARITY_BRIGHT_ON_DARK},
                                      {"dark-on-bright", RECTCAL_POLARITY_DARK_ON_BRIGHT},
                                      /* the short forms `rectcal --polarity` takes */
                                      {"bright", RECTCAL_POLARITY_BRIGHT_ON_DARK},
                                      {"dark", RECTCAL_POLARITY_DARK_ON_BRIGHT},
                                      {NULL, 0}};

#define LEVEL_CHOICE_(e, name, prio) {name, e},
static const choice_t log_levels[] = {DLOG_LEVEL_LIST(LEVEL_CHOICE_){NULL, 0}};
#undef LEVEL_CHOICE_

typedef struct {
    const char *name;
    kind_t kind;
    size_t offset, size;
    const choice_t *choices;
    double lo, hi;
    const char *zero_word;
    const char *def;
    const char *doc;
} key_desc_t;

#define KEY_DESC_(key, kind, choices, lo, hi, zero, def, doc)                                 \
    {#key, KIND_##kind, offsetof(cfg_t, key), sizeof(((cfg_t *)0)->key), choices, lo, hi, zero, \
     def, doc},
static const key_desc_t keys[CFG_KEY_COUNT] = {CFG_KEY_LIST(KEY_DESC_)};
#undef KEY_DESC_

const char *cfg_key_name(cfg_key_t k) { return keys[k].name; }
const char *cfg_key_doc(cfg_key_t k) { return keys[k].doc; }
const char *cfg_key_default(cfg_key_t k) { return keys[k].def; }

const char *cfg_choice_name(cfg_key_t k, int value)
{
    const choice_t *ch = keys[k].choices;
    for (; ch && ch->name; ch++)
        if (ch->value == value)
            return ch->name;
    return "unknown";
}

static void errf(char *err, size_t size, const char *where, int line, const char *fmt, ...)
{
    va_list ap;
    int k;
    if (!err || size == 0)
        return;
    if (line > 0)
        k = snprintf(err, size, "%s:%d: ", where, line);
    else
        k = snprintf(err, size, "%s: ", where);
    if (k < 0 || (size_t)k >= size)
        return;
    va_start(ap, fmt);
    vsnprintf(err + k, size - (size_t)k, fmt, ap);
    va_end(ap);
}

static void choices_list(char *buf, size_t size, const choice_t *ch)
{
    size_t used = 0;
    buf[0] = '\0';
    for (; ch->name && used < size; ch++) {
        int k = snprintf(buf + used, size - used, "%s%s", used ? ", " : "", ch->name);
        if (k < 0)
            break;
        used += (size_t)k;
    }
}

static int parse_bool(const char *v, int *out)
{
    static const char *const yes[] = {"yes", "true", "on", "1"};
    static const char *const no[] = {"no", "false", "off", "0"};
    size_t i;
    for (i = 0; i < sizeof(yes) / sizeof(yes[0]); i++) {
        if (strcmp(v, yes[i]) == 0)
            return *out = 1, 0;
        if (strcmp(v, no[i]) == 0)
            return *out = 0, 0;
    }
    return -1;
}

/* Why a string value could not be written to a config file and read
 * back the same (cfg_print, then cfg_load), or NULL when it can: the file
 * holds no line break or other control character (tab aside), trims
 * blanks at either end of a value, and reads '#' at its start or after a
 * blank as a comment. Values read from a file always pass; values from the
 * command line may not. */
static const char *unwritable_why(const char *v)
{
    size_t n = strlen(v), i;
    for (i = 0; i < n; i++)
        if (((unsigned char)v[i] < 0x20 && v[i] != '\t') || v[i] == 0x7f)
            return "holds a line break or another control character, which a config file "
                   "cannot hold; remove it";
    if (v[0] == ' ' || v[0] == '\t' || v[n - 1] == ' ' || v[n - 1] == '\t')
        return "starts or ends with a blank, which a config file trims; remove it";
    for (i = 0; i < n; i++)
        if (v[i] == '#' && (i == 0 || v[i - 1] == ' ' || v[i - 1] == '\t'))
            return "has a '#' at its start or after a blank, where a config file starts a "
                   "comment; remove the '#' or the blank before it";
    return NULL;
}

/* Parses value into the key's field of c, or says why not. */
static int set_value(cfg_t *c, const key_desc_t *d, const char *value, char *why, size_t why_size)
{
    char *field = (char *)c + d->offset;
    int is_zero = d->zero_word && strcmp(value, d->zero_word) == 0;
    long l;
    double x;
    int b;
    const choice_t *ch;
    char list[256];

    switch (d->kind) {
    case KIND_STR:
        if (is_zero) {
            field[0] = '\0';
            return 0;
        }
        if (value[0] == '\0') {
            snprintf(why, why_size, "%s needs a value", d->name);
            return -1;
        }
        if (strlen(value) >= d->size) {
            snprintf(why, why_size, "%s is longer than %zu bytes", d->name, d->size - 1);
            return -1;
        }
        if (unwritable_why(value)) {
            snprintf(why, why_size, "%s: the value %s", d->name, unwritable_why(value));
            return -1;
        }
        memcpy(field, value, strlen(value) + 1);
        return 0;
    case KIND_INT:
        if (is_zero) {
            *(int *)(void *)field = 0;
            return 0;
        }
        if (cnum_long(value, (long)d->lo, (long)d->hi, &l) != 0) {
            snprintf(why, why_size, "%s: '%s' is not a whole number from %g to %g%s%s", d->name,
                     value, d->lo, d->hi, d->zero_word ? " or " : "",
                     d->zero_word ? d->zero_word : "");
            return -1;
        }
        *(int *)(void *)field = (int)l;
        return 0;
    case KIND_DBL:
        if (is_zero) {
            *(double *)(void *)field = 0;
            return 0;
        }
        if (cnum_double(value, &x) != 0 || x < d->lo || x > d->hi) {
            snprintf(why, why_size, "%s: '%s' is not a decimal number from %g to %g%s%s", d->name,
                     value, d->lo, d->hi, d->zero_word ? " or " : "",
                     d->zero_word ? d->zero_word : "");
            return -1;
        }
        *(double *)(void *)field = x;
        return 0;
    case KIND_ASPECT:
        if (is_zero) {
            *(double *)(void *)field = 0;
            return 0;
        }
        if (aspect_parse(value, &x) != 0 || x < d->lo || x > d->hi) {
            snprintf(why, why_size, "%s: '%s' is not |AB|/|BC| from %g to %g as " ASPECT_FORMS
                     "%s%s", d->name, value, d->lo, d->hi, d->zero_word ? ", or " : "",
                     d->zero_word ? d->zero_word : "");
            return -1;
        }
        *(double *)(void *)field = x;
        return 0;
    case KIND_BOOL:
        if (parse_bool(value, &b) != 0) {
            snprintf(why, why_size, "%s: '%s' is not yes or no", d->name, value);
            return -1;
        }
        *(int *)(void *)field = b;
        return 0;
    case KIND_ENUM:
        break; /* below: every kind has its case (-Wswitch names a missing one), and
                * no line after the switch is left that no kind reaches */
    }
    for (ch = d->choices; ch->name; ch++)
        if (strcmp(value, ch->name) == 0) {
            *(int *)(void *)field = ch->value;
            return 0;
        }
    choices_list(list, sizeof(list), d->choices);
    snprintf(why, why_size, "%s: '%s' is not one of %s", d->name, value, list);
    return -1;
}

static const key_desc_t *find_key(const char *name)
{
    int i;
    for (i = 0; i < CFG_KEY_COUNT; i++)
        if (strcmp(keys[i].name, name) == 0)
            return &keys[i];
    return NULL;
}

void cfg_defaults(cfg_t *c)
{
    char why[256];
    int i;
    memset(c, 0, sizeof(*c));
    for (i = 0; i < CFG_KEY_COUNT; i++)
        (void)set_value(c, &keys[i], keys[i].def, why, sizeof(why)); /* checked by a test */
}

int cfg_set(cfg_t *c, const char *key, const char *value, const char *where, int line,
            char *err, size_t err_size)
{
    const key_desc_t *d = find_key(key);
    char why[512];
    if (!d) {
        errf(err, err_size, where, line,
             "unknown key '%s' (rectcald --print-config lists the keys)", key);
        return -1;
    }
    if (set_value(c, d, value, why, sizeof(why)) != 0) {
        errf(err, err_size, where, line, "%s", why);
        return -1;
    }
    c->origin[d - keys] = where;
    c->origin_line[d - keys] = line;
    /* replay = DIR does not choose the source: only source = replay (or
     * --replay DIR, which sets both) plays it; cfg_replay_ignored warns. */
    return 0;
}

static char *trim(char *s)
{
    char *e;
    while (*s == ' ' || *s == '\t')
        s++;
    e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r' || e[-1] == '\n'))
        *--e = '\0';
    return s;
}

/* Cuts a comment: '#' at the start or after a blank. */
static void cut_comment(char *s)
{
    char *p;
    for (p = s; *p; p++)
        if (*p == '#' && (p == s || p[-1] == ' ' || p[-1] == '\t')) {
            *p = '\0';
            return;
        }
}

static int valid_key_chars(const char *k)
{
    if (!*k)
        return 0;
    for (; *k; k++)
        if (!((*k >= 'a' && *k <= 'z') || (*k >= '0' && *k <= '9') || *k == '_'))
            return 0;
    return 1;
}

int cfg_load(cfg_t *c, const char *path, char *err, size_t err_size)
{
    int seen_line[CFG_KEY_COUNT] = {0};
    int line = 0, rc = 0;
    size_t plen = strlen(path), cap = 0;
    char *buf = NULL;
    ssize_t len;
    struct stat st;
    FILE *f;

    if (plen >= sizeof(c->config_path)) {
        errf(err, err_size, "config", 0, "path longer than %zu bytes", sizeof(c->config_path) - 1);
        return -1;
    }
    memcpy(c->config_path, path, plen + 1);
    f = fopen(path, "r");
    if (!f) {
        errf(err, err_size, path, 0, "cannot read the config file: %s", strerror(errno));
        return -1;
    }
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        errf(err, err_size, path, 0, "not a regular file");
        fclose(f);
        return -1;
    }
    while ((len = getline(&buf, &cap, f)) >= 0) {
        char *s, *eq, *key, *value;
        const key_desc_t *d;
        line++;
        if ((size_t)len > CFG_STR_MAX + 128) {
            errf(err, err_size, c->config_path, line, "line longer than %d bytes",
                 CFG_STR_MAX + 128);
            rc = -1;
            break;
        }
        if (strlen(buf) != (size_t)len) {
            errf(err, err_size, c->config_path, line, "NUL byte in the line (not a text file?)");
            rc = -1;
            break;
        }
        cut_comment(buf);
        s = trim(buf);
        if (!*s)
            continue;
        eq = strchr(s, '=');
        if (!eq) {
            errf(err, err_size, c->config_path, line, "expected 'key = value', got '%.60s'", s);
            rc = -1;
            break;
        }
        *eq = '\0';
        key = trim(s);
        value = trim(eq + 1);
        if (!valid_key_chars(key)) {
            errf(err, err_size, c->config_path, line,
                 "'%.60s' is not a key (keys are lower-case words joined by _)", key);
            rc = -1;
            break;
        }
        d = find_key(key);
        if (d && seen_line[d - keys]) {
            errf(err, err_size, c->config_path, line, "%s is already set on line %d", key,
                 seen_line[d - keys]);
            rc = -1;
            break;
        }
        if (cfg_set(c, key, value, c->config_path, line, err, err_size) != 0) {
            rc = -1;
            break;
        }
        seen_line[d - keys] = line;
    }
    if (rc == 0 && ferror(f)) {
        errf(err, err_size, c->config_path, line, "read error: %s", strerror(errno));
        rc = -1;
    }
    free(buf);
    fclose(f);
    return rc;
}

/* "FILE:LINE: " or "--key: " for the key's origin, for cross-key errors. */
static void origin_of(const cfg_t *c, cfg_key_t k, char *buf, size_t size)
{
    if (!c->origin[k])
        snprintf(buf, size, "default %s", keys[k].name);
    else if (c->origin_line[k] > 0)
        snprintf(buf, size, "%s:%d", c->origin[k], c->origin_line[k]);
    else
        snprintf(buf, size, "%s", c->origin[k]);
}

int cfg_replay_ignored(const cfg_t *c, char *msg, size_t size)
{
    char where[CFG_STR_MAX + 32], src[CFG_STR_MAX + 32];
    if (!c->replay[0] || c->source == CFG_SOURCE_REPLAY)
        return 0;
    /* the command line chose another source over a file's recording: meant */
    if (c->origin_line[CFG_KEY_replay] > 0 && c->origin[CFG_KEY_source] &&
        c->origin_line[CFG_KEY_source] == 0)
        return 0;
    origin_of(c, CFG_KEY_replay, where, sizeof(where));
    if (c->origin[CFG_KEY_source])
        origin_of(c, CFG_KEY_source, src, sizeof(src));
    else
        snprintf(src, sizeof(src), "the default");
    snprintf(msg, size, "%s: replay = %s ignored: source is %s (%s); set source = replay to play "
             "the recording", where, c->replay, cfg_choice_name(CFG_KEY_source, c->source), src);
    return 1;
}

int cfg_check(const cfg_t *c, char *err, size_t err_size)
{
    char where[CFG_STR_MAX + 32], why[CFG_STR_MAX * 3 + 160];
    if (c->max_views < c->views) {
        origin_of(c, c->origin[CFG_KEY_max_views] ? CFG_KEY_max_views : CFG_KEY_views, where,
                  sizeof(where));
        errf(err, err_size, where, 0, "max_views (%d) is smaller than views (%d)", c->max_views,
             c->views);
        return -1;
    }
    if (c->source == CFG_SOURCE_REPLAY && !c->replay[0]) {
        origin_of(c, CFG_KEY_source, where, sizeof(where));
        errf(err, err_size, where, 0, "source is replay but no replay directory is set "
             "(replay = DIR, or --replay DIR)");
        return -1;
    }
    if (c->pixel_ratio == 0 && c->views < 3) {
        origin_of(c, CFG_KEY_pixel_ratio, where, sizeof(where));
        errf(err, err_size, where, 0, "an unknown pixel ratio needs views = 3 or more "
             "(views is %d)", c->views);
        return -1;
    }
    if ((c->width == 0) != (c->height == 0)) {
        origin_of(c, c->width ? CFG_KEY_width : CFG_KEY_height, where, sizeof(where));
        errf(err, err_size, where, 0, "give both width and height, or neither");
        return -1;
    }
    if (c->target_sigma_f > 0 && c->method == RECTCAL_METHOD_PAPER) {
        origin_of(c, CFG_KEY_target_sigma_f, where, sizeof(where));
        errf(err, err_size, where, 0, "target_sigma_f needs method = refined (the paper's "
             "method gives no uncertainty)");
        return -1;
    }
    if (!c->output[0]) {
        origin_of(c, CFG_KEY_output, where, sizeof(where));
        errf(err, err_size, where, 0, "output needs a prefix");
        return -1;
    }
    if (calfile_check_prefix(c->output, why, sizeof(why)) != 0) {
        origin_of(c, CFG_KEY_output, where, sizeof(where));
        errf(err, err_size, where, 0, "%s", why);
        return -1;
    }
    return 0;
}

/* The directory part of path ("out" of "out/camera", "." of "camera",
 * "/" of "/camera") into buf. */
static void dir_of(const char *path, char *buf, size_t size)
{
    const char *slash = strrchr(path, '/');
    if (!slash)
        snprintf(buf, size, ".");
    else if (slash == path)
        snprintf(buf, size, "/");
    else
        snprintf(buf, size, "%.*s", (int)(slash - path), path);
}

void cfg_user_name(unsigned long uid, char *buf, size_t size)
{
    struct passwd *pw = getpwuid((uid_t)uid);
    if (pw)
        snprintf(buf, size, "%.40s", pw->pw_name);
    else
        snprintf(buf, size, "uid %lu", uid);
}

/* 0 when this process can create files in dir, else the errno that
 * creating one would meet: ENOENT (missing), ENOTDIR (a file where a
 * directory is named), EACCES (no write or search permission), EROFS. */
static int dir_unwritable(const char *dir)
{
    struct stat st;
    if (stat(dir, &st) != 0)
        return errno;
    if (!S_ISDIR(st.st_mode))
        return ENOTDIR;
    if (access(dir, W_OK | X_OK) != 0)
        return errno;
    return 0;
}

int cfg_systemd_hint(int e, const char *path, char *buf, size_t size)
{
    const char *inv = getenv("INVOCATION_ID");
    char dir[CFG_STR_MAX];
    if (size)
        buf[0] = '\0';
    if (e != EROFS || !inv || !*inv)
        return 0;
    dir_of(path, dir, sizeof(dir));
    snprintf(buf, size, " (under systemd: systemctl edit rectcald and add ReadWritePaths=%s)", dir);
    return 1;
}

/* "create the directory first, or check the path" for e (atomic_hint, the
 * words the tool's writes use), or a general one; with the drop-in to add
 * for EROFS under systemd (ProtectSystem=strict); for a directory that
 * refuses this user, whose it is and who this user is. */
static void dir_hint(int e, const char *path, char *buf, size_t size)
{
    const char *hint = atomic_hint(-e);
    char unit[CFG_STR_MAX + 80], dir[CFG_STR_MAX], owner[64], self[64];
    struct stat st;
    /* The directory itself refuses (it can be seen, so its parents can be
     * searched): whose it is and who rectcald runs as say what to change. */
    dir_of(path, dir, sizeof(dir));
    if (e == EACCES && stat(dir, &st) == 0) {
        cfg_user_name(st.st_uid, owner, sizeof(owner));
        cfg_user_name(geteuid(), self, sizeof(self));
        snprintf(buf, size, "the directory is %s's, mode %04o, and rectcald runs as %s: let %s "
                 "write there (chown or chmod the directory), or write elsewhere", owner,
                 (unsigned)(st.st_mode & 07777), self, self);
        return;
    }
    cfg_systemd_hint(e, path, unit, sizeof(unit));
    snprintf(buf, size, "%s%s", *hint ? hint : "check the path and its permissions", unit);
}

/* A directory that cannot take the files: at start an error (systemd has
 * made StateDirectory= and RuntimeDirectory= before ExecStart), at
 * --check-config a warning (they exist only once the unit starts), added to
 * warn on a line of its own. */
static int dir_problem(int at_start, const char *what, int e, const char *dir, const char *path,
                       const char *made_by, char *err, size_t err_size, char *warn,
                       size_t warn_size)
{
    char hint[CFG_STR_MAX + 160];
    size_t len = strlen(warn);
    dir_hint(e, path, hint, sizeof(hint));
    if (at_start) {
        snprintf(err, err_size, "%s %s: %s; %s", what, dir, strerror(e), hint);
        return -1;
    }
    if (len < warn_size)
        snprintf(warn + len, warn_size - len, "%s%s %s: %s; rectcald will refuse to start "
                 "(exit 2) unless the directory exists and takes new files by then (%s); %s", len ? "\n" : "",
                 what, dir, strerror(e), made_by, hint);
    return 0;
}

int cfg_check_paths(const cfg_t *c, int at_start, char *err, size_t err_size)
{
    char where[CFG_STR_MAX + 32], dir[CFG_STR_MAX], path[CFG_STR_MAX];
    char what[CFG_STR_MAX + 96], warn[2 * CFG_STR_MAX + 1200] = "";
    char msg[2 * CFG_STR_MAX + 600];
    struct stat st;
    size_t len;
    int e, n = 0;

    dir_of(c->output, dir, sizeof(dir));
    e = dir_unwritable(dir);
    if (e) {
        origin_of(c, CFG_KEY_output, where, sizeof(where));
        snprintf(what, sizeof(what), "%s: output: the calibration files cannot be created in",
                 where);
        if (dir_problem(at_start, what, e, dir, c->output, "the units' StateDirectory= makes "
                        "/var/lib/rectcald when they start", msg, sizeof(msg), warn,
                        sizeof(warn)) != 0) {
            snprintf(err, err_size, "%s", msg);
            return -1;
        }
        n++;
    }
    /* A device that is there but no device node never becomes one (a
     * device not there yet is waited for at run time). */
    if (c->source == CFG_SOURCE_V4L2 && stat(c->device, &st) == 0 && !S_ISCHR(st.st_mode)) {
        origin_of(c, CFG_KEY_device, where, sizeof(where));
        errf(err, err_size, where, 0, "device: %s is %s, not a device node: give the camera's "
             "/dev/video node or its /dev/v4l/by-id link (v4l2-ctl --list-devices lists them)",
             c->device, S_ISDIR(st.st_mode) ? "a directory" : S_ISREG(st.st_mode) ? "a regular file"
                                                                                 : "a special file");
        return -1;
    }
    if (cfg_control_path(c, path, sizeof(path))) {
        origin_of(c, CFG_KEY_control_socket, where, sizeof(where));
        len = strlen(path);
        if (len >= sizeof(((struct sockaddr_un *)0)->sun_path)) {
            errf(err, err_size, where, 0, "control_socket: %s is %zu bytes, longer than the %zu "
                 "a Unix socket's path can hold; give a shorter path (e.g. "
                 "/run/rectcald/control) or none", path, len,
                 sizeof(((struct sockaddr_un *)0)->sun_path) - 1);
            return -1;
        }
        dir_of(path, dir, sizeof(dir));
        e = dir_unwritable(dir);
        if (e) {
            snprintf(what, sizeof(what), "%s: control_socket: the socket cannot be created in",
                     where);
            if (dir_problem(at_start, what, e, dir, path, "rectcald.service's RuntimeDirectory= "
                            "makes /run/rectcald when it starts", msg, sizeof(msg), warn,
                            sizeof(warn)) != 0) {
                snprintf(err, err_size, "%s", msg);
                return -1;
            }
            n++;
        }
    }
    if (n)
        snprintf(err, err_size, "%s", warn);
    return n;
}

static void print_value(const cfg_t *c, const key_desc_t *d, FILE *out)
{
    const char *field = (const char *)c + d->offset;
    int iv;
    double dv;
    switch (d->kind) {
    case KIND_STR:
        fputs(field[0] || !d->zero_word ? field : d->zero_word, out);
        break;
    case KIND_INT:
        iv = *(const int *)(const void *)field;
        if (iv == 0 && d->zero_word)
            fputs(d->zero_word, out);
        else
            fprintf(out, "%d", iv);
        break;
    case KIND_DBL:
    case KIND_ASPECT: /* printed as its number, which reads back the same */
        dv = *(const double *)(const void *)field;
        if (dv == 0 && d->zero_word)
            fputs(d->zero_word, out);
        else
            fprintf(out, "%.17g", dv);
        break;
    case KIND_BOOL:
        fputs(*(const int *)(const void *)field ? "yes" : "no", out);
        break;
    case KIND_ENUM:
        fputs(cfg_choice_name((cfg_key_t)(d - keys), *(const int *)(const void *)field), out);
        break;
    }
}

void cfg_print(const cfg_t *c, FILE *out)
{
    char where[CFG_STR_MAX + 32];
    int i;
    fprintf(out, "# rectcald configuration (rectcald --print-config)\n");
    for (i = 0; i < CFG_KEY_COUNT; i++) {
        fprintf(out, "\n# %s\n", keys[i].doc);
        if (c->origin[i]) {
            origin_of(c, (cfg_key_t)i, where, sizeof(where));
            fprintf(out, "# (set by %s; default %s)\n", where, keys[i].def);
        }
        /* a recording beside another source is not played: written
         * commented out, so that the file means what these settings do */
        if (i == CFG_KEY_replay && c->replay[0] && c->source != CFG_SOURCE_REPLAY)
            fprintf(out, "# (ignored: source is %s; set source = replay to play it)\n# ",
                    cfg_choice_name(CFG_KEY_source, c->source));
        fprintf(out, "%s = ", keys[i].name);
        print_value(c, &keys[i], out);
        fputc('\n', out);
    }
}

int cfg_control_path(const cfg_t *c, char *buf, size_t size)
{
    const char *rt;
    if (strcmp(c->control_socket, "auto") != 0) {
        snprintf(buf, size, "%s", c->control_socket);
        return buf[0] != '\0';
    }
    rt = getenv("RUNTIME_DIRECTORY");
    if (!rt || !*rt)
        return 0;
    snprintf(buf, size, "%.*s/control", (int)strcspn(rt, ":"), rt);
    return 1;
}
