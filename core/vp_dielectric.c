/* Gabriel et al. (1996) 4-term Cole-Cole tissue dielectric model: table loading and evaluation.
 * Reference: S. Gabriel, R.W. Lau, C. Gabriel, Phys. Med. Biol. 41 (1996) 2271-2293, eq. (3). */
#include "vp_dielectric.h"

#include <complex.h>
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_data.h"

#define N_COLS 14 /* ef, (del,tau,alf) x 4, sig */

static const char *const k_cols[N_COLS] = {"ef",   "del1", "tau1", "alf1", "del2", "tau2", "alf2",
                                           "del3", "tau3", "alf3", "del4", "tau4", "alf4", "sig"};

static double *param_slot(vp_dielectric_params *p, int c)
{
    if (c == 0) return &p->ef;
    if (c == 13) return &p->sig;
    int n = (c - 1) / 3, k = (c - 1) % 3;
    return k == 0 ? &p->del[n] : k == 1 ? &p->tau[n] : &p->alf[n];
}

/* Lower-case alphanumerics only, so spellings of one name compare equal. */
static void normalise(const char *s, char *out, size_t size)
{
    size_t n = 0;
    for (; *s && n + 1 < size; s++)
        if (isalnum((unsigned char)*s)) out[n++] = (char)tolower((unsigned char)*s);
    out[n] = '\0';
}

static vp_status parse_row(const char *path, int lineno, char *line, vp_dielectric_params *p)
{
    memset(p, 0, sizeof *p);
    char *save = NULL;
    char *tok = strtok_r(line, "\t", &save);
    if (!tok || !*tok) return vp_error_set(VP_ERR_FORMAT, "%s:%d: empty tissue name", path, lineno);
    snprintf(p->name, sizeof p->name, "%s", tok);
    for (int c = 0; c < N_COLS; c++) {
        tok = strtok_r(NULL, "\t", &save);
        if (!tok) return vp_error_set(VP_ERR_FORMAT, "%s:%d: %s: missing column %s", path, lineno, p->name, k_cols[c]);
        char *end;
        errno = 0;
        double v = strtod(tok, &end);
        if (end == tok || *end || errno || !isfinite(v) || v < 0)
            return vp_error_set(VP_ERR_FORMAT, "%s:%d: %s: %s '%s' is not a non-negative number", path, lineno,
                                p->name, k_cols[c], tok);
        *param_slot(p, c) = v;
    }
    for (int n = 0; n < 4; n++)
        if (p->alf[n] >= 1)
            return vp_error_set(VP_ERR_FORMAT, "%s:%d: %s: alf%d must be below 1", path, lineno, p->name, n + 1);
    if (p->ef <= 0) return vp_error_set(VP_ERR_FORMAT, "%s:%d: %s: ef must be positive", path, lineno, p->name);
    tok = strtok_r(NULL, "\t", &save);
    if (tok && strcmp(tok, "-") != 0) snprintf(p->aliases, sizeof p->aliases, "%s", tok);
    return VP_OK;
}

static vp_status load_file(const char *path, vp_dielectric_table *t)
{
    FILE *fp = fopen(path, "r");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    char line[1024];
    int lineno = 0, header = 0, cap = 0;
    vp_status s = VP_OK;
    while (fgets(line, sizeof line, fp)) {
        lineno++;
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0] == '#' || line[0] == '\0') continue;
        if (!header) {
            if (strncmp(line, "name\tef\tdel1", 12) != 0) {
                s = vp_error_set(VP_ERR_FORMAT, "%s:%d: expected header 'name ef del1 ...'", path, lineno);
                break;
            }
            header = 1;
            continue;
        }
        if (t->n == cap) {
            cap = cap ? 2 * cap : 64;
            void *r = realloc(t->rows, (size_t)cap * sizeof *t->rows);
            if (!r) {
                s = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
                break;
            }
            t->rows = r;
        }
        if ((s = parse_row(path, lineno, line, &t->rows[t->n]))) break;
        if (vp_dielectric_find(t, t->rows[t->n].name)) {
            s = vp_error_set(VP_ERR_FORMAT, "%s:%d: tissue %s listed twice", path, lineno, t->rows[t->n].name);
            break;
        }
        t->n++;
    }
    fclose(fp);
    if (!s && t->n == 0) s = vp_error_set(VP_ERR_FORMAT, "%s: no tissues in the table", path);
    return s;
}

