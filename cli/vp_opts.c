/* The one option parser behind every subcommand: GNU-style --name VALUE, --name=VALUE, -x VALUE,
 * flags, repeatable options, and positionals; --help generated from the command's table. */
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_cli.h"
#include "vp_units.h"
#include "vp_log.h"

static const vp_opt_def common_opts[] = {
    {"help", 'h', NULL, "show this help and exit"},
    {"verbose", 'v', NULL, "more output (repeat for debug output)"},
    {"quiet", 'q', NULL, "errors only"},
    {"threads", 0, "N", "threads for the parallel stages (default: all cores; at most 4 per core, 64 at least)"},
    VP_OPT_END,
};

/* The end of a table: VP_OPT_END (a deprecated short letter has no name but an alias_of). */
static int is_end(const vp_opt_def *d) { return !d->name && !d->alias_of; }

static const vp_opt_def *find_def(const vp_opt_def *defs, const char *name, size_t len, char short_name)
{
    for (const vp_opt_def *tabs[2] = {defs, common_opts}, **t = tabs; t < tabs + 2; t++)
        for (const vp_opt_def *d = *t; d && !is_end(d); d++) {
            if (short_name && d->short_name == short_name) return d;
            if (!short_name && d->name && strlen(d->name) == len && strncmp(d->name, name, len) == 0) return d;
        }
    return NULL;
}

const vp_opt_def *vp_cmd_find_opt(const vp_cmd *cmd, const char *name)
{
    for (const vp_opt_def *tabs[2] = {cmd->opts, common_opts}, **t = tabs; t < tabs + 2; t++)
        for (const vp_opt_def *d = *t; d && !is_end(d); d++)
            if (!d->alias_of && strcmp(d->name, name) == 0) return d;
    return NULL;
}

/* "-o/--output" or "--output": how messages name an option. */
static void opt_label(const vp_opt_def *d, char *buf, size_t size)
{
    if (d->short_name) snprintf(buf, size, "-%c/--%s", d->short_name, d->name);
    else snprintf(buf, size, "--%s", d->name);
}

/* "--out" or "-t": a deprecated spelling as the user typed it. */
static void old_label(const vp_opt_def *d, char *buf, size_t size)
{
    if (d->name) snprintf(buf, size, "--%s", d->name);
    else snprintf(buf, size, "-%c", d->short_name);
}

void vp_cmd_print_help(const vp_cmd *cmd, FILE *fp)
{
    fprintf(fp, "usage: voxphantom %s\n\n%s\n\noptions:\n", cmd->usage, cmd->summary);
    for (const vp_opt_def *tabs[2] = {cmd->opts, common_opts}, **t = tabs; t < tabs + 2; t++)
        for (const vp_opt_def *d = *t; d && !is_end(d); d++) {
            if (d->alias_of) continue;
            char left[96];
            int n = 0;
            if (d->short_name) n = snprintf(left, sizeof left, "-%c, ", d->short_name);
            else n = snprintf(left, sizeof left, "    ");
            snprintf(left + n, sizeof left - (size_t)n, "--%s%s%s", d->name, d->arg ? " " : "", d->arg ? d->arg : "");
            fprintf(fp, "  %-30s %s%s", left, d->help, (d->flags & VP_OPT_REQUIRED) ? " (required)" : "");
            if (d->def) fprintf(fp, " (default %s)", d->def);
            fputc('\n', fp);
        }
    int n_old = 0;
    for (const vp_opt_def *d = cmd->opts; d && !is_end(d); d++) {
        if (!d->alias_of) continue;
        char old[64], now[96];
        old_label(d, old, sizeof old);
        opt_label(vp_cmd_find_opt(cmd, d->alias_of), now, sizeof now);
        fprintf(fp, "%s%s (use %s)", n_old++ ? ", " : "\ndeprecated spellings, accepted until the next release: ", old, now);
    }
    if (n_old) fputc('\n', fp);
    if (cmd->details) fprintf(fp, "\n%s\n", cmd->details);
}

/* A deprecated spelling: one note on stderr, then the option it now is. */
static const vp_opt_def *resolve_alias(const vp_cmd *cmd, const vp_opt_def *d)
{
    if (!d->alias_of) return d;
    const vp_opt_def *to = vp_cmd_find_opt(cmd, d->alias_of);
    char old[64], now[96];
    old_label(d, old, sizeof old);
    opt_label(to, now, sizeof now);
    fprintf(stderr, "voxphantom %s: %s is deprecated and goes in the next release; use %s\n", cmd->name, old, now);
    return to;
}

static int add_hit(vp_opts *o, const vp_opt_def *d, const char *value)
{
    vp_opt_hit *h = realloc(o->hits, sizeof *h * (size_t)(o->n_hits + 1));
    if (!h) return -1;
    o->hits = h;
    o->hits[o->n_hits].def = d;
    o->hits[o->n_hits].value = value;
    o->n_hits++;
    return 0;
}

