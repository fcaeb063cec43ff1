/*
 * cli.h: what the rectcal subcommands share: answering with one JSON
 * object on stdout (errors included) and the matching exit status, and
 * strict parsing of option values (C-locale numbers, as in obs.h).
 */
#ifndef RECTCAL_CLI_H
#define RECTCAL_CLI_H

#include "json.h"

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

#endif /* RECTCAL_CLI_H */
