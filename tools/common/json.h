/*
 * json.h: the small JSON writer and reader the tool and the daemon share.
 *
 * Writer: streams to a FILE with correct escaping and commas; numbers are
 * printed with %.17g in the C locale, and a non-finite number is never
 * printed (json_num skips its key, see below), so output never holds NaN.
 *
 * Reader: parses a whole document into a tree allocated on the heap
 * (host-side only), with line numbers for error messages. Enough for the
 * scene file, the config-free JSON we read back in tests, and result files.
 */
#ifndef RECTCAL_JSON_H
#define RECTCAL_JSON_H

#include <stddef.h>
#include <stdio.h>

/* ---- writer ---------------------------------------------------------- */
#define JSON_MAX_DEPTH 32

typedef struct {
    FILE *out;
    int depth;
    int first[JSON_MAX_DEPTH]; /* 1 until the first member at that depth */
    int pretty;                /* 1: newline and indent per member */
    int after_key;             /* a key was written; the value follows */
} json_writer_t;

void json_init(json_writer_t *w, FILE *out, int pretty);
void json_begin_object(json_writer_t *w);
void json_end_object(json_writer_t *w);
void json_begin_array(json_writer_t *w);
void json_end_array(json_writer_t *w);
void json_key(json_writer_t *w, const char *key);
void json_str(json_writer_t *w, const char *s);
void json_int(json_writer_t *w, long long v);
void json_bool(json_writer_t *w, int v);
void json_null(json_writer_t *w);
/* A finite double as %.17g; a non-finite one as null (use the kv form to
 * omit the key instead). */
void json_double(json_writer_t *w, double v);

/* Key-value shorthands. json_kv_num omits the pair when v is not finite. */
void json_kv_str(json_writer_t *w, const char *key, const char *s);
void json_kv_int(json_writer_t *w, const char *key, long long v);
void json_kv_bool(json_writer_t *w, const char *key, int v);
void json_kv_num(json_writer_t *w, const char *key, double v);
/* An array of n finite numbers; omitted when any is not finite. */
void json_kv_nums(json_writer_t *w, const char *key, const double *v, int n);
/* 1 when every one of the n numbers is finite (what the writers above
 * check before writing a number; also for the YAML writers). */
int json_all_finite(const double *v, int n);
/* Ends the document (newline); returns 0, or -1 when the stream failed. */
int json_finish(json_writer_t *w);
/* Ends the document (newline) without flushing: for a writer of
 * atomic_write_file, whose atomic_stream_error must be the first flush
 * after a failed write to learn its errno. */
void json_end_line(json_writer_t *w);

/* ---- reader ---------------------------------------------------------- */
typedef enum { JSON_NULL, JSON_BOOL, JSON_NUMBER, JSON_STRING, JSON_ARRAY, JSON_OBJECT } json_type_t;

typedef struct json_value json_value_t;
struct json_value {
    json_type_t type;
    int line;          /* line of the value in the source, from 1 */
    double number;     /* JSON_NUMBER; also JSON_BOOL (0/1) */
    char *string;      /* JSON_STRING */
    char *key;         /* when a member of an object */
    json_value_t *child; /* first element or member */
    json_value_t *next;  /* next sibling */
    int count;           /* elements or members */
};

/* Parses text (len bytes). On error returns NULL and writes "line N: what"
 * to err. Free with json_free. */
json_value_t *json_parse(const char *text, size_t len, char *err, size_t err_size);
json_value_t *json_parse_file(const char *path, char *err, size_t err_size);
void json_free(json_value_t *v);

/* Member of an object by key, or NULL. */
const json_value_t *json_get(const json_value_t *obj, const char *key);
/* Element i of an array, or NULL. */
const json_value_t *json_at(const json_value_t *arr, int i);

#endif /* RECTCAL_JSON_H */