int vp_cli_max_threads(void)
{
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    long cap = 4 * (cores > 0 ? cores : 1);
    return (int)(cap < 64 ? 64 : cap > 4096 ? 4096 : cap);
}

/* --threads N: 0 = all cores; more than vp_cli_max_threads() only adds overhead, and tens of
 * thousands crash the OpenMP runtime (libgomp's team start overflows the stack). */
static int apply_threads(const vp_cmd *cmd, const vp_opts *o)
{
    const char *v = vp_opts_get(o, "threads");
    int n = -1, cap = vp_cli_max_threads();
    if (!v) {
        /* OMP_NUM_THREADS=100000 crashes libgomp at the first parallel region (its per-thread
         * team data on the stack): the same bound applies to the environment */
        if (omp_get_max_threads() <= cap) return 0;
        fprintf(stderr, "voxphantom %s: OMP_NUM_THREADS asks for %d threads; at most %d (4 per core, 64 at least)\n",
                cmd->name, omp_get_max_threads(), cap);
        return -1;
    }
    if (vp_opts_int(o, "threads", &n) || n < 0 || n > cap) {
        fprintf(stderr, "voxphantom %s: --threads '%s' must be a whole number from 0 (all cores) to %d (4 per core, "
                        "64 at least) (see voxphantom %s --help)\n",
                cmd->name, v, cap, cmd->name);
        return -1;
    }
    if (n > 0) omp_set_num_threads(n);
    return 0;
}

int vp_opts_parse(const vp_cmd *cmd, int argc, char **argv, vp_opts *o)
{
    memset(o, 0, sizeof *o);
    o->defs = cmd->opts;
    o->pos = calloc((size_t)argc + 1, sizeof(char *));
    if (!o->pos) return -1;
    int only_pos = 0;
    for (int i = 1; i < argc; i++) {
        char *a = argv[i];
        if (only_pos || a[0] != '-' || a[1] == '\0' || (isdigit((unsigned char)a[1]) && a[1] != '\0')) {
            o->pos[o->n_pos++] = a; /* "-5,0,3" style coordinates are values, not options */
            continue;
        }
        if (strcmp(a, "--") == 0) {
            only_pos = 1;
            continue;
        }
        const vp_opt_def *d;
        const char *value = NULL;
        if (a[1] == '-') {
            const char *name = a + 2, *eq = strchr(name, '=');
            size_t len = eq ? (size_t)(eq - name) : strlen(name);
            d = find_def(cmd->opts, name, len, 0);
            if (!d) {
                fprintf(stderr, "voxphantom %s: unknown option '--%.*s' (see voxphantom %s --help)\n", cmd->name,
                        (int)len, name, cmd->name);
                return -1;
            }
            if (eq) {
                if (!d->arg) {
                    fprintf(stderr, "voxphantom %s: option '--%s' takes no value\n", cmd->name, d->name);
                    return -1;
                }
                value = eq + 1;
            }
        } else {
            d = a[2] == '\0' ? find_def(cmd->opts, NULL, 0, a[1]) : NULL;
            if (!d) {
                fprintf(stderr, "voxphantom %s: unknown option '%s' (see voxphantom %s --help)\n", cmd->name, a,
                        cmd->name);
                return -1;
            }
        }
        d = resolve_alias(cmd, d);
        if (d->arg && !value) {
            if (i + 1 >= argc) {
                fprintf(stderr, "voxphantom %s: option '--%s' needs a value (%s)\n", cmd->name, d->name, d->arg);
                return -1;
            }
            value = argv[++i];
        }
        if (strcmp(d->name, "help") == 0) {
            vp_cmd_print_help(cmd, stdout);
            return 1;
        }
        if (add_hit(o, d, value)) return -1;
    }
    for (const vp_opt_def *d = cmd->opts; d && !is_end(d); d++)
        if ((d->flags & VP_OPT_REQUIRED) && !d->alias_of && !vp_opts_has(o, d->name)) {
            char what[96];
            opt_label(d, what, sizeof what);
            fprintf(stderr, "voxphantom %s: %s%s%s is required (see voxphantom %s --help)\n", cmd->name, what,
                    d->arg ? " " : "", d->arg ? d->arg : "", cmd->name);
            return -1;
        }
    int verbose = 0;
    for (int i = 0; i < o->n_hits; i++) verbose += strcmp(o->hits[i].def->name, "verbose") == 0;
    if (vp_opts_has(o, "quiet")) vp_log_set_level(VP_LOG_ERROR);
    else if (verbose) vp_log_set_level(VP_LOG_DEBUG);
    return apply_threads(cmd, o);
}

