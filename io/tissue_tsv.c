/* Tissue tables as tab-separated text: a header row "id name r g b conductivity gabriel priority",
 * then one row per tissue. '#' starts a comment line; "-" (or an empty field) in the gabriel
 * column means no Gabriel tissue; "nan" as conductivity means unknown. See docs/formats.md. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_atomic.h"
#include "vp_data.h"
#include "vp_labels_io.h"

static const char *const k_columns[8] = {"id", "name", "r", "g", "b", "conductivity", "gabriel", "priority"};

/* Splits line at tabs into at most max fields (in place); returns the count. */
static int split_tabs(char *line, char **f, int max)
{
    int n = 0;
    char *p = line;
    while (n < max) {
        f[n++] = p;
        char *t = strchr(p, '\t');
        if (!t) break;
        *t = '\0';
        p = t + 1;
    }
    if (n == max && strchr(p, '\t')) return max + 1;
    return n;
}

static void trim(char *s)
{
    size_t n = strlen(s);
    while (n && (s[n - 1] == '\n' || s[n - 1] == '\r' || s[n - 1] == ' ')) s[--n] = '\0';
    size_t i = 0;
    while (s[i] == ' ') i++;
    if (i) memmove(s, s + i, n - i + 1);
}

static int parse_long(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (!*s || *end || errno || v < lo || v > hi) return 0;
    *out = v;
    return 1;
}

static vp_status parse_row(char **f, const char *path, int lineno, vp_tissue *row)
{
    memset(row, 0, sizeof *row);
    long v;
    if (!parse_long(f[0], 0, 65535, &v))
        return vp_error_set(VP_ERR_FORMAT, "%s:%d: id '%s' is not an integer in 0..65535", path, lineno, f[0]);
    row->id = (uint16_t)v;
    if (!f[1][0]) return vp_error_set(VP_ERR_FORMAT, "%s:%d: empty tissue name", path, lineno);
    if (strlen(f[1]) >= VP_NAME_MAX)
        return vp_error_set(VP_ERR_FORMAT, "%s:%d: name '%s' longer than %d characters", path, lineno, f[1],
                            VP_NAME_MAX - 1);
    strcpy(row->name, f[1]);
    for (int c = 0; c < 3; c++) {
        if (!parse_long(f[2 + c], 0, 255, &v))
            return vp_error_set(VP_ERR_FORMAT, "%s:%d: %s '%s' is not an integer in 0..255", path, lineno,
                                k_columns[2 + c], f[2 + c]);
        row->rgb[c] = (uint8_t)v;
    }
    char *end;
    if (strcmp(f[5], "nan") == 0 || strcmp(f[5], "NaN") == 0) {
        row->sigma = NAN;
    } else {
        row->sigma = strtod(f[5], &end);
        if (!f[5][0] || *end || !isfinite(row->sigma) || row->sigma < 0)
            return vp_error_set(VP_ERR_FORMAT, "%s:%d: conductivity '%s' is not a number >= 0 (S/m)", path, lineno,
                                f[5]);
    }
    if (strcmp(f[6], "-") != 0) {
        if (strlen(f[6]) >= VP_NAME_MAX)
            return vp_error_set(VP_ERR_FORMAT, "%s:%d: gabriel key '%s' too long", path, lineno, f[6]);
        strcpy(row->gabriel, f[6]);
    }
    if (!parse_long(f[7], -1000000, 1000000, &v))
        return vp_error_set(VP_ERR_FORMAT, "%s:%d: priority '%s' is not an integer", path, lineno, f[7]);
    row->priority = (int)v;
    return VP_OK;
}

vp_status vp_tissue_table_read_tsv(const char *path, vp_tissue_table *t)
{
    vp_tissue_table_init(t);
    FILE *fp = fopen(path, "r");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open tissue table: %s", path, strerror(errno));
    char line[2048];
    int lineno = 0, header_seen = 0;
    vp_status s = VP_OK;
    while (fgets(line, sizeof line, fp)) {
        lineno++;
        if (!strchr(line, '\n') && !feof(fp)) {
            s = vp_error_set(VP_ERR_FORMAT, "%s:%d: line too long", path, lineno);
            break;
        }
        trim(line);
        if (!line[0] || line[0] == '#') continue;
        char *f[9];
        int n = split_tabs(line, f, 8);
        for (int i = 0; i < n && i < 8; i++) trim(f[i]);
        if (!header_seen) {
            int ok = n == 8;
            for (int i = 0; ok && i < 8; i++) ok = strcmp(f[i], k_columns[i]) == 0;
            if (!ok) {
                s = vp_error_set(VP_ERR_FORMAT,
                                 "%s:%d: expected the tab-separated header 'id name r g b conductivity gabriel priority'",
                                 path, lineno);
                break;
            }
            header_seen = 1;
            continue;
        }
        if (n != 8) {
            s = vp_error_set(VP_ERR_FORMAT, "%s:%d: expected 8 tab-separated columns, found %d", path, lineno,
                             n > 8 ? 9 : n);
            break;
        }
        vp_tissue row;
        if ((s = parse_row(f, path, lineno, &row))) break;
        if (row.id == 0) continue; /* 0 is always "outside"; a row naming it is accepted and ignored */
        if ((s = vp_tissue_table_add(t, &row))) {
            char why[512];
            snprintf(why, sizeof why, "%s", vp_error_message());
            s = vp_error_set(VP_ERR_FORMAT, "%s:%d: %s", path, lineno, why);
            break;
        }
    }
    if (!s && ferror(fp)) s = vp_error_set(VP_ERR_IO, "%s: read error", path);
    if (!s && !header_seen) s = vp_error_set(VP_ERR_FORMAT, "%s: empty tissue table (no header row)", path);
    fclose(fp);
    if (s) vp_tissue_table_free(t);
    return s;
}

void vp_tissue_table_print_tsv(FILE *fp, const vp_tissue_table *t)
{
    fprintf(fp, "id\tname\tr\tg\tb\tconductivity\tgabriel\tpriority\n");
    for (int i = 0; i < t->n; i++) {
        const vp_tissue *r = &t->rows[i];
        char sig[32];
        if (isnan(r->sigma)) strcpy(sig, "nan");
        else snprintf(sig, sizeof sig, "%.10g", r->sigma);
        fprintf(fp, "%u\t%s\t%u\t%u\t%u\t%s\t%s\t%d\n", (unsigned)r->id, r->name, r->rgb[0], r->rgb[1], r->rgb[2],
                sig, r->gabriel[0] ? r->gabriel : "-", r->priority);
    }
}

vp_status vp_tissue_table_write_tsv(const char *path, const vp_tissue_table *t)
{
    for (int i = 0; i < t->n; i++)
        if (strchr(t->rows[i].name, '\t') || strchr(t->rows[i].name, '\n'))
            return vp_error_set(VP_ERR_ARG, "%s: tissue name '%s' contains a tab or newline", path, t->rows[i].name);
    vp_atomic a;
    vp_status s = vp_atomic_fopen(&a, path);
    if (s) return s;
    vp_tissue_table_print_tsv(a.fp, t);
    return vp_atomic_commit(&a);
}

vp_status vp_tissue_table_read_shipped(const char *name, vp_tissue_table *t)
{
    char path[4096];
    vp_tissue_table_init(t);
    vp_status s = vp_data_path(name, path, sizeof path);
    if (s) return s;
    return vp_tissue_table_read_tsv(path, t);
}
