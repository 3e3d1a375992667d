/* Optional parts of the program loaded on first use (dlopen): a library that only some commands
 * need (OpenImageIO pulls in about 260 shared libraries, a quarter of a second of every process
 * start) lives in a module of its own, so `voxphantom info` or `leadfield-eval` never loads it.
 * A module is a shared object libvp_NAME.so exporting one C function, NAME_v1, that returns its
 * table of entry points; it links none of our symbols (errors come back as text), so it works
 * the same under the command, the tests and libvoxphantom.so. A module that must call us back
 * (the PETSc backend, fd_solver/vp_petsc_module.h) gets a table of those functions from NAME_v1's
 * argument. */
#ifndef VP_MODULE_H
#define VP_MODULE_H

#include "vp_error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The module's entry function NAME_v1 (e.g. "image_oiio"), loading libvp_NAME.so once per
 * process. Searched in this order: the folder $VP_MODULE_DIR; beside the object holding this
 * code, ../LIBDIR/voxphantom (the installed command in bin/) and voxphantom/ (the installed
 * library in lib/); the build tree's modules/ folder, for programs inside the build tree.
 * NULL with a one-line error naming the module and every place searched when it is nowhere or
 * does not load. Thread-safe. */
void *vp_module_entry(const char *name);

#ifdef __cplusplus
}
#endif
#endif
