/* Small HDF5 helpers shared by the openEMS, gprMax and MEEP exporters: create a file, write a
 * dataset or an attribute, close, each failure turned into a one-line vp_status message. */
#include <hdf5.h>
#include <string.h>

#include "vp_h5_write.h"

vp_status vp_h5_create(const char *path, const char *shown, hid_t *file)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* our messages replace the library's stack dumps */
    *file = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (*file < 0) return vp_error_set(VP_ERR_IO, "%s: cannot create HDF5 file", shown);
    return VP_OK;
}

vp_status vp_h5_dataset(hid_t loc, const char *name, hid_t type, int rank, const hsize_t *dims, const void *data,
                        int deflate, const char *shown, hid_t *dset_out)
{
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE), dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    if (deflate) {
        /* Chunks of whole z-slabs (C order: first dimension slowest) keep writing and reading fast. */
        hsize_t chunk[8];
        for (int a = 0; a < rank; a++) chunk[a] = dims[a];
        chunk[0] = 1;
        /* Level 1: nearly all of the size gain (few distinct values) at a fraction of the time. */
        if (rank > 1) H5Pset_chunk(dcpl, rank, chunk), H5Pset_deflate(dcpl, 1);
    }
    hid_t space = H5Screate_simple(rank, dims, NULL);
    hid_t d = space < 0 ? -1 : H5Dcreate2(loc, name, type, space, lcpl, dcpl, H5P_DEFAULT);
    herr_t w = d < 0 ? -1 : H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    if (space >= 0) H5Sclose(space);
    H5Pclose(lcpl);
    H5Pclose(dcpl);
    if (d < 0 || w < 0) {
        if (d >= 0) H5Dclose(d);
        return vp_error_set(VP_ERR_IO, "%s: cannot write dataset %s", shown, name);
    }
    if (dset_out) *dset_out = d;
    else H5Dclose(d);
    return VP_OK;
}

vp_status vp_h5_attr(hid_t obj, const char *name, hid_t type, hsize_t n, const void *data, const char *shown)
{
    hid_t space = n == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, NULL);
    hid_t a = space < 0 ? -1 : H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    herr_t w = a < 0 ? -1 : H5Awrite(a, type, data);
    if (a >= 0) H5Aclose(a);
    if (space >= 0) H5Sclose(space);
    if (w < 0) return vp_error_set(VP_ERR_IO, "%s: cannot write attribute %s", shown, name);
    return VP_OK;
}

vp_status vp_h5_attr_string(hid_t obj, const char *name, const char *value, const char *shown)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, strlen(value) + 1);
    H5Tset_strpad(t, H5T_STR_NULLTERM);
    vp_status s = vp_h5_attr(obj, name, t, 0, value, shown);
    H5Tclose(t);
    return s;
}

vp_status vp_h5_close(hid_t file, const char *shown)
{
    if (H5Fclose(file) < 0) return vp_error_set(VP_ERR_IO, "%s: cannot finish HDF5 file", shown);
    return VP_OK;
}
