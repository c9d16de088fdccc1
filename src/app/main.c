/* text2scene: part-aware, text-driven stylization of labeled indoor scenes (Text2Scene, CVPR 2023). */
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "app/app.h"
#include "core/json_alloc.h"

typedef struct command {
    const char *name;
    const char *summary;
    int (*run)(int argc, char **argv);
} command;

static const command commands[] = {
#define T2S_COMMAND(name, summary) {#name, summary, cmd_##name},
#include "app/commands.def"
#undef T2S_COMMAND
};

static void usage(FILE *f)
{
    fprintf(f, "text2scene %s: text-driven indoor scene stylization with part-aware details\n\n", T2S_VERSION);
    fprintf(f, "usage: text2scene <command> [options]   (text2scene <command> --help for details)\n\ncommands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(f, "\nenvironment: T2S_DEVICE=<index|name>  T2S_VALIDATE=1  T2S_PROFILE=1  T2S_CLIP=<dir>  T2S_LOG=info|debug\n"
               "             T2S_VIEWER_DIR=<dir>\n"
               "CLIP weights: --clip DIR, else T2S_CLIP, else ${XDG_DATA_HOME:-~/.local/share}/text2scene/"
               "clip-vit-base-patch32\n");
}

int main(int argc, char **argv)
{
    t2s_json_mark(); /* from here on cJSON allocates through the counting hook (app_json_print) */
    if (argc < 2) { usage(stderr); return EXIT_USAGE; }
    if (app_is_help(argv[1])) { usage(stdout); return EXIT_OK; }
    if (!strcmp(argv[1], "--version")) { printf("text2scene %s\n", T2S_VERSION); return EXIT_OK; }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name)) return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "text2scene: unknown command '%s' (see text2scene --help)\n", argv[1]);
    return EXIT_USAGE;
}
