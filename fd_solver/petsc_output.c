/* The fields of a PETSc solve written in parallel (vp_petsc_out.h): a DMDA over the field box,
 * one part per rank, each rank filling its part's vectors row by row with the native field code
 * (vp_solve_fields_row) and PETSc's HDF5 viewer (parallel HDF5, MPI-IO) writing every rank's
 * part into one file; and the test hook that kills a rank mid-solve. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <petscdmda.h>
#include <petscksp.h>
#include <petscviewerhdf5.h>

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

static PetscErrorCode write_h5(const vp_solution *sol, const vp_grid *fg, const int lo[3], unsigned fields,
                               const char *path)
{
    DM da[2] = {NULL, NULL}; /* 1 and 3 values per cell, the same parts */
    Vec vec[4] = {NULL, NULL, NULL, NULL};
    PetscScalar *arr[4] = {NULL, NULL, NULL, NULL};
    PetscViewer vw;
    PetscCall(DMDACreate3d(PETSC_COMM_WORLD, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DM_BOUNDARY_NONE, DMDA_STENCIL_STAR, fg->nx,
                           fg->ny, fg->nz, PETSC_DECIDE, PETSC_DECIDE, PETSC_DECIDE, 1, 0, NULL, NULL, NULL, &da[0]));
    PetscCall(DMSetUp(da[0]));
    PetscCall(DMDACreateCompatibleDMDA(da[0], 3, &da[1]));
    PetscInt xs, ys, zs, xm, ym, zm;
    PetscCall(DMDAGetCorners(da[0], &xs, &ys, &zs, &xm, &ym, &zm));
    for (int f = 0; f < 4; f++) {
        if (!(fields & k_h5[f].bit)) continue;
        PetscCall(DMCreateGlobalVector(da[k_h5[f].ncomp == 3], &vec[f]));
        PetscCall(PetscObjectSetName((PetscObject)vec[f], k_h5[f].name));
        PetscCall(VecGetArray(vec[f], &arr[f]));
    }
    /* this rank's rows of the box, by the field code every writer uses */
    vp_field_rows *fr = NULL;
    float *buf = malloc((size_t)(xm > 0 ? xm : 1) * 14 * sizeof *buf);
    if (!buf || vp_field_rows_init(sol, &fr)) SETERRQ(PETSC_COMM_SELF, PETSC_ERR_MEM, "fields: out of memory");
    float *out[4] = {NULL, NULL, NULL, NULL}, *J = buf + 8 * (size_t)xm, *E = J + 3 * (size_t)xm;
    for (int f = 0, at = 0; f < 4; f++)
        if (vec[f]) out[f] = buf + at, at += k_h5[f].ncomp * (int)xm;
    for (PetscInt k = 0; k < zm; k++)
        for (PetscInt j = 0; j < ym; j++) {
            vp_solve_fields_row(sol, fr, lo[1] + (int)(ys + j), lo[2] + (int)(zs + k), lo[0] + (int)xs, (int)xm, out, J, E);
            const size_t row = (size_t)xm * ((size_t)j + (size_t)ym * (size_t)k);
            for (int f = 0; f < 4; f++)
                if (vec[f])
                    for (size_t q = 0; q < (size_t)(k_h5[f].ncomp * xm); q++) arr[f][k_h5[f].ncomp * row + q] = out[f][q];
        }
    free(buf);
    vp_field_rows_free(fr);
    PetscCall(PetscViewerHDF5Open(PETSC_COMM_WORLD, path, FILE_MODE_WRITE, &vw));
    /* float32 on disk, as the NIfTI files (the fields are float32 values), in collective MPI-IO */
    PetscCall(PetscViewerHDF5SetSPOutput(vw, PETSC_TRUE));
    PetscCall(PetscViewerHDF5SetCollective(vw, PETSC_TRUE));
    for (int f = 0; f < 4; f++) {
        if (!vec[f]) continue;
        PetscCall(VecRestoreArray(vec[f], &arr[f]));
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
