/* vp_labels_read / vp_labels_write: picks the format from the file name, and settles which
 * tissue table a volume gets (explicit TSV, the one inside the file, a NAME.tissues.tsv beside
 * it, or generic rows). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "vp_data.h"
#include "vp_labels_io.h"
#include "vp_labels_nifti.h"
#include "vp_labels_simple.h"
#include "vp_log.h"
#include "vp_nifti_common.h"
#include "vp_vdb.h"

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n > m && strcasecmp(s + n - m, suffix) == 0;
}

vp_format vp_format_from_path(const char *path)
{
    if (!path) return VP_FMT_UNKNOWN;
    if (ends_with(path, ".vdb")) return VP_FMT_VDB;
    if (ends_with(path, ".nii") || ends_with(path, ".nii.gz")) return VP_FMT_NIFTI;
    if (ends_with(path, ".hdr") || ends_with(path, ".img") || ends_with(path, ".img.gz")) return VP_FMT_ANALYZE;
    if (ends_with(path, ".mha") || ends_with(path, ".mhd")) return VP_FMT_MHA;
    if (ends_with(path, ".vti")) return VP_FMT_VTI;
    return VP_FMT_UNKNOWN;
}

static vp_status unknown_ext(const char *path)
{
    return vp_error_set(VP_ERR_ARG, "%s: unknown label format (use .vdb .nii .nii.gz .hdr .img .mha .vti)", path);
}

/* A distinct colour for a generic id: hues spread by the golden ratio, HSV s = 0.6, v = 0.9. */
static void generic_colour(unsigned id, uint8_t rgb[3])
{
    double h = fmod(id * 0.618033988749895, 1.0) * 6, v = 0.9, s = 0.6;
    int sector = (int)h;
    double f = h - sector, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    double c[6][3] = {{v, t, p}, {q, v, p}, {p, v, t}, {p, q, v}, {t, p, v}, {v, p, q}};
    for (int i = 0; i < 3; i++) rgb[i] = (uint8_t)lround(255 * c[sector % 6][i]);
}

/* Generic rows ("label_N", unknown conductivity) for every id in the volume. */
static vp_status generic_table(vp_labels *v, const char *path)
{
    uint64_t *counts = malloc(sizeof(uint64_t) * 65536);
    if (!counts) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    vp_labels_histogram(v->labels, vp_grid_count(&v->grid), counts);
    vp_tissue_table_free(&v->tissues);
    vp_status s = VP_OK;
    for (unsigned id = 1; id < 65536 && !s; id++) {
        if (!counts[id]) continue;
        vp_tissue r;
        memset(&r, 0, sizeof r);
        r.id = (uint16_t)id;
        snprintf(r.name, sizeof r.name, "label_%u", id);
        generic_colour(id, r.rgb);
        r.sigma = NAN;
        s = vp_tissue_table_add(&v->tissues, &r);
    }
    free(counts);
    return s;
}

/* NAME.tissues.tsv beside path, when it exists. */
static int sidecar_tsv(const char *path, char *out, size_t n)
{
    char base[4000];
    const char *ext;
    if (!vp_nifti_split_name(path, base, sizeof base, &ext)) {
        const char *dot = strrchr(path, '.');
        snprintf(base, sizeof base, "%.*s", dot ? (int)(dot - path) : (int)strlen(path), path);
    }
    snprintf(out, n, "%s.tissues.tsv", base);
    return access(out, R_OK) == 0;
}

/* The tissue table of a volume just read from path: --tissues, else the file's own, else a
 * sidecar .tsv, else generic names; then every id checked against it. */
