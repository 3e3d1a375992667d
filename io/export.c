/* `voxphantom export`: format names, the material index table (tissues -> small indices with
 * Gabriel 1996 properties), and the dispatch that writes each format's files all-or-nothing. */
#include <stdlib.h>
#include <string.h>

#include <stdio.h>
#include <unistd.h>

#include "export_writers.h"
#include "vp_labels_io.h"
#include "vp_log.h"

static const struct {
    const char *name, *ext;
} k_formats[] = {
    [VP_EXPORT_OPENEMS] = {"openems", ".xml"}, [VP_EXPORT_GPRMAX] = {"gprmax", ".h5"},
    [VP_EXPORT_MEEP] = {"meep", ".h5"},        [VP_EXPORT_VPOP] = {"vpop", ".raw"},
    [VP_EXPORT_NICT] = {"nict", ".raw"},       [VP_EXPORT_NIFTI] = {"nifti", ".nii.gz"},
    [VP_EXPORT_MHA] = {"mha", ".mha"},         [VP_EXPORT_VTI] = {"vti", ".vti"},
};
#define N_FORMATS ((int)(sizeof k_formats / sizeof k_formats[0]))

vp_status vp_export_format_parse(const char *name, vp_export_format *f)
{
    for (int i = 0; i < N_FORMATS; i++)
        if (name && strcmp(name, k_formats[i].name) == 0) {
            *f = (vp_export_format)i;
            return VP_OK;
        }
    return vp_error_set(VP_ERR_ARG, "--to: unknown format '%s' (one of %s)", name ? name : "", vp_export_format_list());
}

const char *vp_export_format_name(vp_export_format f)
{
    return (int)f >= 0 && (int)f < N_FORMATS ? k_formats[f].name : "?";
}

const char *vp_export_format_list(void)
{
    return "openems, gprmax, meep, vpop, nict, nifti, mha, vti";
}

static int cmp_row_id(const void *a, const void *b)
{
    const vp_tissue *x = *(const vp_tissue *const *)a, *y = *(const vp_tissue *const *)b;
    return (int)x->id - (int)y->id;
}

void vp_export_materials_free(vp_export_materials *m)
{
    free(m->row);
    free(m->eps_r);
    free(m->sigma);
    free(m->index_of_id);
    memset(m, 0, sizeof *m);
}

vp_status vp_export_materials_build(const vp_labels *v, double freq_hz, int max_index, vp_export_materials *m)
{
    memset(m, 0, sizeof *m);
    const vp_tissue_table *t = &v->tissues;
    if (t->n > max_index)
        return vp_error_set(VP_ERR_ARG, "%d tissues do not fit this format's %d material indices (uint%d voxels)", t->n,
                            max_index, max_index > 255 ? 16 : 8);
    vp_status s = vp_labels_check_ids(v, "label volume");
    if (s) return s;
    m->n = t->n + 1;
    m->row = calloc((size_t)m->n, sizeof *m->row);
    m->index_of_id = calloc(65536, sizeof *m->index_of_id);
    if (!m->row || !m->index_of_id) goto oom;
    for (int i = 0; i < t->n; i++) m->row[i + 1] = &t->rows[i];
    qsort(m->row + 1, (size_t)t->n, sizeof *m->row, cmp_row_id);
    for (int i = 1; i < m->n; i++) m->index_of_id[m->row[i]->id] = (uint16_t)i;
    if (freq_hz > 0) {
        m->freq_hz = freq_hz;
        m->eps_r = malloc((size_t)m->n * sizeof *m->eps_r);
        m->sigma = malloc((size_t)m->n * sizeof *m->sigma);
        if (!m->eps_r || !m->sigma) goto oom;
        vp_dielectric_table d;
        if ((s = vp_dielectric_load(NULL, &d))) goto fail;
        /* Through a sorted copy of the table, so that the arrays follow index order. */
        /* A row without a Gabriel mapping is an error only when its tissue occurs in the volume
         * (a table may list e.g. electrode saline that no voxel uses); unused, it gets air. */
        uint64_t *count = calloc(65536, sizeof *count);
        vp_tissue_table sorted = {0};
        sorted.rows = malloc((size_t)(t->n ? t->n : 1) * sizeof *sorted.rows);
        int *at = malloc((size_t)(t->n ? t->n : 1) * sizeof *at);
        if (!count || !sorted.rows || !at) {
            free(count), free(sorted.rows), free(at);
            vp_dielectric_free(&d);
            goto oom;
        }
        vp_labels_histogram(v->labels, vp_grid_count(&v->grid), count);
        for (int i = 1; i < m->n; i++) {
            m->eps_r[i] = 1.0, m->sigma[i] = 0.0;
            if (m->row[i]->gabriel[0] || count[m->row[i]->id])
                at[sorted.n] = i, sorted.rows[sorted.n++] = *m->row[i];
            else
                vp_log_info("export: tissue %d '%s' has no Gabriel mapping and no voxels: exported as air",
                            m->row[i]->id, m->row[i]->name);
        }
        double *e = malloc((size_t)(sorted.n ? sorted.n : 1) * 2 * sizeof *e);
        s = e ? vp_dielectric_for_tissues(&d, &sorted, freq_hz, e, e + sorted.n)
              : vp_error_set(VP_ERR_MEM, "out of memory");
        for (int r = 0; !s && r < sorted.n; r++) m->eps_r[at[r]] = e[r], m->sigma[at[r]] = e[sorted.n + r];
        free(e), free(count), free(sorted.rows), free(at);
        vp_dielectric_free(&d);
        if (s) goto fail;
        m->eps_r[0] = 1.0;
        m->sigma[0] = 0.0;
    }
    return VP_OK;
oom:
    s = vp_error_set(VP_ERR_MEM, "out of memory building the material table");
fail:
    vp_export_materials_free(m);
    return s;
}

