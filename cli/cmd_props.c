/* `voxphantom props`: tissue dielectric properties from the Gabriel 1996 Cole-Cole model at one
 * frequency or over a log-spaced sweep, for named tissues or every row of a tissue table. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_cli.h"
#include "vp_dielectric.h"
#include "vp_labels_io.h"
#include "vp_log.h"

static const vp_opt_def opts[] = {
    {"tissue", 0, "NAME", "Gabriel tissue name or alias (repeatable), e.g. muscle, grey_matter"},
    {"freq", 'f', "F", "frequency with unit, e.g. 900MHz, 1kHz (plain numbers are Hz)"},
    {"sweep", 0, "A:B:N", "N log-spaced frequencies from A to B instead of --freq, e.g. 10Hz:100GHz:50"},
    {"tissues", 'T', "TSV", "every row of a tissue table (its gabriel column), e.g. data/tissues_table51.tsv"},
    {"list", 'l', NULL, "list the Gabriel tissues and their aliases"},
    {"json", 0, NULL, "print JSON"},
    {"csv", 0, NULL, "print CSV"},
    VP_OPT_DEPRECATED(NULL, 't', "tissue"),
    VP_OPT_DEPRECATED("table", 0, "tissues"),
    VP_OPT_END};

typedef struct {
    int id; /* tissue-table id, or -1 */
    const char *label;
    const vp_dielectric_params *p;
} target;

static int list_tissues(const vp_dielectric_table *d, int json, int csv)
{
    if (json) {
        cJSON *arr = cJSON_CreateArray();
        for (int i = 0; i < d->n; i++) {
            const vp_dielectric_params *p = &d->rows[i];
            cJSON *o = cJSON_CreateObject();
            cJSON_AddStringToObject(o, "name", p->name);
            cJSON_AddStringToObject(o, "aliases", p->aliases);
            cJSON_AddNumberToObject(o, "ef", p->ef);
            double *v[3] = {(double *)p->del, (double *)p->tau, (double *)p->alf};
            const char *key[3] = {"del", "tau_s", "alf"};
            for (int k = 0; k < 3; k++) cJSON_AddItemToObject(o, key[k], cJSON_CreateDoubleArray(v[k], 4));
            cJSON_AddNumberToObject(o, "sig_S_per_m", p->sig);
            cJSON_AddItemToArray(arr, o);
        }
        char *s = cJSON_Print(arr);
        puts(s);
        free(s);
        cJSON_Delete(arr);
        return 0;
    }
    if (csv) puts("name,aliases");
    for (int i = 0; i < d->n; i++) {
        const char *a = d->rows[i].aliases;
        if (csv) printf("%s,\"%s\"\n", d->rows[i].name, a);
        else printf("%-22s %s\n", d->rows[i].name, a);
    }
    return 0;
}

/* "A:B:N" -> N log-spaced frequencies (Hz). */
static vp_status parse_sweep(const char *s, double **freqs, int *n)
{
    char buf[128];
    snprintf(buf, sizeof buf, "%s", s);
    char *c1 = strchr(buf, ':'), *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
    if (!c2) return vp_error_set(VP_ERR_ARG, "--sweep: '%s' is not A:B:N", s);
    *c1 = *c2 = '\0';
    double a, b;
    vp_status st;
    if ((st = vp_parse_quantity(buf, "Hz", "--sweep", &a)) || (st = vp_parse_quantity(c1 + 1, "Hz", "--sweep", &b)))
        return st;
    char *end;
    long k = strtol(c2 + 1, &end, 10);
    if (*end || k < 2 || k > 100000) return vp_error_set(VP_ERR_ARG, "--sweep: N '%s' must be 2..100000", c2 + 1);
    if ((st = vp_dielectric_check_freq(a)) || (st = vp_dielectric_check_freq(b))) return st;
    if (b <= a) return vp_error_set(VP_ERR_ARG, "--sweep: B must be above A");
    *freqs = malloc((size_t)k * sizeof **freqs);
    if (!*freqs) return vp_error_set(VP_ERR_MEM, "out of memory");
    for (long i = 0; i < k; i++) (*freqs)[i] = a * pow(b / a, (double)i / (double)(k - 1));
    (*freqs)[k - 1] = b; /* exactly the end point, which rounding might push past the range */
    *n = (int)k;
    return VP_OK;
}

static int print_props(const vp_cmd *cmd, const target *tg, int nt, const double *freqs, int nf, int json, int csv)
{
    cJSON *arr = json ? cJSON_CreateArray() : NULL;
    int with_id = tg[0].id >= 0;
    if (csv) printf("%stissue,gabriel,frequency_Hz,eps_r,sigma_S_per_m\n", with_id ? "id," : "");
    else if (!json)
        printf("%s%-22s %-22s %14s %12s %14s\n", with_id ? "   id " : "", "tissue", "gabriel", "frequency_Hz", "eps_r",
               "sigma_S_per_m");
    for (int t = 0; t < nt; t++)
        for (int i = 0; i < nf; i++) {
            double e = NAN, s = NAN;
            if (tg[t].p && vp_dielectric_eval(tg[t].p, freqs[i], &e, &s)) {
                cJSON_Delete(arr);
                return vp_cli_fail(cmd);
            }
            if (json) {
                cJSON *o = cJSON_CreateObject();
                if (with_id) cJSON_AddNumberToObject(o, "id", tg[t].id);
                cJSON_AddStringToObject(o, "tissue", tg[t].label);
                cJSON_AddStringToObject(o, "gabriel", tg[t].p ? tg[t].p->name : "-");
                cJSON_AddNumberToObject(o, "frequency_Hz", freqs[i]);
                if (tg[t].p) {
                    cJSON_AddNumberToObject(o, "eps_r", e);
                    cJSON_AddNumberToObject(o, "sigma_S_per_m", s);
                } else {
                    cJSON_AddNullToObject(o, "eps_r");
                    cJSON_AddNullToObject(o, "sigma_S_per_m");
                }
                cJSON_AddItemToArray(arr, o);
            } else if (csv) {
                if (with_id) printf("%d,", tg[t].id);
                if (tg[t].p) printf("%s,%s,%.9g,%.9g,%.9g\n", tg[t].label, tg[t].p->name, freqs[i], e, s);
                else printf("%s,-,%.9g,,\n", tg[t].label, freqs[i]);
            } else {
                if (with_id) printf("%5d ", tg[t].id);
                if (tg[t].p) printf("%-22s %-22s %14.6g %12.6g %14.6g\n", tg[t].label, tg[t].p->name, freqs[i], e, s);
                else printf("%-22s %-22s %14.6g %12s %14s\n", tg[t].label, "-", freqs[i], "-", "-");
            }
        }
    if (json) {
        /* One tissue at one frequency prints a single object, as scripts expect. */
        cJSON *out = cJSON_GetArraySize(arr) == 1 ? cJSON_DetachItemFromArray(arr, 0) : arr;
        char *str = cJSON_Print(out);
        puts(str);
        free(str);
        if (out != arr) cJSON_Delete(out);
        cJSON_Delete(arr);
    }
    return 0;
}

