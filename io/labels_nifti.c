/* Label maps as NIfTI-1 (uint16, intent LABEL, qform = sform = RAS mm affine) with the tables,
 * landmarks and provenance as voxphantom JSON in a NIFTI_ECODE_COMMENT header extension, the
 * regions layer in a second file BASE_regions.EXT, and ITK-SNAP/Slicer label files beside. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_label_sidecars.h"
#include "vp_labels_meta.h"
#include "vp_labels_nifti.h"
#include "vp_log.h"
#include "vp_nifti_common.h"
#include "vp_outset.h"

/* Converts any NIfTI voxel type to uint16 ids in RAS order; refuses non-integer, negative or too
 * large values. */
static vp_status copy_labels(const nifti_image *nim, const char *path, const vp_grid *g, const vp_nifti_orient *o,
                             uint16_t *dst)
{
    int fd[3] = {nim->nx, nim->ny, nim->nz};
    double slope = nim->scl_slope, inter = nim->scl_inter;
    int scaled = isfinite(slope) && slope != 0 && !(slope == 1 && inter == 0);
    if (!isfinite(inter)) inter = 0;
    size_t q = 0;
    for (int k = 0; k < fd[2]; k++)
        for (int j = 0; j < fd[1]; j++)
            for (int i = 0; i < fd[0]; i++, q++) {
                double v;
                switch (nim->datatype) {
                case DT_UINT8: v = ((const uint8_t *)nim->data)[q]; break;
                case DT_INT8: v = ((const int8_t *)nim->data)[q]; break;
                case DT_UINT16: v = ((const uint16_t *)nim->data)[q]; break;
                case DT_INT16: v = ((const int16_t *)nim->data)[q]; break;
                case DT_UINT32: v = ((const uint32_t *)nim->data)[q]; break;
                case DT_INT32: v = ((const int32_t *)nim->data)[q]; break;
                case DT_UINT64: v = (double)((const uint64_t *)nim->data)[q]; break;
                case DT_INT64: v = (double)((const int64_t *)nim->data)[q]; break;
                case DT_FLOAT32: v = ((const float *)nim->data)[q]; break;
                case DT_FLOAT64: v = ((const double *)nim->data)[q]; break;
                default:
                    return vp_error_set(VP_ERR_FORMAT, "%s: voxel type %s cannot hold labels", path,
                                        nifti_datatype_string(nim->datatype));
                }
                if (scaled) v = v * slope + inter;
                if (!(v >= 0 && v <= 65535 && v == floor(v)))
                    return vp_error_set(VP_ERR_FORMAT, "%s: voxel (%d,%d,%d) = %g is not a label id in 0..65535",
                                        path, i, j, k, v);
                dst[vp_nifti_ras_index(g, o, fd, i, j, k)] = (uint16_t)v;
            }
    return VP_OK;
}

/* The voxphantom JSON document of an opened image, or NULL (malloc'd, NUL-terminated). */
static char *find_meta(const nifti_image *nim)
{
    for (int i = 0; i < nim->num_ext; i++) {
        const nifti1_extension *e = &nim->ext_list[i];
        if (e->ecode != NIFTI_ECODE_COMMENT || e->esize <= 8 || !e->edata) continue;
        size_t n = (size_t)e->esize - 8;
        char *s = malloc(n + 1);
        if (!s) return NULL;
        memcpy(s, e->edata, n);
        s[n] = '\0';
        if (strstr(s, "\"voxphantom\"")) return s;
        free(s);
    }
    return NULL;
}

/* Reads one file: labels (or the ids of a regions file) into out->labels, the metadata into out. */
static vp_status read_one(const char *path, vp_labels *out, vp_meta_info *info)
{
    nifti_image *nim;
    vp_status s = vp_nifti_open(path, &nim);
    if (s) return s;
    memset(info, 0, sizeof *info);
    if (nim->nt > 1 || nim->nu > 1 || nim->nv > 1 || nim->nw > 1) {
        s = vp_error_set(VP_ERR_FORMAT, "%s: %d-D image (%d x %d x %d x %d x %d); a label map is 3-D", path,
                         nim->ndim, nim->nx, nim->ny, nim->nz, nim->nt, nim->nu);
        goto done;
    }
    vp_grid g;
    vp_nifti_orient o;
    if ((s = vp_nifti_grid(nim, path, &g, &o))) goto done;
    char *meta = find_meta(nim);
    if (meta) {
        s = vp_meta_from_json(meta, path, out, info);
        free(meta);
        if (s) goto done;
        /* The header holds float32 geometry; the extension keeps the exact doubles. */
        if (info->has_grid && o.identity && vp_grid_equal(&info->grid, &g, 1e-3)) g = info->grid;
    }
    vp_labels tmp;
    vp_labels_init(&tmp);
    if ((s = vp_labels_alloc(&tmp, &g, 0))) goto done;
    if ((s = copy_labels(nim, path, &g, &o, tmp.labels))) {
        vp_labels_free(&tmp);
        goto done;
    }
    out->grid = g;
    free(out->labels);
    out->labels = tmp.labels;
    tmp.labels = NULL;
    vp_labels_free(&tmp);
done:
    nifti_image_free(nim);
    return s;
}

