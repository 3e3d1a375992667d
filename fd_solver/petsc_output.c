/* The fields of a PETSc solve written in parallel (vp_petsc_out.h): a DMDA over the field box,
 * one part per rank (its own box's, vp_petsc_own_box), each rank filling its part's vectors row
 * by row with the native field code (vp_solve_fields_row) and PETSc's HDF5 viewer (parallel HDF5, MPI-IO) writing every rank's
 * part into one file; and the test hook that kills a rank mid-solve. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <petscdmda.h>
#include <petscksp.h>
#include <petscviewerhdf5.h>

#include "petsc_op.h"
#include "vp_petsc.h"
#include "vp_petsc_out.h"

static const struct {
    const char *name, *units;
    unsigned bit;
    int ncomp;
} k_h5[4] = {{"phi", "V", VP_OUT_PHI, 1}, {"E", "V/m", VP_OUT_E, 3}, {"J", "A/m^2", VP_OUT_J, 3}, {"magE", "V/m", VP_OUT_MAGE, 1}};

static PetscErrorCode write_attr_d(PetscViewer vw, const char *parent, const char *name, double x)
{
    return PetscViewerHDF5WriteAttribute(vw, parent, name, PETSC_DOUBLE, &x);
}

/* The field box's DMDA (cells lo .. lo + n - 1 of the grid), split as the ranks' own boxes
 * (vp_petsc_own_box) where each of them holds part of it along every axis, so that every rank
 * fills its own part; *own_lo, *own_hi: this rank's own box clipped to the field box. */
static PetscErrorCode field_dmda(const int lo[3], const int n[3], DM *da, int own_lo[3], int own_hi[3])
{
    const vp_petsc_op *op = vp_petsc_op_current();
    PetscInt np[3], *l[3] = {NULL, NULL, NULL};
    int fit = 1;
    for (int a = 0; a < 3; a++) {
        int q, me, *start;
        PetscCall(vp_petsc_op_axis(op, a, &q, &start, &me));
        np[a] = q;
        PetscCall(PetscMalloc1(q, &l[a]));
        for (int p = 0; p < q; p++) {
            const int s0 = start[p] > lo[a] ? start[p] : lo[a], s1 = start[p + 1] < lo[a] + n[a] ? start[p + 1] : lo[a] + n[a];
            l[a][p] = s1 > s0 ? s1 - s0 : 0;
            fit &= l[a][p] > 0;
            if (p == me) own_lo[a] = s0, own_hi[a] = s1 > s0 ? s1 : s0;
        }
        free(start);
    }
    /* else PETSc's split: the parts that fall outside a rank's box are sent to their owners */
    PetscCall(DMDACreate3d(PETSC_COMM_WORLD, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DMDA_STENCIL_STAR, n[0], n[1],
                           n[2], fit ? np[0] : PETSC_DECIDE, fit ? np[1] : PETSC_DECIDE, fit ? np[2] : PETSC_DECIDE, 1, 0,
                           fit ? l[0] : NULL, fit ? l[1] : NULL, fit ? l[2] : NULL, da));
    for (int a = 0; a < 3; a++) PetscCall(PetscFree(l[a]));
    return DMSetUp(*da);
}

