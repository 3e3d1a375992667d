/* The PETSc backend as a module (core/vp_module.h): libvp_petsc.so holds fd_solver/petsc_*.c
 * (PETSc, MPI and the ~55 shared libraries behind them) and fd_solver/petsc_module.c, so that only
 * `solve --backend petsc` loads them; fd_solver/petsc_load.c loads it on vp_petsc_init and
 * implements vp_petsc.h and vp_petsc_out.h for the rest of the program through its table.
 *
 * Unlike the other modules, the backend calls the solver back (its sub-box systems, problems,
 * field rows and metrics are the native code's): the program hands it the table of those
 * functions, and petsc_module.c defines each of them in the module as a call through that
 * table, so petsc_*.c read the same whether linked into the program or loaded. A function the
 * backend starts to call must be added to VP_PETSC_HOST_FUNCS (and forwarded in petsc_module.c):
 * the module is linked with --no-undefined, so a missing one is a link error. */
#ifndef VP_PETSC_MODULE_H
#define VP_PETSC_MODULE_H

#include "solve_part.h" /* vp_solve_domain_view */
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_metrics_box.h"
#include "vp_mg.h"
#include "vp_module_host.h"
#include "vp_petsc.h"
#include "vp_petsc_out.h"

/* The program's functions the backend calls (besides vp_error_set and vp_log, which cross as
 * formatted text). */
#define VP_PETSC_HOST_FUNCS(X)                                                                                          \
    X(vp_calloc_huge) X(vp_time_now) X(vp_fd_cpu_now) X(vp_fd_solve_opts_default) X(vp_fd_system_box)                  \
    X(vp_fd_system_clear_bc) X(vp_fd_system_face) X(vp_fd_system_free) X(vp_fd_system_index) X(vp_fd_system_row_span) \
    X(vp_fd_system_size) X(vp_fd_problem_setup_dist) X(vp_fd_problem_output) X(vp_fd_problem_free)                    \
    X(vp_field_rows_init) X(vp_field_rows_get) X(vp_field_rows_free) X(vp_solve_domain_view) X(vp_solve_fields_row)   \
    X(vp_solve_power_box) X(vp_solve_metrics_box) X(vp_mg_level_ijk)

/* The backend's functions the program calls (vp_petsc.h, vp_petsc_out.h). */
#define VP_PETSC_MODULE_FUNCS(X)                                                                                        \
    X(vp_petsc_init) X(vp_petsc_finalize) X(vp_petsc_rank) X(vp_petsc_size) X(vp_petsc_agree) X(vp_petsc_bcast)        \
    X(vp_petsc_gather_bytes) X(vp_petsc_solve_box) X(vp_petsc_values) X(vp_petsc_combine) X(vp_petsc_gather)           \
    X(vp_petsc_release) X(vp_petsc_own_box) X(vp_petsc_box_potential) X(vp_petsc_components) X(vp_petsc_power)         \
    X(vp_petsc_metrics) X(vp_petsc_sum) X(vp_petsc_bcast_long) X(vp_petsc_write_fields_h5)

/* vp_petsc_host, vp_petsc_table and the entry's type vp_petsc_entry, found by name:
 * "petsc" -> petsc_v1 */
VP_MODULE_TABLES(petsc, VP_PETSC_HOST_FUNCS, VP_PETSC_MODULE_FUNCS)

#endif
