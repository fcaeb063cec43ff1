/*
 * cli.c: shared helpers of the rectcal subcommands (cli.h): the error
 * answers, strict option values and the argument loop.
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

int cli_parse_seed(const char *s, uint64_t *out)
{
    double d;
    if (!cli_parse_double(s, &d) || d < 0 || d > 9007199254740992.0 ||
        d != (double)(long long)d)
        return 0;
    *out = (uint64_t)d;
    return 1;
}

int cli_scan(const cli_cmd_t *cmd, cli_args_t *a, int argc, char **argv)
{
    char msg[512];
    int i, k, r, only_pos = 0;
    a->n_pos = 0;
    for (i = 1; i < argc; i++) {
        const char *arg = argv[i];
        if (only_pos || arg[0] != '-' || arg[1] == '\0') {
            if (a->n_pos >= a->max_pos)
                return cli_usage_error(cmd, "'%s': %s; usage: %s", arg, a->max_pos_says,
                                       a->synopsis);
            a->pos[a->n_pos++] = arg;
            continue;
        }
        if (strcmp(arg, "--") == 0) {
            only_pos = 1;
            continue;
        }
        if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
            a->help();
            return EXIT_OK;
        }
        for (k = 0; k < a->n_opts; k++)
            if (strcmp(arg, a->opts[k].name) == 0 ||
                (a->opts[k].alias && strcmp(arg, a->opts[k].alias) == 0))
                break;
        if (k < a->n_opts) {
            const char *v = cli_value(argc, argv, &i);
            if (!v || !*v)
                return cli_usage_error(cmd, "%s needs %s", arg, a->opts[k].what);
            *a->opts[k].value = v;
            continue;
        }
        r = a->more ? a->more(a->more_ctx, argc, argv, &i, msg, sizeof(msg)) : 0;
        if (r < 0)
            return cli_usage_error(cmd, "%s", msg);
        if (r == 0)
            return cli_usage_error(cmd, "unknown option '%s'; usage: %s", arg, a->synopsis);
    }
    return -1;
}

int cli_scan_scene_args(const cli_cmd_t *cmd, const char **scene_path, const char **out,
                        const char *out_what, int *seed_given, uint64_t *seed,
                        void (*help)(void), const char *synopsis, int argc, char **argv)
{
    const char *seed_s = NULL;
    const cli_opt_t opts[] = {{"-o", "--output", out, out_what},
                              {"--seed", NULL, &seed_s, "an integer from 0 to 2^53"}};
    cli_args_t args = {opts, 2, NULL, NULL, scene_path, 1, "one scene file only", 0, help,
                       synopsis};
    int rc = cli_scan(cmd, &args, argc, argv);
    if (rc >= 0)
        return rc;
    *seed_given = seed_s != NULL;
    if (seed_s && !cli_parse_seed(seed_s, seed))
        return cli_usage_error(cmd, "--seed needs an integer from 0 to 2^53; got '%s'", seed_s);
    if (!*scene_path)
        return cli_usage_error(cmd, "no scene file given");
    return -1;
}

int cli_load_scene(const cli_cmd_t *cmd, scene_file_t *sf, const char *path)
{
    switch (scene_file_load(sf, path)) {
    case SCENE_FILE_OK: return -1;
    case SCENE_FILE_IO: return cli_error(cmd, "io_error", sf->err, path, 0, EXIT_USAGE);
    default: return cli_error(cmd, "parse_error", sf->err, path, sf->err_line, EXIT_USAGE);
    }
}
