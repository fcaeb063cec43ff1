/*
 * cli.c: shared helpers of the rectcal subcommands (cli.h).
 */
#include "cli.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "obs.h"
#include "result_json.h"
#include "tool_exit.h"

static int answer_error(const cli_cmd_t *cmd, const char *status, const char *message,
                        const char *file, int line, int exit_code)
{
    json_writer_t w;
    json_init(&w, stdout, 1);
    if (cmd->format && strcmp(cmd->format, RESULT_JSON_FORMAT) == 0) {
        result_json_write_error(&w, status, message, file, line);
    } else {
        json_begin_object(&w);
        if (cmd->format)
            json_kv_str(&w, "format", cmd->format);
        json_kv_str(&w, "status", status);
        json_kv_str(&w, "message", message);
        if (file)
            json_kv_str(&w, "file", file);
        if (line > 0)
            json_kv_int(&w, "line", line);
        json_end_object(&w);
    }
    return cli_finish(&w, exit_code);
}

int cli_usage_error(const cli_cmd_t *cmd, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof(msg), fmt, ap);
    va_end(ap);
    fprintf(stderr, "rectcal %s: %s\n(run rectcal %s --help)\n", cmd->name, msg, cmd->name);
    answer_error(cmd, "usage", msg, NULL, 0, EXIT_USAGE);
    return EXIT_USAGE;
}

int cli_error(const cli_cmd_t *cmd, const char *status, const char *message, const char *file,
              int line, int exit_code)
{
    fprintf(stderr, "rectcal %s: %s\n", cmd->name, message);
    return answer_error(cmd, status, message, file, line, exit_code);
}

int cli_finish(json_writer_t *w, int exit_code)
{
    if (json_finish(w) != 0) {
        fprintf(stderr, "rectcal: cannot write to stdout\n");
        return exit_code == EXIT_OK ? EXIT_USAGE : exit_code;
    }
    return exit_code;
}

int cli_parse_double(const char *s, double *out)
{
    return s && obs_parse_number(s, out);
}

int cli_parse_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    long v;
    const char *p = s;
    if (!s || !*s)
        return 0;
    if (*p == '-' || *p == '+')
        p++;
    if (!*p)
        return 0;
    for (; *p; p++)
        if (*p < '0' || *p > '9')
            return 0;
    v = strtol(s, &end, 10);
    if (*end || v < lo || v > hi)
        return 0;
    *out = v;
    return 1;
}

int cli_parse_pair(const char *s, double out[2])
{
    char buf[128];
    char *comma;
    if (!s || strlen(s) >= sizeof(buf))
        return 0;
    strcpy(buf, s);
    comma = strchr(buf, ',');
    if (!comma || strchr(comma + 1, ','))
        return 0;
    *comma = '\0';
    return cli_parse_double(buf, &out[0]) && cli_parse_double(comma + 1, &out[1]);
}

const char *cli_value(int argc, char **argv, int *i)
{
    if (*i + 1 >= argc)
        return NULL;
    return argv[++*i];
}
