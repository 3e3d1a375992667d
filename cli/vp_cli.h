/* The shared option parser and command table of the `voxphantom` command. Each subcommand lives
 * in cli/cmd_NAME.c as a vp_cmd (name, usage, summary, option table, run function); --help for
 * every command is generated from its table, so the help text and the parser never disagree. */
#ifndef VP_CLI_H
#define VP_CLI_H

#include <stddef.h>
#include <stdio.h>

#include "vp_error.h"
#include "vp_units.h"

/* One option of a command. The table is the single source of --help and of the checks: the
 * parser rejects a missing VP_OPT_REQUIRED option, --help prints "(required)" and "(default DEF)"
 * after the help line, and the typed getters fall back to DEF when the option is absent.
 * Short letters keep one meaning across every command: -o --output, -T --tissues (a tissue
 * table), -r --res, -f --freq, -i --images, -n --target-triangles, ... (docs/cli.md lists them). */
typedef struct {
    const char *name;     /* long name without "--", e.g. "res" */
    char short_name;      /* 'o' for -o, or 0 */
    const char *arg;      /* metavariable ("MM") for an option that takes a value; NULL for a flag */
    const char *help;     /* one line; say the unit; the default goes in def */
    const char *def;      /* the default value ("2mA", "1e-8"), or NULL */
    unsigned flags;       /* VP_OPT_REQUIRED */
    const char *alias_of; /* a deprecated spelling: the option it now is (name/short_name: the old one) */
} vp_opt_def;

#define VP_OPT_REQUIRED 1u

#define VP_OPT_END {NULL, 0, NULL, NULL, NULL, 0, NULL}
/* A spelling kept for one release: accepted with a one-line note on stderr, not listed as an
 * option in --help. OLD is the old long name (or NULL), LETTER the old short letter (or 0). */
#define VP_OPT_DEPRECATED(OLD, LETTER, NEW) {OLD, LETTER, NULL, NULL, NULL, 0, NEW}

typedef struct {
    const vp_opt_def *def;
    const char *value; /* NULL for flags */
} vp_opt_hit;

typedef struct {
    const vp_opt_def *defs;
    vp_opt_hit *hits;
    int n_hits;
    char **pos; /* positional arguments in order */
    int n_pos;
} vp_opts;

typedef struct vp_cmd {
    const char *name;
    const char *usage;   /* "phantom sphere|head [options] -o OUT" */
    const char *summary; /* one line for the command list */
    const char *details; /* paragraphs printed after the options in --help, or NULL */
    const vp_opt_def *opts;
    int (*run)(const struct vp_cmd *cmd, vp_opts *o);
} vp_cmd;

/* Every command also accepts -h/--help, -v/--verbose (repeatable), -q/--quiet and --threads N
 * (0..vp_cli_max_threads(); the parser sets OpenMP's thread count, an out-of-range value is a
 * usage error). */
int vp_cli_max_threads(void);

/* Parses argv (argv[0] is the subcommand name). Returns 0 on success, 1 when --help was printed
 * (the caller exits 0), -1 on a usage error (message printed). */
int vp_opts_parse(const vp_cmd *cmd, int argc, char **argv, vp_opts *o);
void vp_opts_free(vp_opts *o);
void vp_cmd_print_help(const vp_cmd *cmd, FILE *fp);
/* The option NAME of cmd's table (not a deprecated spelling), or NULL. */
const vp_opt_def *vp_cmd_find_opt(const vp_cmd *cmd, const char *name);

/* Last value of an option, or NULL when not given. */
const char *vp_opts_get(const vp_opts *o, const char *name);
/* Last value of an option, else its table default (NULL when it has none). */
const char *vp_opts_value(const vp_opts *o, const char *name);
/* 1 when a flag or option was given at least once. */
int vp_opts_has(const vp_opts *o, const char *name);
/* All values of a repeatable option, in order; returns the count (values points into o). */
int vp_opts_all(const vp_opts *o, const char *name, const char **values, int max);

/* Voxel sizes that --res accepts in every command (mm); vp_opts.c says why. */
#define VP_RES_MIN_MM 0.05
#define VP_RES_MAX_MM 50.0

/* Typed getters: when absent, parse the table default, or keep *out when there is none; a
 * malformed value is an error naming the option ("--res: 'abc' is not a number"), and so is one
 * outside the option's range in the bound table of vp_opts.c (--res: VP_RES_MIN_MM..VP_RES_MAX_MM). */
vp_status vp_opts_double(const vp_opts *o, const char *name, double *out);
vp_status vp_opts_int(const vp_opts *o, const char *name, int *out);
/* Comma-separated numbers "85,90,95" into out[0..max); *n receives the count. */
vp_status vp_opts_doubles(const vp_opts *o, const char *name, double *out, int max, int *n);
/* vp_parse_double(s), vp_parse_quantity ("2mA", "900MHz") come from core/vp_units.h. */

/* Prints "voxphantom CMD: MESSAGE" for the last library error and returns the exit code 1. */
int vp_cli_fail(const vp_cmd *cmd);
/* Prints "voxphantom CMD: fmt..." and returns 2 (usage error). */
int vp_cli_usage_error(const vp_cmd *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#endif