vp_status vp_export_index_volume(const vp_labels *v, const vp_export_materials *m, uint8_t **out)
{
    size_t n = vp_grid_count(&v->grid);
    uint8_t *idx = malloc(n ? n : 1);
    if (!idx) return vp_error_set(VP_ERR_MEM, "out of memory (%zu voxels)", n);
    for (size_t i = 0; i < n; i++) idx[i] = (uint8_t)m->index_of_id[v->labels[i]];
    *out = idx;
    return VP_OK;
}

void *vp_export_zfast(const void *src, size_t elem, const vp_grid *g)
{
    size_t n = vp_grid_count(g);
    char *dst = malloc(n ? n * elem : 1);
    if (!dst) return NULL;
    const char *s = src;
    for (int i = 0; i < g->nx; i++)
        for (int j = 0; j < g->ny; j++) {
            size_t o = ((size_t)i * (size_t)g->ny + (size_t)j) * (size_t)g->nz;
            for (int k = 0; k < g->nz; k++)
                memcpy(dst + (o + (size_t)k) * elem, s + vp_grid_index(g, i, j, k) * elem, elem);
        }
    return dst;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && strcmp(s + a - b, suffix) == 0;
}

vp_status vp_export_write(const vp_labels *v, vp_export_format f, const vp_export_options *opt, const char *out)
{
    if ((int)f < 0 || (int)f >= N_FORMATS) return vp_error_set(VP_ERR_ARG, "export: bad format");
    vp_export_options none = {0};
    if (!opt) opt = &none;
    int needs_props = f == VP_EXPORT_OPENEMS || f == VP_EXPORT_GPRMAX || f == VP_EXPORT_MEEP;
    if (needs_props && !(opt->freq_hz > 0))
        return vp_error_set(VP_ERR_ARG, "%s: the %s export needs a frequency (--freq) for the tissue properties", out,
                            k_formats[f].name);
    vp_status s;
    if (opt->freq_hz > 0 && (s = vp_dielectric_check_freq(opt->freq_hz))) return s;

    /* base = out without the format's extension (".nii" also accepted for nifti). */
    char base[4000];
    const char *ext = k_formats[f].ext;
    size_t len = strlen(out);
    if (len == 0 || len >= sizeof base - 32) return vp_error_set(VP_ERR_ARG, "export: bad output name '%s'", out);
    memcpy(base, out, len + 1);
    if (f == VP_EXPORT_NIFTI && ends_with(out, ".nii") && !ends_with(out, ".nii.gz")) ext = ".nii";
    if (ends_with(base, ext)) base[len - strlen(ext)] = '\0';
    else if (f == VP_EXPORT_NIFTI && ends_with(base, ".nii.gz")) base[len - 7] = '\0';

    int max_index = f == VP_EXPORT_GPRMAX ? 32767 : f <= VP_EXPORT_NICT ? 255 : 65535;
    vp_export_materials m;
    if ((s = vp_export_materials_build(v, opt->freq_hz, max_index, &m))) {
        /* Name the output in the message, so the user sees which export failed. */
        char msg[1024];
        snprintf(msg, sizeof msg, "%s", vp_error_message());
        return vp_error_set(s, "%s: %s", out, msg);
    }
    vp_outset os;
    vp_outset_init(&os);
    char labels_path[4096] = "";
    switch (f) {
    case VP_EXPORT_OPENEMS: s = vp_export_openems(v, &m, opt, base, &os); break;
    case VP_EXPORT_GPRMAX: s = vp_export_gprmax(v, &m, base, &os); break;
    case VP_EXPORT_MEEP: s = vp_export_meep(v, &m, opt->freq_hz, base, &os); break;
    case VP_EXPORT_VPOP: s = vp_export_vpop(v, &m, base, &os); break;
    case VP_EXPORT_NICT: s = vp_export_nict(v, &m, base, &os); break;
    default:
        /* Image formats: float maps into the set first, then the label map (written atomically
         * with its own sidecars by io/vp_labels_io.h), then the maps are put in place. */
        if (opt->freq_hz > 0) s = vp_export_maps(v, &m, opt->freq_hz, base, ext, &os);
        if (!s) {
            snprintf(labels_path, sizeof labels_path, "%s%s", base, ext);
            s = vp_labels_write(labels_path, v);
            if (s) labels_path[0] = '\0';
        }
        break;
    }
    if (!s) {
        s = vp_outset_commit(&os);
        if (s && labels_path[0]) unlink(labels_path);
    } else {
        vp_outset_abort(&os);
    }
    vp_export_materials_free(&m);
    return s;
}
