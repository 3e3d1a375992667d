/* The entry of libvp_petsc.so (vp_petsc_module.h): petsc_v1 takes the program's table and returns
 * the backend's. The program's functions the backend calls are defined here as calls through the
 * program's table (core/vp_module_host.h); the module's version script keeps them, like
 * everything but petsc_v1, local to the module. */
#include "vp_petsc_module.h"

VP_MODULE_ENTRY(petsc, VP_PETSC_MODULE_FUNCS)

VP_FORWARD(void *, vp_calloc_huge, (size_t n, size_t size), (n, size))
VP_FORWARD(double, vp_time_now, (void), ())
VP_FORWARD(double, vp_fd_cpu_now, (void), ())
VP_FORWARD_VOID(vp_fd_solve_opts_default, (vp_fd_solve_opts *o), (o))
VP_FORWARD_VOID(vp_fd_system_box, (const vp_fd_system *s, int lo[3], int hi[3]), (s, lo, hi))
VP_FORWARD_VOID(vp_fd_system_clear_bc, (vp_fd_system *s), (s))
VP_FORWARD(double, vp_fd_system_face, (const vp_fd_system *s, int axis, size_t cell), (s, axis, cell))
VP_FORWARD_VOID(vp_fd_system_free, (vp_fd_system *s), (s))
VP_FORWARD(size_t, vp_fd_system_index, (const vp_fd_system *s, size_t cell), (s, cell))
VP_FORWARD(int, vp_fd_system_row_span, (const vp_fd_system *s, int j, int k, int *i0, size_t *first),
           (s, j, k, i0, first))
VP_FORWARD(size_t, vp_fd_system_size, (const vp_fd_system *s), (s))
VP_FORWARD(vp_status, vp_fd_problem_setup_dist, (vp_fd_system *s, const vp_fd_problem_dist *d, vp_fd_problem *P),
           (s, d, P))
VP_FORWARD_VOID(vp_fd_problem_output, (const vp_fd_system *s, const vp_fd_problem *P, double *x, double *xout),
                (s, P, x, xout))
VP_FORWARD_VOID(vp_fd_problem_free, (vp_fd_problem *P), (P))
VP_FORWARD(vp_status, vp_field_rows_init, (const vp_solution *sol, vp_field_rows **fr), (sol, fr))
VP_FORWARD_VOID(vp_field_rows_get, (const vp_field_rows *fr, int j, int k, int i0, int i1, float *J, float *E),
                (fr, j, k, i0, i1, J, E))
VP_FORWARD_VOID(vp_field_rows_free, (vp_field_rows *fr), (fr))
VP_FORWARD(const vp_domain *, vp_solve_domain_view, (const vp_solution *sol, const vp_geometry **geo, int lo[3]),
           (sol, geo, lo))
VP_FORWARD_VOID(vp_solve_fields_row,
                (const vp_solution *sol, const vp_field_rows *fr, int j, int k, int i0, int n, float *const out[4],
                 float *J, float *E),
                (sol, fr, j, k, i0, n, out, J, E))
VP_FORWARD(vp_status, vp_solve_power_box,
           (vp_solution *sol, const int lo[3], const int hi[3], const vp_metrics_reduce *red), (sol, lo, hi, red))
VP_FORWARD(vp_status, vp_solve_metrics_box,
           (vp_solution *sol, const vp_labels *v, const vp_metrics_box *b, const vp_metrics_reduce *red),
           (sol, v, b, red))
VP_FORWARD_VOID(vp_mg_level_ijk, (const vp_mg_level *L, size_t s, int ijk[3]), (L, s, ijk))
