/*
 * rectcal.c: the rectcal command: dispatches to the subcommands of
 * commands.h. `rectcal help` lists them; `rectcal` alone or an unknown
 * command is a usage error, answered like every command's: one JSON object
 * on stdout (with the list of commands), the usage on stderr, exit 2.
 */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "json.h"
#include "tool_exit.h"

typedef struct {
    const char *name;
    int (*fn)(int argc, char **argv);
    const char *summary;
} command_t;

#define COMMAND_ENTRY_(name, fn, summary) {#name, fn, summary},
static const command_t commands[] = {RECTCAL_COMMAND_LIST(COMMAND_ENTRY_)};
#undef COMMAND_ENTRY_

static void usage(FILE *out)
{
    size_t i;
    fprintf(out, "usage: rectcal COMMAND [options] ...\n\ncommands:\n");
    for (i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
        fprintf(out, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(out, "\n`rectcal COMMAND --help` describes a command. Every command prints one\n"
                 "JSON object on stdout and its progress on stderr.\n");
}

/* No command, or one that is not in the table: the usage on stderr and,
 * as from every command, one JSON object on stdout ("commands" lists what
 * there is). Returns EXIT_USAGE. */
static int usage_error(const char *message)
{
    json_writer_t w;
    size_t i;
    fprintf(stderr, "rectcal: %s\n\n", message);
    usage(stderr);
    json_init(&w, stdout, 1);
    json_begin_object(&w);
    json_kv_str(&w, "status", "usage");
    json_kv_str(&w, "message", message);
    json_key(&w, "commands");
    json_begin_array(&w);
    for (i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
        json_str(&w, commands[i].name);
    json_end_array(&w);
    json_end_object(&w);
    return cli_finish(&w, EXIT_USAGE);
}

int cmd_version(int argc, char **argv)
{
    static const cli_cmd_t cmd = {"version", NULL};
    json_writer_t w;
    if (argc > 1 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        printf("usage: rectcal version\n\nPrints {\"status\": \"ok\", \"version\": ...}.\n");
        return EXIT_OK;
    }
    if (argc > 1)
        return cli_usage_error(&cmd, "version takes no arguments; got '%s'", argv[1]);
    json_init(&w, stdout, 1);
    json_begin_object(&w);
    json_kv_str(&w, "status", "ok");
    json_kv_str(&w, "version", RECTCAL_VERSION_STRING);
    json_end_object(&w);
    return cli_finish(&w, EXIT_OK);
}

int main(int argc, char **argv)
{
    char message[160];
    size_t i;
    if (argc < 2)
        return usage_error("no command given; run rectcal help for the list");
    if (strcmp(argv[1], "help") == 0 || strcmp(argv[1], "--help") == 0 ||
        strcmp(argv[1], "-h") == 0) {
        usage(stdout);
        return EXIT_OK;
    }
    for (i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
        if (strcmp(argv[1], commands[i].name) == 0)
            return commands[i].fn(argc - 1, argv + 1);
    snprintf(message, sizeof(message), "unknown command '%.60s'; run rectcal help for the list",
             argv[1]);
    return usage_error(message);
}
