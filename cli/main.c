/* The `voxphantom` command: dispatches to the subcommand named by argv[1]. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_cli.h"
#include "vp_openmp.h"

/* core/vp_openmp.h: idle OpenMP threads sleep on a shared machine, unless the user says otherwise
 * (every subcommand: libgomp reads the policy before main) */
VP_OPENMP_PASSIVE_DEFAULT

#define VP_COMMAND(name) extern const vp_cmd vp_cmd_##name;
#include "vp_commands.def"
#undef VP_COMMAND

static const vp_cmd *const commands[] = {
#define VP_COMMAND(name) &vp_cmd_##name,
#include "vp_commands.def"
#undef VP_COMMAND
    NULL /* keeps the array non-empty while commands are added */
};
static const int n_commands = (int)(sizeof commands / sizeof commands[0]) - 1;

static void print_usage(FILE *fp)
{
    fprintf(fp, "usage: voxphantom COMMAND [options]   (voxphantom help COMMAND for its options)\n\n"
                "Anatomy to numbers: tissue label volumes, closed tissue surfaces, voxel phantoms and\n"
                "a multigrid finite-difference tDCS solver. Lengths in mm, fields in SI units, RAS+ axes.\n\n"
                "commands:\n");
    for (int i = 0; i < n_commands; i++) fprintf(fp, "  %-14s %s\n", commands[i]->name, commands[i]->summary);
}

static const vp_cmd *find_command(const char *name)
{
    for (int i = 0; i < n_commands; i++)
        if (strcmp(name, commands[i]->name) == 0) return commands[i];
    return NULL;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        print_usage(stderr);
        return 2;
    }
    if (strcmp(argv[1], "help") == 0 && argc > 2) {
        /* `voxphantom help CMD` is `voxphantom CMD --help` */
        const vp_cmd *c = find_command(argv[2]);
        if (!c) {
            fprintf(stderr, "voxphantom: unknown command '%s' (voxphantom --help lists them)\n", argv[2]);
            return 2;
        }
        vp_cmd_print_help(c, stdout);
        return 0;
    }
    if (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "help") == 0) {
        print_usage(stdout);
        return 0;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("voxphantom %s\n", VP_VERSION);
        return 0;
    }
    const vp_cmd *c = find_command(argv[1]);
    if (c) {
        vp_opts o;
        int r = vp_opts_parse(c, argc - 1, argv + 1, &o);
        if (r == 0) r = c->run(c, &o);
        else r = r > 0 ? 0 : 2;
        vp_opts_free(&o);
        return r;
    }
    fprintf(stderr, "voxphantom: unknown command '%s' (voxphantom --help lists them)\n", argv[1]);
    return 2;
}
