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

/* Each table member is typed by the function's own declaration, so a changed signature is a
 * compile error on both sides. */
#define VP_H5_MEMBER(f) __typeof__(f) *f;

typedef struct {
    size_t size; /* sizeof(vp_h5_host): a module of another build refuses it */
    vp_status (*error_set)(vp_status code, const char *msg);
    VP_H5_HOST_FUNCS(VP_H5_MEMBER)
} vp_h5_host;

typedef struct {
    size_t size; /* sizeof(vp_h5_table) */
    VP_H5_MODULE_FUNCS(VP_H5_MEMBER)
} vp_h5_table;

/* The module's entry, found by name: "h5" -> h5_v1. NULL when host is not of this build. */
typedef const vp_h5_table *(*vp_h5_entry)(const vp_h5_host *host);

#endif