void vp_opts_free(vp_opts *o)
{
    free(o->hits);
    free(o->pos);
    memset(o, 0, sizeof *o);
}

const char *vp_opts_get(const vp_opts *o, const char *name)
{
    for (int i = o->n_hits - 1; i >= 0; i--)
        if (strcmp(o->hits[i].def->name, name) == 0) return o->hits[i].value;
    return NULL;
}

/* The table default of NAME in the command's table or the common one. */
static const char *table_default(const vp_opts *o, const char *name)
{
    for (const vp_opt_def *d = o->defs; d && !is_end(d); d++)
        if (!d->alias_of && strcmp(d->name, name) == 0) return d->def;
    return NULL;
}

const char *vp_opts_value(const vp_opts *o, const char *name)
{
    const char *v = vp_opts_get(o, name);
    return v ? v : table_default(o, name);
}

int vp_opts_has(const vp_opts *o, const char *name)
{
    for (int i = 0; i < o->n_hits; i++)
        if (strcmp(o->hits[i].def->name, name) == 0) return 1;
    return 0;
}

int vp_opts_all(const vp_opts *o, const char *name, const char **values, int max)
{
    int n = 0;
    for (int i = 0; i < o->n_hits && n < max; i++)
        if (strcmp(o->hits[i].def->name, name) == 0) values[n++] = o->hits[i].value;
    return n;
}

/* Ranges of numeric options, the same for every command that takes them; vp_opts_double and
 * vp_opts_doubles check them. --res: 0.05 mm is finer than any anatomical image (micro-CT; the
 * VHP photographs are 0.33 mm) and 50 mm coarser than any useful body phantom (a head is about
 * 200 mm across), so a value outside is a typo or a unit mistake (metres, micrometres). */
static const struct {
    const char *name;
    double lo, hi;
    const char *unit;
} k_bounds[] = {
    {"res", VP_RES_MIN_MM, VP_RES_MAX_MM, "mm"},
};

static vp_status check_bounds(const char *name, const double *x, int n)
{
    for (size_t b = 0; b < sizeof k_bounds / sizeof k_bounds[0]; b++) {
        if (strcmp(k_bounds[b].name, name) != 0) continue;
        for (int i = 0; i < n; i++)
            if (!(x[i] >= k_bounds[b].lo && x[i] <= k_bounds[b].hi))
                return vp_error_set(VP_ERR_ARG, "--%s %g %s is outside %g..%g %s", name, x[i], k_bounds[b].unit,
                                    k_bounds[b].lo, k_bounds[b].hi, k_bounds[b].unit);
    }
    return VP_OK;
}

vp_status vp_opts_double(const vp_opts *o, const char *name, double *out)
{
    const char *v = vp_opts_value(o, name);
    if (!v) return VP_OK;
    char what[80];
    snprintf(what, sizeof what, "--%s", name);
    vp_status s = vp_parse_double(v, what, out);
    return s ? s : check_bounds(name, out, 1);
}

vp_status vp_opts_int(const vp_opts *o, const char *name, int *out)
{
    const char *v = vp_opts_value(o, name);
    if (!v) return VP_OK;
    char *end;
    long x = strtol(v, &end, 10);
    if (end == v || *end != '\0' || x < -2147483647L || x > 2147483647L)
        return vp_error_set(VP_ERR_ARG, "--%s: '%s' is not a whole number", name, v);
    *out = (int)x;
    return VP_OK;
}

vp_status vp_opts_doubles(const vp_opts *o, const char *name, double *out, int max, int *n)
{
    const char *v = vp_opts_value(o, name);
    if (!v) return VP_OK;
    char what[80];
    snprintf(what, sizeof what, "--%s", name);
    vp_status s = vp_parse_doubles(v, what, out, max, n);
    return s ? s : check_bounds(name, out, *n);
}

/* The message without a leading "NAME: " when NAME is the command's own name: library messages
 * say which stage failed ("resample: voxel size 0 mm ..."), and the command already said it. */
static const char *without_own_prefix(const vp_cmd *cmd, const char *msg)
{
    size_t n = strlen(cmd->name);
    while (strncmp(msg, cmd->name, n) == 0 && msg[n] == ':' && msg[n + 1] == ' ') msg += n + 2;
    return msg;
}

int vp_cli_fail(const vp_cmd *cmd)
{
    fprintf(stderr, "voxphantom %s: %s\n", cmd->name, without_own_prefix(cmd, vp_error_message()));
    return 1;
}

int vp_cli_usage_error(const vp_cmd *cmd, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    fprintf(stderr, "voxphantom %s: %s (see voxphantom %s --help)\n", cmd->name, without_own_prefix(cmd, msg), cmd->name);
    return 2;
}
