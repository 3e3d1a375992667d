/* HDF5 as a module (core/vp_module.h): libvp_h5.so holds every file that includes hdf5.h
 * (io/h5/: the openEMS, gprMax and MEEP exporters, the leadfield file, the shared HDF5 helpers)
 * and io/h5/h5_module.c, so that only a command that writes or reads an HDF5 file loads HDF5 and
 * the ~25 libraries behind it (curl, TLS, Kerberos, LDAP, szip). io/h5_load.c loads it on the
 * first such call and implements the exporters and vp_leadfield_io.h for the rest of the program
 * through its table.
 *
 * As with the PETSc module (fd_solver/vp_petsc_module.h), the module calls the program back (the
 * output set, the exporters' volume helpers, the tissue table): the program hands it the table
 * VP_H5_HOST_FUNCS, and h5_module.c defines each of them in the module as a call through it. A
 * function the module starts to call must be added there: the module is linked with
 * --no-undefined, so a missing one is a link error. */
#ifndef VP_H5_MODULE_H
#define VP_H5_MODULE_H

#include "export_writers.h"
#include "vp_module_host.h"
#include "vp_leadfield_io.h"

/* The leadfield file inside the module: writes lf into tmp (the caller renames it onto the
 * target, shown in messages); reads path into lf, which the caller initialised and frees when
 * this fails. */
vp_status vp_leadfield_h5_write(const char *tmp, const char *shown, const vp_leadfield *lf);
vp_status vp_leadfield_h5_read(const char *path, const char *const *only, int n_only, vp_leadfield *lf);

/* The program's functions the module calls (besides vp_error_set, which crosses as text). */
#define VP_H5_HOST_FUNCS(X)                                                                                             \
    X(vp_error_message) X(vp_outset_add) X(vp_export_zfast) X(vp_export_index_volume) X(vp_tissue_table_add)          \
    X(vp_tissue_table_find_id)

/* The module's functions the program calls. */
#define VP_H5_MODULE_FUNCS(X)                                                                                           \
    X(vp_export_openems) X(vp_export_gprmax) X(vp_export_meep) X(vp_leadfield_h5_write) X(vp_leadfield_h5_read)

/* vp_h5_host, vp_h5_table and the entry's type vp_h5_entry, found by name: "h5" -> h5_v1 */
VP_MODULE_TABLES(h5, VP_H5_HOST_FUNCS, VP_H5_MODULE_FUNCS)

#endif
