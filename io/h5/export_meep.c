/* MEEP export: eps_r and sigma (S/m) of every voxel at the export frequency, and the tissue
 * labels, as HDF5 arrays of shape (nx, ny, nz) (z fastest, as MEEP's own HDF5 output and
 * epsilon_input_file read them), with the grid geometry in attributes (mm). */
#include <stdio.h>
#include <stdlib.h>

#include "vp_h5_write.h"

vp_status vp_export_meep(const vp_labels *v, const vp_export_materials *m, double freq_hz, const char *base,
                         vp_outset *os)
{
    const vp_grid *g = &v->grid;
    char path[4096];
    snprintf(path, sizeof path, "%s.h5", base);
    size_t n = vp_grid_count(g);
    double *eps = malloc(n ? n * sizeof *eps : 1), *sig = malloc(n ? n * sizeof *sig : 1);
    void *eps_z = NULL, *sig_z = NULL, *lab_z = NULL;
    vp_status s = VP_OK;
    if (!eps || !sig) s = vp_error_set(VP_ERR_MEM, "out of memory (%zu voxels)", n);
    if (!s) {
        for (size_t i = 0; i < n; i++) {
            int t = m->index_of_id[v->labels[i]];
            eps[i] = m->eps_r[t];
            sig[i] = m->sigma[t];
        }
        eps_z = vp_export_zfast(eps, sizeof *eps, g);
        sig_z = vp_export_zfast(sig, sizeof *sig, g);
        lab_z = vp_export_zfast(v->labels, sizeof *v->labels, g);
        if (!eps_z || !sig_z || !lab_z) s = vp_error_set(VP_ERR_MEM, "out of memory (%zu voxels)", n);
    }
    vp_atomic *a = NULL;
    hid_t f = -1;
    if (!s) s = vp_outset_add(os, path, 0, &a);
    if (!s) s = vp_h5_create(a->tmp, path, &f);
    if (!s) {
        hsize_t dims[3] = {(hsize_t)g->nx, (hsize_t)g->ny, (hsize_t)g->nz};
        s = vp_h5_dataset(f, "eps_r", H5T_NATIVE_DOUBLE, 3, dims, eps_z, 1, path, NULL);
        if (!s) s = vp_h5_dataset(f, "sigma", H5T_NATIVE_DOUBLE, 3, dims, sig_z, 1, path, NULL);
        if (!s) s = vp_h5_dataset(f, "labels", H5T_NATIVE_UINT16, 3, dims, lab_z, 1, path, NULL);
        if (!s) s = vp_h5_attr(f, "spacing_mm", H5T_NATIVE_DOUBLE, 3, g->spacing_mm, path);
        if (!s) s = vp_h5_attr(f, "origin_mm", H5T_NATIVE_DOUBLE, 3, g->origin_mm, path);
        if (!s) s = vp_h5_attr(f, "frequency_Hz", H5T_NATIVE_DOUBLE, 0, &freq_hz, path);
        if (!s) s = vp_h5_attr_string(f, "convention",
                                      "arrays (nx,ny,nz), z fastest; element (i,j,k) is the voxel centred at "
                                      "origin_mm + (i,j,k)*spacing_mm (RAS+); sigma in S/m, Gabriel 1996",
                                      path);
        vp_status c = vp_h5_close(f, path);
        if (!s) s = c;
    }
    free(eps), free(sig), free(eps_z), free(sig_z), free(lab_z);
    return s;
}
