/*
 * cli.h: what the rectcal subcommands share: answering with one JSON
 * object on stdout (errors included) and the matching exit status, and
 * strict parsing of option values (C-locale numbers, as in obs.h).
 */
#ifndef RECTCAL_CLI_H
#define RECTCAL_CLI_H

#include <stddef.h>
#include <stdint.h>

#include "json.h"
#include "scene_json.h"

/* A subcommand: its name (for messages) and the "format" its JSON answer
 * carries (RESULT_JSON_FORMAT for those that answer with a calibration
 * result, NULL for none). */
typedef struct {
    const char *name;
    const char *format;
} cli_cmd_t;

/* Prints {"format" (when the command has one), "status": "usage", "message"} on stdout, the message
 * and a pointer to --help on stderr; returns EXIT_USAGE. */
int cli_usage_error(const cli_cmd_t *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Prints a tool-level error (status "parse_error", "io_error", ...) with
 * its file and line (NULL / 0: omitted) as JSON on stdout and the message
 * on stderr; returns exit_code. */
int cli_error(const cli_cmd_t *cmd, const char *status, const char *message, const char *file,
              int line, int exit_code);

/* Finishes the JSON on stdout; a failing stdout turns exit 0 into 2. */
int cli_finish(json_writer_t *w, int exit_code);

/* A finite C-locale decimal number (obs_parse_number's grammar). */
int cli_parse_double(const char *s, double *out);
/* A decimal integer in [lo, hi]. */
int cli_parse_int(const char *s, long lo, long hi, long *out);
/* Two numbers "A,B". */
int cli_parse_pair(const char *s, double out[2]);

/* The value of option argv[*i] (the next argument), or NULL with *i unchanged. */
const char *cli_value(int argc, char **argv, int *i);

/* A seed: an integer from 0 to 2^53 (what a JSON number holds exactly). */
int cli_parse_seed(const char *s, uint64_t *out);

/* ---- the argument loop every subcommand shares ------------------------------ */

/* An option that takes a value: its names, where the value goes, and what
 * it is, for the message when it is missing ("-o needs a directory"). */
typedef struct {
    const char *name, *alias; /* "-o", "--output"; alias may be NULL */
    const char **value;       /* the last one given wins */
    const char *what;
} cli_opt_t;

/* A command's further options (its detection or solver options, flags):
 * returns 1 when argv[*i] was one (*i advanced past its value), 0 when it
 * is not, -1 when it is one with a bad or missing value (msg says why). */
typedef int (*cli_more_fn)(void *ctx, int argc, char **argv, int *i, char *msg,
                           size_t msg_size);

typedef struct {
    const cli_opt_t *opts;    /* n_opts options with values */
    int n_opts;
    cli_more_fn more;         /* NULL: none */
    void *more_ctx;
    const char **pos;         /* the positional arguments, room for max_pos */
    int max_pos;
    const char *max_pos_says; /* past max_pos: "one image at a time" */
    int n_pos;                /* out: how many were given */
    void (*help)(void);       /* --help, -h */
    const char *synopsis;     /* "rectcal render SCENE [-o DIR] [--seed N]", for messages */
} cli_args_t;

/*
 * Reads a subcommand's arguments (argv[0] is its name). --help or -h
 * prints the help and returns EXIT_OK; an option of opts or of more takes
 * its value; "-", anything not starting with '-' and everything after
 * "--" is positional. Returns -1 when all is well, else the exit status
 * after the usage error was answered (cli_usage_error): an unknown option,
 * an option without a value or with an empty one, or more positional
 * arguments than max_pos. How many positional arguments a command needs
 * is its own check.
 */
int cli_scan(const cli_cmd_t *cmd, cli_args_t *a, int argc, char **argv);

/*
 * The arguments render and simulate share: SCENE.json, -o OUT (what: "a
 * directory", for the message when its value is missing) and --seed N.
 * Scans them (cli_scan) and checks the seed and that a scene is named.
 * Returns -1 when all is well: *scene_path set, *out set when -o was given
 * (left alone otherwise, so it may hold a default), *seed_given and *seed;
 * else the exit status after the help or the usage error was answered.
 */
int cli_scan_scene_args(const cli_cmd_t *cmd, const char **scene_path, const char **out,
                        const char *out_what, int *seed_given, uint64_t *seed,
                        void (*help)(void), const char *synopsis, int argc, char **argv);

/* Loads a scene file (scene_json.h) for render and simulate: -1 when it
 * loaded, else the exit status after the error (io_error, or parse_error
 * with the line) was answered. */
int cli_load_scene(const cli_cmd_t *cmd, scene_file_t *sf, const char *path);

#endif /* RECTCAL_CLI_H */
