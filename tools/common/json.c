/*
 * json.c: a streaming JSON writer and a strict JSON reader (json.h).
 *
 * The reader follows RFC 8259: no comments, no trailing commas, no NaN or
 * Infinity, numbers in the JSON grammar only (checked before strtod, which
 * runs in the C locale: the tools never call setlocale). Nesting is capped
 * so hostile input cannot exhaust the stack.
 */
#include "json.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

/* ---- writer ------------------------------------------------------------ */

void json_init(json_writer_t *w, FILE *out, int pretty)
{
    memset(w, 0, sizeof(*w));
    w->out = out;
    w->pretty = pretty;
    w->first[0] = 1;
}

static void indent(json_writer_t *w)
{
    int i;
    if (!w->pretty)
        return;
    fputc('\n', w->out);
    for (i = 0; i < w->depth; i++)
        fputs("  ", w->out);
}

/* Separator before a value: a comma unless first at this depth; nothing
 * when the value follows its key. */
static void before_value(json_writer_t *w)
{
    if (w->after_key) {
        w->after_key = 0;
        return;
    }
    if (w->depth > 0) {
        if (!w->first[w->depth])
            fputc(',', w->out);
        indent(w);
    }
    w->first[w->depth] = 0;
}

static void open_(json_writer_t *w, int c)
{
    before_value(w);
    fputc(c, w->out);
    if (w->depth < JSON_MAX_DEPTH - 1)
        w->depth++;
    w->first[w->depth] = 1;
}

static void close_(json_writer_t *w, int c)
{
    int empty = w->first[w->depth];
    if (w->depth > 0)
        w->depth--;
    if (!empty)
        indent(w);
    fputc(c, w->out);
}

void json_begin_object(json_writer_t *w) { open_(w, '{'); }
void json_end_object(json_writer_t *w) { close_(w, '}'); }
void json_begin_array(json_writer_t *w) { open_(w, '['); }
void json_end_array(json_writer_t *w) { close_(w, ']'); }

static void put_string(FILE *out, const char *s)
{
    const unsigned char *p = (const unsigned char *)(s ? s : "");
    fputc('"', out);
    for (; *p; p++) {
        switch (*p) {
        case '"': fputs("\\\"", out); break;
        case '\\': fputs("\\\\", out); break;
        case '\n': fputs("\\n", out); break;
        case '\r': fputs("\\r", out); break;
        case '\t': fputs("\\t", out); break;
        default:
            if (*p < 0x20)
                fprintf(out, "\\u%04x", *p);
            else
                fputc(*p, out);
        }
    }
    fputc('"', out);
}

void json_key(json_writer_t *w, const char *key)
{
    before_value(w);
    put_string(w->out, key);
    fputs(w->pretty ? ": " : ":", w->out);
    w->after_key = 1;
}

void json_str(json_writer_t *w, const char *s)
{
    before_value(w);
    put_string(w->out, s);
}

void json_int(json_writer_t *w, long long v)
{
    before_value(w);
    fprintf(w->out, "%lld", v);
}

void json_bool(json_writer_t *w, int v)
{
    before_value(w);
    fputs(v ? "true" : "false", w->out);
}

void json_null(json_writer_t *w)
{
    before_value(w);
    fputs("null", w->out);
}

void json_double(json_writer_t *w, double v)
{
    before_value(w);
    if (isfinite(v))
        fprintf(w->out, "%.17g", v);
    else
        fputs("null", w->out);
}

void json_kv_str(json_writer_t *w, const char *key, const char *s)
{
    json_key(w, key);
    json_str(w, s);
}

void json_kv_int(json_writer_t *w, const char *key, long long v)
{
    json_key(w, key);
    json_int(w, v);
}

void json_kv_bool(json_writer_t *w, const char *key, int v)
{
    json_key(w, key);
    json_bool(w, v);
}

void json_kv_num(json_writer_t *w, const char *key, double v)
{
    if (!isfinite(v))
        return;
    json_key(w, key);
    json_double(w, v);
}

