/* The small HDF5 helpers the writers of the HDF5 module (io/h5/) share. */
#ifndef VP_H5_WRITE_H
#define VP_H5_WRITE_H

#include <hdf5.h>

#include "export_writers.h"

/* HDF5 with errors as vp_status: the library's own error stack printing is silenced. */
vp_status vp_h5_create(const char *path, const char *shown, hid_t *file);
/* Dataset of rank dims (C order: last dimension fastest) with optional deflate (chunked). */
vp_status vp_h5_dataset(hid_t loc, const char *name, hid_t type, int rank, const hsize_t *dims, const void *data,
                        int deflate, const char *shown, hid_t *dset_out);
vp_status vp_h5_attr(hid_t obj, const char *name, hid_t type, hsize_t n, const void *data, const char *shown);
vp_status vp_h5_attr_string(hid_t obj, const char *name, const char *value, const char *shown);
vp_status vp_h5_close(hid_t file, const char *shown);

#endif
