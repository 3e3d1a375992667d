/* The benchmark models of bench/solver: the 4-shell sphere (80/83/89/95 mm, 0.33/1.79/0.01/0.43
 * S/m) and the procedural head phantom (vp_phantom_head), as per-cell conductivities, with 20 mm
 * Dirichlet pads (1 V / 0 V) on the surface cells around the vertex and the nasion landmarks. */
#ifndef BENCH_MODEL_H
#define BENCH_MODEL_H

#include <stddef.h>

typedef struct {
    int n[3];
    double h;      /* m */
    float *sigma;  /* per cell */
    size_t *pad;   /* pad cells and their voltages */
    double *pad_v;
    int npad;
} bench_model;

/* kind "shell" or "head" at res_mm; 0 on success, -1 (message on stderr) otherwise */
int bench_model_make(bench_model *m, const char *kind, double res_mm);
void bench_model_free(bench_model *m);

#endif