int json_all_finite(const double *v, int n)
{
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

void json_kv_nums(json_writer_t *w, const char *key, const double *v, int n)
{
    int i;
    if (!json_all_finite(v, n))
        return;
    json_key(w, key);
    json_begin_array(w);
    for (i = 0; i < n; i++)
        json_double(w, v[i]);
    json_end_array(w);
}

void json_end_line(json_writer_t *w)
{
    fputc('\n', w->out);
}

int json_finish(json_writer_t *w)
{
    fputc('\n', w->out);
    if (fflush(w->out) != 0 || ferror(w->out))
        return -1;
    return 0;
}

/* ---- reader ------------------------------------------------------------ */

#define JSON_MAX_NESTING 64

typedef struct {
    const char *p, *end;
    int line;
    char *err;
    size_t err_size;
    int failed;
} parser_t;

static void perr(parser_t *ps, const char *fmt, ...)
{
    va_list ap;
    int n;
    if (ps->failed)
        return;
    ps->failed = 1;
    if (!ps->err || ps->err_size == 0)
        return;
    n = snprintf(ps->err, ps->err_size, "line %d: ", ps->line);
    if (n < 0 || (size_t)n >= ps->err_size)
        return;
    va_start(ap, fmt);
    vsnprintf(ps->err + n, ps->err_size - (size_t)n, fmt, ap);
    va_end(ap);
}

static void skip_ws(parser_t *ps)
{
    while (ps->p < ps->end) {
        char c = *ps->p;
        if (c == '\n')
            ps->line++;
        else if (c != ' ' && c != '\t' && c != '\r')
            break;
        ps->p++;
    }
}

static json_value_t *new_value(parser_t *ps, json_type_t t)
{
    json_value_t *v = calloc(1, sizeof(*v));
    if (!v) {
        perr(ps, "out of memory");
        return NULL;
    }
    v->type = t;
    v->line = ps->line;
    return v;
}

static int literal(parser_t *ps, const char *word)
{
    size_t n = strlen(word);
    if ((size_t)(ps->end - ps->p) >= n && memcmp(ps->p, word, n) == 0) {
        ps->p += n;
        return 1;
    }
    return 0;
}

static void put_utf8(char **o, unsigned cp)
{
    char *q = *o;
    if (cp < 0x80) {
        *q++ = (char)cp;
    } else if (cp < 0x800) {
        *q++ = (char)(0xC0 | (cp >> 6));
        *q++ = (char)(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
        *q++ = (char)(0xE0 | (cp >> 12));
        *q++ = (char)(0x80 | ((cp >> 6) & 0x3F));
        *q++ = (char)(0x80 | (cp & 0x3F));
    } else {
        *q++ = (char)(0xF0 | (cp >> 18));
        *q++ = (char)(0x80 | ((cp >> 12) & 0x3F));
        *q++ = (char)(0x80 | ((cp >> 6) & 0x3F));
        *q++ = (char)(0x80 | (cp & 0x3F));
    }
    *o = q;
}

static int hex4(parser_t *ps, unsigned *out)
{
    unsigned v = 0;
    int i;
    if (ps->end - ps->p < 4)
        return 0;
    for (i = 0; i < 4; i++) {
        char c = ps->p[i];
        v <<= 4;
        if (c >= '0' && c <= '9')
            v |= (unsigned)(c - '0');
        else if (c >= 'a' && c <= 'f')
            v |= (unsigned)(c - 'a' + 10);
        else if (c >= 'A' && c <= 'F')
            v |= (unsigned)(c - 'A' + 10);
        else
            return 0;
    }
    ps->p += 4;
    *out = v;
    return 1;
}

/* Parses a string starting at the opening quote into a new heap buffer. */
static char *parse_string(parser_t *ps)
{
    const char *start = ++ps->p;
    char *buf, *o;
    /* The decoded string is never longer than its source. */
    while (ps->p < ps->end && *ps->p != '"') {
        if (*ps->p == '\\')
            ps->p++;
        ps->p++;
    }
    if (ps->p >= ps->end) {
        perr(ps, "unterminated string");
        return NULL;
    }
    buf = malloc((size_t)(ps->p - start) + 1);
    if (!buf) {
        perr(ps, "out of memory");
        return NULL;
    }
    ps->p = start;
    o = buf;
    while (*ps->p != '"') {
        unsigned char c = (unsigned char)*ps->p++;
        if (c < 0x20) {
            perr(ps, "control character in string");
            free(buf);
            return NULL;
        }
        if (c != '\\') {
            *o++ = (char)c;
            continue;
        }
        c = (unsigned char)*ps->p++;
        switch (c) {
        case '"': *o++ = '"'; break;
        case '\\': *o++ = '\\'; break;
        case '/': *o++ = '/'; break;
        case 'b': *o++ = '\b'; break;
        case 'f': *o++ = '\f'; break;
        case 'n': *o++ = '\n'; break;
        case 'r': *o++ = '\r'; break;
        case 't': *o++ = '\t'; break;
        case 'u': {
            unsigned cp;
            if (!hex4(ps, &cp) || cp == 0) {
                perr(ps, "bad \\u escape");
                free(buf);
                return NULL;
            }
            /* Surrogates are kept as they come (3 bytes each): we never need them. */
            put_utf8(&o, cp);
            break;
        }
        default:
            perr(ps, "bad escape \\%c", c);
            free(buf);
            return NULL;
        }
    }
    ps->p++;
    *o = '\0';
    return buf;
}

/* A number in the JSON grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)? */
static int parse_number(parser_t *ps, double *out)
{
    const char *s = ps->p, *q = s;
    char tmp[64];
    size_t n;
    char *endp;
    if (q < ps->end && *q == '-')
        q++;
    if (q < ps->end && *q == '0')
        q++;
    else if (q < ps->end && *q >= '1' && *q <= '9')
        while (q < ps->end && isdigit((unsigned char)*q))
            q++;
    else
        return 0;
    if (q < ps->end && *q == '.') {
        q++;
        if (!(q < ps->end && isdigit((unsigned char)*q)))
            return 0;
        while (q < ps->end && isdigit((unsigned char)*q))
            q++;
    }
    if (q < ps->end && (*q == 'e' || *q == 'E')) {
        q++;
        if (q < ps->end && (*q == '+' || *q == '-'))
            q++;
        if (!(q < ps->end && isdigit((unsigned char)*q)))
            return 0;
        while (q < ps->end && isdigit((unsigned char)*q))
            q++;
    }
    n = (size_t)(q - s);
    if (n >= sizeof(tmp))
        return 0;
    memcpy(tmp, s, n);
    tmp[n] = '\0';
    errno = 0;
    *out = strtod(tmp, &endp);
    if (*endp != '\0' || !isfinite(*out))
        return 0;
    ps->p = q;
    return 1;
}

static json_value_t *parse_value(parser_t *ps, int depth);

static json_value_t *parse_container(parser_t *ps, int depth, int is_object)
{
    json_value_t *v = new_value(ps, is_object ? JSON_OBJECT : JSON_ARRAY), **tail;
    char close = is_object ? '}' : ']';
    if (!v)
        return NULL;
    tail = &v->child;
    ps->p++;
    skip_ws(ps);
    if (ps->p < ps->end && *ps->p == close) {
        ps->p++;
        return v;
    }
    for (;;) {
        char *key = NULL;
        json_value_t *m;
        skip_ws(ps);
        if (is_object) {
            if (ps->p >= ps->end || *ps->p != '"') {
                perr(ps, "expected a string key");
                goto fail;
            }
            key = parse_string(ps);
            if (!key)
                goto fail;
            skip_ws(ps);
            if (ps->p >= ps->end || *ps->p != ':') {
                free(key);
                perr(ps, "expected ':' after key");
                goto fail;
            }
            ps->p++;
        }
        m = parse_value(ps, depth + 1);
        if (!m) {
            free(key);
            goto fail;
        }
        m->key = key;
        *tail = m;
        tail = &m->next;
        v->count++;
        skip_ws(ps);
        if (ps->p < ps->end && *ps->p == ',') {
            ps->p++;
            continue;
        }
        if (ps->p < ps->end && *ps->p == close) {
            ps->p++;
            return v;
        }
        perr(ps, "expected ',' or '%c'", close);
        goto fail;
    }
fail:
    json_free(v);
    return NULL;
}

static json_value_t *parse_value(parser_t *ps, int depth)
{
    json_value_t *v;
    if (depth > JSON_MAX_NESTING) {
        perr(ps, "nesting deeper than %d", JSON_MAX_NESTING);
        return NULL;
    }
    skip_ws(ps);
    if (ps->p >= ps->end) {
        perr(ps, "unexpected end of input");
        return NULL;
    }
    switch (*ps->p) {
    case '{':
        return parse_container(ps, depth, 1);
    case '[':
        return parse_container(ps, depth, 0);
    case '"':
        v = new_value(ps, JSON_STRING);
        if (v && !(v->string = parse_string(ps))) {
            free(v);
            return NULL;
        }
        return v;
    case 't':
    case 'f':
        v = new_value(ps, JSON_BOOL);
        if (!v)
            return NULL;
        if (literal(ps, "true"))
            v->number = 1;
        else if (!literal(ps, "false")) {
            free(v);
            perr(ps, "unexpected token");
            return NULL;
        }
        return v;
    case 'n':
        if (!literal(ps, "null")) {
            perr(ps, "unexpected token");
            return NULL;
        }
        return new_value(ps, JSON_NULL);
    default:
        v = new_value(ps, JSON_NUMBER);
        if (v && !parse_number(ps, &v->number)) {
            free(v);
            perr(ps, "bad number or unexpected token");
            return NULL;
        }
        return v;
    }
}

json_value_t *json_parse(const char *text, size_t len, char *err, size_t err_size)
{
    parser_t ps;
    json_value_t *v;
    memset(&ps, 0, sizeof(ps));
    ps.p = text;
    ps.end = text + len;
    ps.line = 1;
    ps.err = err;
    ps.err_size = err_size;
    if (err && err_size)
        err[0] = '\0';
    v = parse_value(&ps, 0);
    if (!v)
        return NULL;
    skip_ws(&ps);
    if (ps.p != ps.end) {
        perr(&ps, "trailing characters after the document");
        json_free(v);
        return NULL;
    }
    return v;
}

json_value_t *json_parse_file(const char *path, char *err, size_t err_size)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t len = 0, cap = 0;
    json_value_t *v;
    if (!f) {
        snprintf(err, err_size, "cannot open: %s", strerror(errno));
        return NULL;
    }
    for (;;) {
        size_t got;
        if (len + 4096 > cap) {
            char *nb;
            cap = cap ? 2 * cap : 8192;
            nb = realloc(buf, cap);
            if (!nb) {
                free(buf);
                fclose(f);
                snprintf(err, err_size, "out of memory");
                return NULL;
            }
            buf = nb;
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0)
            break;
    }
    if (ferror(f)) {
        int e = errno;
        if (e == EISDIR)
            snprintf(err, err_size, "is a directory; give the path of a JSON file");
        else
            snprintf(err, err_size, "read error: %s", strerror(e));
        free(buf);
        fclose(f);
        return NULL;
    }
    fclose(f);
    v = json_parse(buf ? buf : "", len, err, err_size);
    free(buf);
    return v;
}

void json_free(json_value_t *v)
{
    while (v) {
        json_value_t *next = v->next;
        json_free(v->child);
        free(v->string);
        free(v->key);
        free(v);
        v = next;
    }
}

const json_value_t *json_get(const json_value_t *obj, const char *key)
{
    const json_value_t *m;
    if (!obj || obj->type != JSON_OBJECT)
        return NULL;
    for (m = obj->child; m; m = m->next)
        if (m->key && strcmp(m->key, key) == 0)
            return m;
    return NULL;
}

const json_value_t *json_at(const json_value_t *arr, int i)
{
    const json_value_t *m;
    if (!arr || (arr->type != JSON_ARRAY && arr->type != JSON_OBJECT) || i < 0)
        return NULL;
    for (m = arr->child; m && i > 0; m = m->next)
        i--;
    return m;
}