static PetscErrorCode write_h5(const vp_solution *sol, const vp_grid *fg, const int lo[3], unsigned fields,
                               const char *path)
{
    DM da[2] = {NULL, NULL}; /* 1 and 3 values per cell, the same parts */
    Vec vec[4] = {NULL, NULL, NULL, NULL};
    PetscViewer vw;
    const int n[3] = {fg->nx, fg->ny, fg->nz};
    int olo[3], ohi[3];
    PetscCall(field_dmda(lo, n, &da[0], olo, ohi));
    PetscCall(DMDACreateCompatibleDMDA(da[0], 3, &da[1]));
    for (int f = 0; f < 4; f++) {
        if (!(fields & k_h5[f].bit)) continue;
        PetscCall(DMCreateGlobalVector(da[k_h5[f].ncomp == 3], &vec[f]));
        PetscCall(PetscObjectSetName((PetscObject)vec[f], k_h5[f].name));
        PetscCall(VecSet(vec[f], NAN));
    }
    /* this rank's rows of its own box, by the field code every writer uses */
    vp_petsc_numbering N;
    PetscCall(vp_petsc_numbering_init(da[0], &N));
    const int xm = ohi[0] > olo[0] ? ohi[0] - olo[0] : 0;
    vp_field_rows *fr = NULL;
    float *buf = malloc((size_t)(xm > 0 ? xm : 1) * 14 * sizeof *buf);
    PetscInt *idx = malloc((size_t)(xm > 0 ? xm : 1) * sizeof *idx);
    PetscScalar *val = malloc((size_t)(xm > 0 ? xm : 1) * 3 * sizeof *val);
    if (!buf || !idx || !val || vp_field_rows_init(sol, &fr)) SETERRQ(PETSC_COMM_SELF, PETSC_ERR_MEM, "fields: out of memory");
    float *out[4] = {NULL, NULL, NULL, NULL}, *J = buf + 8 * (size_t)xm, *E = J + 3 * (size_t)xm;
    for (int f = 0, at = 0; f < 4; f++)
        if (vec[f]) out[f] = buf + at, at += k_h5[f].ncomp * xm;
    for (int k = olo[2]; k < ohi[2] && xm; k++)
        for (int j = olo[1]; j < ohi[1]; j++) {
            if (sol->sys) vp_solve_fields_row(sol, fr, j, k, olo[0], xm, out, J, E);
            for (int i = 0; i < xm; i++) {
                const PetscInt t[3] = {olo[0] + i - lo[0], j - lo[1], k - lo[2]};
                idx[i] = vp_petsc_numbering_at(&N, t);
            }
            for (int f = 0; f < 4; f++) {
                if (!vec[f]) continue;
                const size_t nv = (size_t)k_h5[f].ncomp * (size_t)xm;
                for (size_t q = 0; q < nv; q++) val[q] = sol->sys ? out[f][q] : NAN;
                PetscCall(VecSetValuesBlocked(vec[f], xm, idx, val, INSERT_VALUES));
            }
        }
    free(buf), free(idx), free(val);
    vp_field_rows_free(fr);
    vp_petsc_numbering_free(&N);
    for (int f = 0; f < 4; f++) {
        if (!vec[f]) continue;
        PetscCall(VecAssemblyBegin(vec[f]));
        PetscCall(VecAssemblyEnd(vec[f]));
    }
    PetscCall(PetscViewerHDF5Open(PETSC_COMM_WORLD, path, FILE_MODE_WRITE, &vw));
    /* float32 on disk, as the NIfTI files (the fields are float32 values), in collective MPI-IO */
    PetscCall(PetscViewerHDF5SetSPOutput(vw, PETSC_TRUE));
    PetscCall(PetscViewerHDF5SetCollective(vw, PETSC_TRUE));
    for (int f = 0; f < 4; f++) {
        if (!vec[f]) continue;
        PetscCall(VecView(vec[f], vw));
        char ds[16];
        snprintf(ds, sizeof ds, "/%s", k_h5[f].name);
        PetscCall(PetscViewerHDF5WriteAttribute(vw, ds, "units", PETSC_STRING, k_h5[f].units));
    }
    /* the grid: voxel centre (i, j, k) at origin_mm + (i, j, k) spacing_mm, RAS+ mm; the datasets
     * are indexed [k][j][i] (x fastest) */
    static const char axis[3] = {'x', 'y', 'z'};
    const int dims[3] = {fg->nx, fg->ny, fg->nz};
    char name[32], aff[512];
    for (int a = 0; a < 3; a++) {
        snprintf(name, sizeof name, "n%c", axis[a]);
        PetscInt n = dims[a];
        PetscCall(PetscViewerHDF5WriteAttribute(vw, "/", name, PETSC_INT, &n));
        snprintf(name, sizeof name, "origin_mm_%c", axis[a]);
        PetscCall(write_attr_d(vw, "/", name, fg->origin_mm[a]));
        snprintf(name, sizeof name, "spacing_mm_%c", axis[a]);
        PetscCall(write_attr_d(vw, "/", name, fg->spacing_mm[a]));
    }
    const double m[16] = {fg->spacing_mm[0], 0, 0, fg->origin_mm[0], 0, fg->spacing_mm[1], 0, fg->origin_mm[1],
                          0, 0, fg->spacing_mm[2], fg->origin_mm[2], 0, 0, 0, 1};
    size_t len = 0;
    for (int q = 0; q < 16; q++) len += (size_t)snprintf(aff + len, sizeof aff - len, q ? " %.17g" : "%.17g", m[q]);
    PetscCall(PetscViewerHDF5WriteAttribute(vw, "/", "affine_voxel_to_ras_mm", PETSC_STRING, aff));
    PetscCall(PetscViewerHDF5WriteAttribute(vw, "/", "index_order", PETSC_STRING, "[k][j][i], i along x (fastest)"));
    PetscCall(PetscViewerDestroy(&vw));
    for (int f = 0; f < 4; f++) PetscCall(VecDestroy(&vec[f]));
    PetscCall(DMDestroy(&da[1]));
    PetscCall(DMDestroy(&da[0]));
    return 0;
}

vp_status vp_petsc_write_fields_h5(const vp_solution *sol, const vp_grid *fg, const int lo[3], unsigned fields,
                                   const char *path)
{
    if (write_h5(sol, fg, lo, fields, path))
        return vp_petsc_agree(vp_error_set(VP_ERR_IO, "%s: cannot write the fields (PETSc's message above)", path));
    return vp_petsc_agree(VP_OK);
}

/* VP_TEST_KILL_RANK=R:IT: rank R raises SIGKILL at iteration IT (vp_petsc_out.h) */
static int g_kill_at = -1;

static PetscErrorCode kill_monitor(KSP ksp, PetscInt it, PetscReal rnorm, void *ctx)
{
    (void)ksp, (void)rnorm, (void)ctx;
    if (it == g_kill_at) raise(SIGKILL);
    return 0;
}

vp_status vp_petsc_test_hook(void *ksp)
{
    const char *e = getenv("VP_TEST_KILL_RANK");
    int r, it;
    if (!e || sscanf(e, "%d:%d", &r, &it) != 2 || r != vp_petsc_rank() || g_kill_at >= 0) return VP_OK;
    g_kill_at = it;
    if (KSPMonitorSet((KSP)ksp, kill_monitor, NULL, NULL)) return vp_error_set(VP_ERR_INTERNAL, "VP_TEST_KILL_RANK: no monitor");
    return VP_OK;
}