static int run(const vp_cmd *cmd, vp_opts *o)
{
    int json = vp_opts_has(o, "json"), csv = vp_opts_has(o, "csv");
    if (json && csv) return vp_cli_usage_error(cmd, "--json and --csv exclude each other");
    if (o->n_pos) return vp_cli_usage_error(cmd, "unexpected argument '%s'", o->pos[0]);
    vp_dielectric_table d;
    if (vp_dielectric_load(NULL, &d)) return vp_cli_fail(cmd);
    int rc = 0;
    double *freqs = NULL;
    target *tg = NULL;
    vp_tissue_table tt;
    vp_tissue_table_init(&tt);
    if (vp_opts_has(o, "list")) {
        rc = list_tissues(&d, json, csv);
        goto done;
    }
    const char *names[256];
    int nn = vp_opts_all(o, "tissue", names, 256);
    const char *table = vp_opts_get(o, "tissues");
    if (!nn && !table) {
        rc = vp_cli_usage_error(cmd, "give --tissue NAME, --tissues TSV or --list");
        goto done;
    }
    int nf = 0;
    if (vp_opts_has(o, "sweep")) {
        if (vp_opts_has(o, "freq")) {
            rc = vp_cli_usage_error(cmd, "--freq and --sweep exclude each other");
            goto done;
        }
        if (parse_sweep(vp_opts_get(o, "sweep"), &freqs, &nf)) goto fail;
    } else {
        const char *f = vp_opts_get(o, "freq");
        if (!f) {
            rc = vp_cli_usage_error(cmd, "give --freq F or --sweep A:B:N");
            goto done;
        }
        freqs = malloc(sizeof *freqs);
        nf = 1;
        if (!freqs || vp_parse_quantity(f, "Hz", "--freq", freqs) || vp_dielectric_check_freq(freqs[0])) goto fail;
    }
    if (table && vp_tissue_table_read_tsv(table, &tt)) goto fail;
    int nt = table ? tt.n : nn;
    tg = calloc((size_t)(nt ? nt : 1), sizeof *tg);
    if (!tg) {
        vp_error_set(VP_ERR_MEM, "out of memory");
        goto fail;
    }
    for (int i = 0; i < nt; i++) {
        const char *key = table ? tt.rows[i].gabriel : names[i];
        tg[i].id = table ? tt.rows[i].id : -1;
        tg[i].label = table ? tt.rows[i].name : names[i];
        tg[i].p = vp_dielectric_find(&d, key);
        /* A table row may have no mapping on purpose (electrode saline): listed without values. */
        if (table && !key[0]) {
            vp_log_warn("%s: tissue %d '%s' has no Gabriel mapping", table, tt.rows[i].id, tt.rows[i].name);
        } else if (!tg[i].p) {
            vp_error_set(VP_ERR_ARG, "%s%s'%s' is not a Gabriel 1996 tissue (props --list shows them)",
                         table ? table : "", table ? ": " : "", key);
            goto fail;
        }
    }
    if (nt == 0) {
        vp_error_set(VP_ERR_ARG, "%s: no tissues in the table", table);
        goto fail;
    }
    rc = print_props(cmd, tg, nt, freqs, nf, json, csv);
    goto done;
fail:
    rc = vp_cli_fail(cmd);
done:
    free(tg);
    free(freqs);
    vp_tissue_table_free(&tt);
    vp_dielectric_free(&d);
    return rc;
}

const vp_cmd vp_cmd_props = {
    "props", "props --tissue NAME --freq F [--json|--csv] | --sweep A:B:N | --tissues TSV | --list",
    "tissue permittivity and conductivity (Gabriel 1996 Cole-Cole model, 10 Hz to 100 GHz)",
    "Relative permittivity eps_r = Re eps and conductivity sigma = -Im(eps) w eps0 in S/m of the 4-term\n"
    "Cole-Cole model of Gabriel, Lau & Gabriel, Phys. Med. Biol. 41 (1996) 2271, with the parameters in\n"
    "data/gabriel1996.tsv. Names match ignoring case, spaces and '_'.\n"
    "  voxphantom props --tissue muscle --freq 900MHz --json\n"
    "  voxphantom props --tissue blood --sweep 10Hz:100GHz:41 --csv\n"
    "  voxphantom props --tissues data/tissues_table51.tsv --freq 1kHz",
    opts, run};
