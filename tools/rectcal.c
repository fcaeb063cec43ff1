/*
 * rectcal.c: the rectcal command: dispatches to the subcommands of
 * commands.h. `rectcal` alone or `rectcal help` lists them.
 */
#include <stdio.h>
#include <string.h>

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

int cmd_version(int argc, char **argv)
{
    json_writer_t w;
    (void)argc;
    (void)argv;
    json_init(&w, stdout, 1);
    json_begin_object(&w);
    json_kv_str(&w, "status", "ok");
    json_kv_str(&w, "version", RECTCAL_VERSION_STRING);
    json_end_object(&w);
    return json_finish(&w) == 0 ? EXIT_OK : EXIT_USAGE;
}

int main(int argc, char **argv)
{
    size_t i;
    if (argc < 2 || strcmp(argv[1], "help") == 0 || strcmp(argv[1], "--help") == 0 ||
        strcmp(argv[1], "-h") == 0) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? EXIT_USAGE : EXIT_OK;
    }
    for (i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
        if (strcmp(argv[1], commands[i].name) == 0)
            return commands[i].fn(argc - 1, argv + 1);
    fprintf(stderr, "rectcal: unknown command '%s'\n\n", argv[1]);
    usage(stderr);
    printf("{\"status\": \"usage\", \"message\": \"unknown command; run rectcal help\"}\n");
    return EXIT_USAGE;
}