static vp_status read_tables(const char *path, const char *tissues_tsv, vp_labels *out, int has_table)
{
    vp_status s;
    char side[4096], shipped[4096];
    const char *what = path;
    if (tissues_tsv) {
        vp_tissue_table t;
        /* a shipped table by its short name (--tissues colin27, charm, roast, table51) */
        char rel[256];
        snprintf(rel, sizeof rel, "tissues_%s.tsv", tissues_tsv);
        if (!strchr(tissues_tsv, '/') && access(tissues_tsv, F_OK) != 0 && strlen(tissues_tsv) < 200 &&
            vp_data_path(rel, shipped, sizeof shipped) == VP_OK)
            tissues_tsv = shipped;
        vp_error_clear();
        if ((s = vp_tissue_table_read_tsv(tissues_tsv, &t))) {
            vp_labels_free(out);
            return s;
        }
        vp_tissue_table_free(&out->tissues);
        out->tissues = t;
        has_table = 1;
    } else if (!has_table && sidecar_tsv(path, side, sizeof side)) {
        vp_tissue_table_free(&out->tissues);
        if ((s = vp_tissue_table_read_tsv(side, &out->tissues))) {
            vp_labels_free(out);
            return s;
        }
        has_table = 1;
    }
    if (!has_table) {
        vp_log_info("%s: no tissue table in or beside the file; ids get generic names (give --tissues T.tsv)", path);
        s = generic_table(out, path);
    } else {
        char msg[8192];
        if (tissues_tsv) snprintf(msg, sizeof msg, "%s (tissue table %s)", what, tissues_tsv);
        else snprintf(msg, sizeof msg, "%s", what);
        s = vp_labels_check_ids(out, msg);
    }
    if (s) vp_labels_free(out);
    return s;
}

vp_status vp_labels_read(const char *path, const char *tissues_tsv, vp_labels *out)
{
    vp_labels_init(out);
    int has_table = 0;
    vp_status s;
    switch (vp_format_from_path(path)) {
    case VP_FMT_NIFTI:
    case VP_FMT_ANALYZE: s = vp_nifti_read_labels(path, out, &has_table); break;
    case VP_FMT_VDB: s = vp_vdb_read_labels(path, out, &has_table); break;
    case VP_FMT_MHA: s = vp_mha_read_labels(path, out); break;
    case VP_FMT_VTI: s = vp_vti_read_labels(path, out); break;
    default: return unknown_ext(path);
    }
    if (s) {
        vp_labels_free(out);
        return s;
    }
    return read_tables(path, tissues_tsv, out, has_table);
}

vp_status vp_labels_read_box(const char *path, const char *tissues_tsv, const int lo[3], const int hi[3], vp_labels *out)
{
    vp_labels_init(out);
    if (vp_format_from_path(path) != VP_FMT_VDB)
        return vp_error_set(VP_ERR_ARG, "%s: only a .vdb label volume can be read by box", path);
    int has_table = 0;
    vp_status s = vp_vdb_read_labels_box(path, lo, hi, out, &has_table);
    return s ? s : read_tables(path, tissues_tsv, out, has_table);
}

vp_status vp_labels_file_affine(const char *path, const vp_labels *v, double m[3][4], int dims[3])
{
    vp_format f = vp_format_from_path(path);
    if (f == VP_FMT_NIFTI || f == VP_FMT_ANALYZE) return vp_nifti_file_affine(path, m, dims);
    /* the other formats are stored along the RAS axes (or read into them) */
    memset(m, 0, 12 * sizeof(double));
    const int n[3] = {v->grid.nx, v->grid.ny, v->grid.nz};
    for (int a = 0; a < 3; a++) m[a][a] = v->grid.spacing_mm[a], m[a][3] = v->grid.origin_mm[a], dims[a] = n[a];
    return VP_OK;
}

vp_status vp_labels_write(const char *path, const vp_labels *v)
{
    if (!v->labels || !vp_grid_valid(&v->grid)) return vp_error_set(VP_ERR_ARG, "%s: empty label volume", path);
    switch (vp_format_from_path(path)) {
    case VP_FMT_NIFTI: return vp_nifti_write_labels(path, v);
    case VP_FMT_VDB: return vp_vdb_write_labels(path, v);
    case VP_FMT_MHA:
        if (ends_with(path, ".mhd")) return vp_error_set(VP_ERR_ARG, "%s: write .mha (one file) instead of .mhd", path);
        return vp_mha_write_labels(path, v);
    case VP_FMT_VTI: return vp_vti_write_labels(path, v);
    case VP_FMT_ANALYZE:
        return vp_error_set(VP_ERR_ARG, "%s: Analyze 7.5 is read only; write .nii or .nii.gz instead", path);
    default: return unknown_ext(path);
    }
}
