/* gprMax export: a geometry HDF5 file for #geometry_objects_read (/data int16 of shape
 * (nx, ny, nz), root attribute dx_dy_dz in metres) and its materials file of #material lines,
 * one per index in index order (gprMax numbers the file's materials from 0). */
#include <stdio.h>
#include <stdlib.h>

#include "vp_h5_write.h"

/* gprMax names are single words. */
static void write_name(FILE *fp, const char *s)
{
    for (; *s; s++) fputc(*s == ' ' || *s == '\t' ? '_' : *s, fp);
}

vp_status vp_export_gprmax(const vp_labels *v, const vp_export_materials *m, const char *base, vp_outset *os)
{
    const vp_grid *g = &v->grid;
    char h5_path[4096], mat_path[4096];
    snprintf(h5_path, sizeof h5_path, "%s.h5", base);
    snprintf(mat_path, sizeof mat_path, "%s_materials.txt", base);
    size_t n = vp_grid_count(g);
    int16_t *idx = malloc(n ? n * sizeof *idx : 1);
    if (!idx) return vp_error_set(VP_ERR_MEM, "out of memory (%zu voxels)", n);
    for (size_t i = 0; i < n; i++) idx[i] = (int16_t)m->index_of_id[v->labels[i]];
    int16_t *data = vp_export_zfast(idx, sizeof *idx, g);
    free(idx);
    if (!data) return vp_error_set(VP_ERR_MEM, "out of memory (%zu voxels)", n);

    vp_atomic *h5, *mat;
    vp_status s = vp_outset_add(os, h5_path, 0, &h5);
    hid_t f = -1;
    if (!s) s = vp_h5_create(h5->tmp, h5_path, &f);
    if (!s) {
        double d[3] = {g->spacing_mm[0] * 1e-3, g->spacing_mm[1] * 1e-3, g->spacing_mm[2] * 1e-3};
        s = vp_h5_attr(f, "dx_dy_dz", H5T_NATIVE_DOUBLE, 3, d, h5_path);
        if (!s) s = vp_h5_attr_string(f, "Title", "voxphantom tissue phantom", h5_path);
        hsize_t dims[3] = {(hsize_t)g->nx, (hsize_t)g->ny, (hsize_t)g->nz};
        if (!s) s = vp_h5_dataset(f, "/data", H5T_NATIVE_INT16, 3, dims, data, 0, h5_path, NULL);
        vp_status c = vp_h5_close(f, h5_path);
        if (!s) s = c;
    }
    free(data);
    if (!s) s = vp_outset_add(os, mat_path, 1, &mat);
    if (s) return s;
    for (int t = 0; t < m->n; t++) {
        fprintf(mat->fp, "#material: %.9g %.9g 1 0 ", m->eps_r[t], m->sigma[t]);
        write_name(mat->fp, t ? m->row[t]->name : "vp_outside");
        fputc('\n', mat->fp);
    }
    return VP_OK;
}