vp_status vp_dielectric_load(const char *path, vp_dielectric_table *t)
{
    t->rows = NULL;
    t->n = 0;
    char shipped[4096];
    if (!path) {
        vp_status s = vp_data_path("gabriel1996.tsv", shipped, sizeof shipped);
        if (s) return s;
        path = shipped;
    }
    vp_status s = load_file(path, t);
    if (s) vp_dielectric_free(t);
    return s;
}

void vp_dielectric_free(vp_dielectric_table *t)
{
    free(t->rows);
    t->rows = NULL;
    t->n = 0;
}

static int alias_matches(const char *aliases, const char *want)
{
    char buf[sizeof((vp_dielectric_params *)0)->aliases], norm[VP_NAME_MAX * 4];
    snprintf(buf, sizeof buf, "%s", aliases);
    char *save = NULL;
    for (char *a = strtok_r(buf, ",", &save); a; a = strtok_r(NULL, ",", &save)) {
        normalise(a, norm, sizeof norm);
        if (strcmp(norm, want) == 0) return 1;
    }
    return 0;
}

const vp_dielectric_params *vp_dielectric_find(const vp_dielectric_table *t, const char *name)
{
    if (!name) return NULL;
    char want[VP_NAME_MAX * 4], have[VP_NAME_MAX * 4];
    normalise(name, want, sizeof want);
    if (!want[0]) return NULL;
    for (int i = 0; i < t->n; i++) {
        normalise(t->rows[i].name, have, sizeof have);
        if (strcmp(have, want) == 0) return &t->rows[i];
    }
    for (int i = 0; i < t->n; i++)
        if (alias_matches(t->rows[i].aliases, want)) return &t->rows[i];
    return NULL;
}

vp_status vp_dielectric_check_freq(double f)
{
    if (!isfinite(f) || f < VP_DIELECTRIC_FMIN_HZ || f > VP_DIELECTRIC_FMAX_HZ)
        return vp_error_set(VP_ERR_ARG,
                            "frequency %g Hz is outside the Gabriel 1996 model's range (10 Hz to 100 GHz)", f);
    return VP_OK;
}

vp_status vp_dielectric_eval(const vp_dielectric_params *p, double f, double *eps_r, double *sigma)
{
    vp_status s = vp_dielectric_check_freq(f);
    if (s) return s;
    double w = 2.0 * M_PI * f;
    double complex eps = p->ef;
    for (int n = 0; n < 4; n++)
        if (p->del[n] > 0 && p->tau[n] > 0) eps += p->del[n] / (1.0 + cpow(I * w * p->tau[n], 1.0 - p->alf[n]));
    eps += p->sig / (I * w * VP_EPS0);
    if (eps_r) *eps_r = creal(eps);
    if (sigma) *sigma = -cimag(eps) * w * VP_EPS0;
    return VP_OK;
}

vp_status vp_dielectric_for_tissues(const vp_dielectric_table *d, const vp_tissue_table *tissues, double f,
                                    double *eps_r, double *sigma)
{
    vp_status s = vp_dielectric_check_freq(f);
    if (s) return s;
    for (int i = 0; i < tissues->n; i++) {
        const vp_tissue *row = &tissues->rows[i];
        if (!row->gabriel[0])
            return vp_error_set(VP_ERR_ARG, "tissue %d '%s' has no dielectric mapping (empty gabriel column)",
                                row->id, row->name);
        const vp_dielectric_params *p = vp_dielectric_find(d, row->gabriel);
        if (!p)
            return vp_error_set(VP_ERR_ARG, "tissue %d '%s': '%s' is not a Gabriel 1996 tissue (see props --list)",
                                row->id, row->name, row->gabriel);
        if ((s = vp_dielectric_eval(p, f, eps_r ? &eps_r[i] : NULL, sigma ? &sigma[i] : NULL))) return s;
    }
    return VP_OK;
}

vp_status vp_dielectric_set_sigma(vp_tissue_table *tissues, double f)
{
    vp_dielectric_table d;
    vp_status s = vp_dielectric_load(NULL, &d);
    if (s) return s;
    double *sig = malloc((size_t)(tissues->n ? tissues->n : 1) * sizeof *sig);
    if (!sig) s = vp_error_set(VP_ERR_MEM, "out of memory");
    if (!s) s = vp_dielectric_for_tissues(&d, tissues, f, NULL, sig);
    if (!s)
        for (int i = 0; i < tissues->n; i++) tissues->rows[i].sigma = sig[i];
    free(sig);
    vp_dielectric_free(&d);
    return s;
}