vp_status vp_nifti_read_labels(const char *path, vp_labels *out, int *has_table)
{
    vp_meta_info info;
    *has_table = 0;
    vp_status s = read_one(path, out, &info);
    if (s) return s;
    if (strcmp(info.role, "regions") == 0) {
        /* A regions file read on its own: its ids are regions, named by the region table. */
        vp_tissue_table_free(&out->tissues);
        out->tissues = out->regions_table;
        vp_tissue_table_init(&out->regions_table);
        *has_table = 1;
        return VP_OK;
    }
    *has_table = info.has_tissues;
    if (!info.regions_file[0]) return VP_OK;
    if (strchr(info.regions_file, '/')) return vp_error_set(VP_ERR_FORMAT, "%s: bad regions_file name", path);
    char rpath[4096];
    const char *slash = strrchr(path, '/');
    snprintf(rpath, sizeof rpath, "%.*s%s", slash ? (int)(slash - path + 1) : 0, path, info.regions_file);
    if (access(rpath, F_OK) != 0) {
        vp_log_warn("%s: its regions file %s is missing; reading without regions", path, rpath);
        return VP_OK;
    }
    vp_labels r;
    vp_labels_init(&r);
    vp_meta_info rinfo;
    s = read_one(rpath, &r, &rinfo);
    if (!s && !vp_grid_equal(&r.grid, &out->grid, 1e-6))
        s = vp_error_set(VP_ERR_FORMAT, "%s: grid differs from that of %s", rpath, path);
    if (!s) {
        free(out->regions);
        out->regions = r.labels;
        r.labels = NULL;
    }
    vp_labels_free(&r);
    return s;
}

/* Adds one uint16 NIfTI file (ids) with its JSON document and sidecars to the output set. */
static vp_status add_image(vp_outset *set, const char *path, const char *base, const vp_grid *g, const uint16_t *ids,
                           const char *json, const vp_tissue_table *names, const char *descrip)
{
    nifti_image *nim = vp_nifti_new(g, DT_UINT16, 1, descrip);
    if (!nim) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    size_t n = vp_grid_count(g);
    memcpy(nim->data, ids, n * sizeof(uint16_t));
    nim->intent_code = NIFTI_INTENT_LABEL;
    snprintf(nim->intent_name, sizeof nim->intent_name, "labels");
    nim->cal_min = 0;
    nim->cal_max = vp_tissue_table_max_id(names);
    vp_atomic *a;
    vp_status s = VP_OK;
    if (json && nifti_add_extension(nim, json, (int)strlen(json) + 1, NIFTI_ECODE_COMMENT) != 0)
        s = vp_error_set(VP_ERR_MEM, "%s: cannot add the metadata extension", path);
    if (!s) s = vp_outset_add(set, path, 0, &a);
    if (!s) s = vp_nifti_save(nim, a->tmp, path, NULL);
    nifti_image_free(nim);
    if (!s) s = vp_label_sidecars_add(set, base, names);
    return s;
}

vp_status vp_nifti_write_labels(const char *path, const vp_labels *v)
{
    char base[3900], rbase[4000], rpath[4096];
    const char *ext;
    if (!vp_nifti_split_name(path, base, sizeof base, &ext) || (strcmp(ext, ".nii") && strcmp(ext, ".nii.gz")))
        return vp_error_set(VP_ERR_ARG, "%s: NIfTI output needs the extension .nii or .nii.gz", path);
    snprintf(rbase, sizeof rbase, "%s_regions", base);
    snprintf(rpath, sizeof rpath, "%s%s", rbase, ext);
    const char *slash = strrchr(rpath, '/');
    const char *rname = slash ? slash + 1 : rpath;

    const char *keys[2] = {"role", "regions_file"};
    const char *vals[2] = {"labels", rname};
    char *json = vp_meta_to_json(v, v->regions ? 2 : 1, keys, vals);
    if (!json) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    vp_outset set;
    vp_outset_init(&set);
    vp_status s = add_image(&set, path, base, &v->grid, v->labels, json, &v->tissues, "voxphantom tissue labels");
    free(json);
    if (!s && v->regions) {
        vals[0] = "regions";
        char *rjson = vp_meta_to_json(v, 1, keys, vals);
        if (!rjson) s = vp_error_set(VP_ERR_MEM, "%s: out of memory", rpath);
        else s = add_image(&set, rpath, rbase, &v->grid, v->regions, rjson, &v->regions_table, "voxphantom regions");
        free(rjson);
    }
    if (s) {
        vp_outset_abort(&set);
        return s;
    }
    return vp_outset_commit(&set);
}
