/* The output folder of `voxphantom solve`: results.json, regions.csv, phi/E/J.nii.gz, fields.vdb
 * and the figures, written into a temporary folder beside the target and renamed into place
 * only when everything succeeded, so a failure leaves nothing behind. */
#include <cjson/cJSON.h>
#include <errno.h>
#include <ftw.h>
#include <libgen.h>
#include <math.h>
#include <strings.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "vp_fields_io.h"
#include "vp_log.h"
#include "vp_metrics_box.h"
#include "solve_box.h"
#include "solve_part.h"
#include "vp_petsc.h"
#include "vp_petsc_out.h"
#include "vp_solve.h"
#include "vp_solve_json.h"

/* The fields a solve can write, their files and units. */
static const struct {
    const char *name, *file, *descr, *units;
    unsigned bit;
    int ncomp;
} k_fields[] = {
    {"phi", "phi", "phi (V)", "V", VP_OUT_PHI, 1},
    {"E", "E", "E (V/m)", "V/m", VP_OUT_E, 3},
    {"J", "J", "J (A/m^2)", "A/m^2", VP_OUT_J, 3},
    {"magE", "magE", "|E| (V/m)", "V/m", VP_OUT_MAGE, 1},
};
#define N_FIELDS 4

static int rm_one(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb, (void)flag, (void)ftw;
    return remove(path);
}

static void rm_tree(const char *path) { nftw(path, rm_one, 16, FTW_DEPTH | FTW_PHYS); }

static cJSON *vec3(const double *x)
{
    return cJSON_CreateDoubleArray(x, 3);
}

/* JSON has no NaN: absent values are null. */
static void add_num(cJSON *o, const char *k, double v)
{
    if (isfinite(v)) cJSON_AddNumberToObject(o, k, v);
    else cJSON_AddNullToObject(o, k);
}

static cJSON *metric_json(const vp_metric_row *r, double J_in, int tissue)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "name", r->name);
    cJSON_AddNumberToObject(o, "id", r->id);
    if (tissue) add_num(o, "sigma_S_per_m", r->sigma);
    cJSON_AddNumberToObject(o, "voxels", (double)r->n_cells);
    cJSON_AddNumberToObject(o, "volume_mL", r->volume_m3 * 1e6);
    add_num(o, "Jz_avg_A_per_m2", r->jz_avg);
    add_num(o, "Jxy_avg_A_per_m2", r->jxy_avg);
    add_num(o, "Jz_avg_per_J_in", r->jz_avg / J_in);
    add_num(o, "Jxy_avg_per_J_in", r->jxy_avg / J_in);
    add_num(o, "E_mean_V_per_m", r->e_mean);
    add_num(o, "J_mean_A_per_m2", r->j_mean);
    if (tissue) {
        add_num(o, "power_W", r->power_W);
        add_num(o, "S", r->S);
        add_num(o, "S_resolve_20pct", r->S_fd);
    }
    return o;
}

void vp_solution_results_json(const vp_solution *sol, cJSON *root)
{
    cJSON_AddNumberToObject(root, "V0_V", sol->V0);
    cJSON_AddNumberToObject(root, "impedance_ohm", sol->impedance);
    cJSON_AddNumberToObject(root, "power_W", sol->power_W);
    cJSON_AddNumberToObject(root, "J_in_A_per_m2", sol->J_in);
    cJSON *tis = cJSON_AddArrayToObject(root, "tissues");
    double Ssum = 0;
    for (int r = 0; r < sol->metrics.n_tissue; r++) {
        if (sol->metrics.tissue[r].n_cells == 0) continue;
        cJSON_AddItemToArray(tis, metric_json(&sol->metrics.tissue[r], sol->J_in, 1));
        if (isfinite(sol->metrics.tissue[r].S)) Ssum += sol->metrics.tissue[r].S;
    }
    cJSON_AddNumberToObject(root, "S_sum", Ssum);
    cJSON *reg = cJSON_AddArrayToObject(root, "regions");
    for (int r = 0; r < sol->metrics.n_region; r++) cJSON_AddItemToArray(reg, metric_json(&sol->metrics.region[r], sol->J_in, 0));
    if (sol->metrics.have_gm) {
        cJSON *gm = cJSON_AddObjectToObject(root, "grey_matter");
        cJSON_AddNumberToObject(gm, "voxels", (double)sol->metrics.gm_cells);
        add_num(gm, "E_p95_V_per_m", sol->metrics.gm_p95);
        add_num(gm, "E_p99_V_per_m", sol->metrics.gm_p99);
        add_num(gm, "E_p99_9_V_per_m", sol->metrics.gm_p999);
        cJSON_AddNumberToObject(gm, "focality_50pct_mL", sol->metrics.gm_focal50_m3 * 1e6);
        cJSON_AddNumberToObject(gm, "focality_75pct_mL", sol->metrics.gm_focal75_m3 * 1e6);
    }
}

static vp_status write_results_json(const vp_solution *sol, const vp_labels *v, const vp_solve_config *c,
                                    const vp_solve_output_opts *o, const char *path, const double *t_write,
                                    const vp_grid *fg)
{
    cJSON *root = cJSON_CreateObject();
    cJSON *in = cJSON_AddObjectToObject(root, "input");
    if (o->input_path) cJSON_AddStringToObject(in, "labels", o->input_path);
    if (o->command_line) cJSON_AddStringToObject(in, "command", o->command_line);
    cJSON_AddItemToObject(in, "resolution_mm", cJSON_CreateDoubleArray(v->grid.spacing_mm, 3));
    cJSON *dom = cJSON_AddObjectToObject(in, "domain");
    int dims[3] = {sol->dom.grid.nx, sol->dom.grid.ny, sol->dom.grid.nz};
    cJSON_AddItemToObject(dom, "dims", cJSON_CreateIntArray(dims, 3));
    cJSON_AddItemToObject(dom, "origin_mm", vec3(sol->dom.grid.origin_mm));
    cJSON *fj = cJSON_AddObjectToObject(in, "fields");
    int fdims[3] = {fg->nx, fg->ny, fg->nz};
    cJSON_AddItemToObject(fj, "dims", cJSON_CreateIntArray(fdims, 3));
    cJSON_AddItemToObject(fj, "origin_mm", vec3(fg->origin_mm));
    cJSON_AddStringToObject(fj, "crop", o->crop == VP_CROP_HEAD ? "head" : "body");
    cJSON *fl = cJSON_AddArrayToObject(fj, "files");
    for (int f = 0; f < N_FIELDS; f++) {
        if (!(o->fields & k_fields[f].bit)) continue;
        char name[64];
        if (o->nifti) {
            snprintf(name, sizeof name, "%s%s", k_fields[f].file, o->nifti == 2 ? ".nii" : ".nii.gz");
            cJSON_AddItemToArray(fl, cJSON_CreateString(name));
        }
    }
    if (o->vdb && o->fields) cJSON_AddItemToArray(fl, cJSON_CreateString("fields.vdb"));
    if (o->hdf5 && o->fields) cJSON_AddItemToArray(fl, cJSON_CreateString("fields.h5"));
    cJSON_AddStringToObject(in, "bc", sol->bc == VP_BC_VOLTAGE ? "voltage" : "current");
    cJSON_AddStringToObject(in, "faces", c->faces == VP_FACES_SUBVOXEL ? "subvoxel" : "harmonic");
    cJSON_AddNumberToObject(in, "current_A", sol->I_in);
    cJSON *els = cJSON_AddArrayToObject(in, "montage");
    for (int e = 0; e < sol->n_el; e++) {
        const vp_electrode_state *s = &sol->el[e];
        cJSON *j = cJSON_CreateObject();
        cJSON_AddStringToObject(j, "name", s->spec.name);
        cJSON_AddStringToObject(j, "position", s->spec.position);
        cJSON_AddItemToObject(j, "position_mm", vec3(s->position_mm));
        cJSON_AddItemToObject(j, "skin_mm", vec3(s->pad.skin_mm));
        cJSON_AddItemToObject(j, "normal", vec3(s->pad.normal));
        cJSON_AddNumberToObject(j, "current_A", s->spec.current_A);
        cJSON_AddStringToObject(j, "shape", s->spec.pad.shape == VP_PAD_DISC ? "disc" : "rect");
        cJSON_AddItemToObject(j, "size_mm", cJSON_CreateDoubleArray(s->spec.pad.size_mm, s->spec.pad.shape == VP_PAD_DISC ? 1 : 2));
        cJSON_AddNumberToObject(j, "thickness_mm", s->spec.pad.thickness_mm);
        cJSON_AddNumberToObject(j, "angle_deg", s->spec.pad.angle_deg);
        cJSON_AddNumberToObject(j, "area_cm2", s->pad.area_m2 * 1e4);
        cJSON_AddNumberToObject(j, "contact_area_cm2", s->pad.contact_area_m2 * 1e4);
        cJSON_AddNumberToObject(j, "contact_faces", (double)s->pad.n_contact);
        cJSON_AddNumberToObject(j, "pad_voxels", (double)s->pad.n_pad);
        cJSON_AddNumberToObject(j, "voltage_V", s->voltage_V);
        cJSON_AddItemToArray(els, j);
    }
    cJSON *cond = cJSON_AddObjectToObject(in, "conductivities_S_per_m");
    for (int i = 0; i < sol->tissues.n; i++) cJSON_AddNumberToObject(cond, sol->tissues.rows[i].name, sol->tissues.rows[i].sigma);

    cJSON *sv = cJSON_AddObjectToObject(root, "solver");
    const vp_fd_stats *st = &sol->stats;
    cJSON_AddStringToObject(sv, "backend", c->backend == VP_BACKEND_PETSC ? "petsc" : "native");
    cJSON_AddNumberToObject(sv, "ranks", c->backend == VP_BACKEND_PETSC ? vp_petsc_size() : 1);
    cJSON_AddNumberToObject(sv, "solves", sol->n_solves);
    cJSON_AddNumberToObject(sv, "iterations", st->iterations);
    cJSON_AddNumberToObject(sv, "rel_residual", st->rel_residual);
    add_num(sv, "true_rel_residual", st->true_rel_residual);
    if (c->check_sensitivity) {
        cJSON *sr = cJSON_AddObjectToObject(sv, "sensitivity_resolves");
        cJSON_AddNumberToObject(sr, "solves", sol->sens_solves);
        cJSON_AddNumberToObject(sr, "iterations", sol->sens_iterations);
    }
    cJSON_AddBoolToObject(sv, "converged", st->converged);
    cJSON_AddNumberToObject(sv, "tol", c->solve.tol);
    cJSON_AddNumberToObject(sv, "max_iter", c->solve.max_iter);
    cJSON_AddNumberToObject(sv, "levels", st->levels);
    cJSON_AddNumberToObject(sv, "active_voxels", (double)st->n_active);
    cJSON_AddNumberToObject(sv, "floating_voxels", (double)sol->n_floating);
    cJSON_AddNumberToObject(sv, "floating_parts", sol->n_floating_parts);
    cJSON_AddNumberToObject(sv, "bytes", (double)st->bytes);
    add_num(sv, "bytes_per_active_voxel", st->n_active ? (double)st->bytes / (double)st->n_active : NAN);
    for (int q = 0; q < 2; q++) {
        /* wall seconds, and process CPU seconds of all threads (robust on a shared machine) */
        cJSON *tm = cJSON_AddObjectToObject(sv, q ? "cpu_s" : "time_s");
        const vp_solve_times *t = q ? &sol->cpu : &sol->times;
        cJSON_AddNumberToObject(tm, "domain", t->t_domain);
        cJSON_AddNumberToObject(tm, "pads", t->t_pads);
        cJSON_AddNumberToObject(tm, "assembly", t->t_assembly);
        cJSON_AddNumberToObject(tm, "solver_setup", t->t_setup);
        cJSON_AddNumberToObject(tm, "solver_solve", t->t_solve);
        cJSON_AddNumberToObject(tm, "fields", t->t_fields);
        cJSON_AddNumberToObject(tm, "metrics", t->t_metrics);
        cJSON_AddNumberToObject(tm, "total_without_output", t->t_domain + t->t_pads + t->t_assembly + t->t_setup +
                                                                t->t_solve + t->t_fields + t->t_metrics);
        cJSON_AddNumberToObject(tm, "sensitivity_resolves", t->t_sensitivity);
        cJSON_AddNumberToObject(tm, "write_fields", t_write[2 * q]);
        cJSON_AddNumberToObject(tm, "write_png", t_write[2 * q + 1]);
    }

    vp_solution_results_json(sol, root);
    char *txt = cJSON_Print(root);
    cJSON_Delete(root);
    if (!txt) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    FILE *fp = fopen(path, "wb");
    vp_status s = VP_OK;
    if (!fp || fputs(txt, fp) < 0 || fputc('\n', fp) < 0) s = vp_error_set(VP_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
    if (fp && fclose(fp) && !s) s = vp_error_set(VP_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
    free(txt);
    return s;
}

static vp_status write_regions_csv(const vp_solution *sol, const char *path)
{
    FILE *fp = fopen(path, "wb");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
    fprintf(fp, "region,id,voxels,volume_mL,Jz_avg_A_per_m2,Jxy_avg_A_per_m2,Jz_avg_per_J_in,Jxy_avg_per_J_in,E_mean_V_per_m,"
                "J_mean_A_per_m2\n");
    for (int r = 0; r < sol->metrics.n_region; r++) {
        const vp_metric_row *m = &sol->metrics.region[r];
        fprintf(fp, "%s,%u,%zu,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", m->name, (unsigned)m->id, m->n_cells, m->volume_m3 * 1e6,
                m->jz_avg, m->jxy_avg, m->jz_avg / sol->J_in, m->jxy_avg / sol->J_in, m->e_mean, m->j_mean);
    }
    if (ferror(fp) | fclose(fp)) return vp_error_set(VP_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
    return VP_OK;
}

void vp_solve_output_opts_default(vp_solve_output_opts *o)
{
    memset(o, 0, sizeof *o);
    o->png = 1;
    o->fields = VP_OUT_DEFAULT;
    o->nifti = 1;
    o->crop = VP_CROP_BODY;
}


vp_status vp_solve_fields_parse(const char *s, unsigned *bits)
{
    *bits = 0;
    if (strcmp(s, "none") == 0) return VP_OK;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", s);
    for (char *save = NULL, *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        int f = 0;
        while (f < N_FIELDS && strcasecmp(t, k_fields[f].name) != 0) f++;
        if (f == N_FIELDS) return vp_error_set(VP_ERR_ARG, "--fields: unknown field '%s' (phi, E, J, magE or none)", t);
        *bits |= k_fields[f].bit;
    }
    if (!*bits) return vp_error_set(VP_ERR_ARG, "--fields: '%s' names no field", s);
    return VP_OK;
}

/* The box the fields are written on: the stored cells of the solve (the conducting body and the
 * pads), or for the head the part of it above the brain's lowest voxel less 40 mm (chin and jaw
 * included, neck and shoulders not). */
static vp_status field_box(const vp_solution *sol, vp_crop crop, int lo[3], int hi[3])
{
    /* the whole system's box, known before the solve (a PETSc rank's system is its own box's);
     * with the labels read by box (no rank holds the whole domain) rank 0's box as it shared it,
     * and --crop head found over the ranks' own boxes after the solves: the check before the
     * solve is then an upper bound */
    const int boxed = !sol->dom.labels;
    if (boxed) vp_solve_part_conducting(sol, lo, hi, NULL);
    else vp_solve_conducting_box(sol, sol->sigma_of_id, lo, hi, NULL);
    if (crop != VP_CROP_HEAD) return VP_OK;
    static const char *const brain[] = {"grey_matter", "white_matter", "cerebellum", "brain", NULL};
    uint8_t *is = calloc(65536, 1);
    if (!is) return vp_error_set(VP_ERR_MEM, "fields: out of memory");
    int any = 0;
    for (int i = 0; brain[i]; i++) {
        const vp_tissue *t = vp_tissue_table_find_name(&sol->tissues, brain[i]);
        if (t) is[t->id] = 1, any = 1;
    }
    const vp_grid *g = &sol->dom.grid;
    int kmin = boxed ? vp_solve_part_lowest(sol, is, lo[2], hi[2]) : -1;
    if (kmin == -2) { /* before the solves */
        free(is);
        return VP_OK;
    }
    for (int k = lo[2]; k <= hi[2] && kmin < 0 && any && !boxed; k++)
        for (size_t q = vp_grid_index(g, 0, 0, k); q < vp_grid_index(g, 0, 0, k + 1) && kmin < 0; q++)
            if (is[sol->dom.labels[q]]) kmin = k;
    free(is);
    if (kmin < 0)
        return vp_error_set(VP_ERR_ARG, "--crop head: the volume has no brain tissue (grey_matter, white_matter, "
                                        "cerebellum or brain)");
    int k0 = kmin - (int)ceil(40.0 / g->spacing_mm[2]);
    if (k0 > lo[2]) lo[2] = k0;
    return VP_OK;
}

/* phi of the domain cells i0 .. i0 + n - 1 of row (j,k) (NAN outside the solve) */
static void phi_row(const vp_solution *sol, int j, int k, int i0, int n, float *out)
{
    int s0;
    size_t first;
    int len = vp_fd_system_row_span(sol->sys, j, k, &s0, &first);
    for (int t = 0; t < n; t++) {
        int i = i0 + t;
        out[t] = i >= s0 && i < s0 + len ? (float)sol->phi[first + (size_t)(i - s0)] : NAN;
    }
}

void vp_solve_fields_row(const vp_solution *sol, const vp_field_rows *fr, int j, int k, int i0, int n, float *const out[4],
                         float *J, float *E)
{
    if (out[0]) phi_row(sol, j, k, i0, n, out[0]);
    if (!out[1] && !out[2] && !out[3]) return;
    vp_field_rows_get(fr, j, k, i0, i0 + n, J, E);
    if (out[1]) memcpy(out[1], E, 3 * (size_t)n * sizeof *E);
    if (out[2]) memcpy(out[2], J, 3 * (size_t)n * sizeof *J);
    if (out[3]) vp_field_mage(E, n, out[3]);
}

#define SLAB 8

/* The chosen fields on the field box, slab by slab: each slab's rows computed in parallel, then
 * each file's slab compressed (slice by slice, in parallel) and written. */
/* The grid of the field files: the field box's cells, its first one domain cell lo. */
static vp_status fields_grid(const vp_solution *sol, const vp_solve_output_opts *o, vp_grid *fg, int lo[3])
{
    int hi[3];
    vp_status st = field_box(sol, o->crop, lo, hi);
    if (st) return st;
    const vp_grid *g = &sol->dom.grid;
    *fg = *g;
    fg->nx = hi[0] - lo[0] + 1, fg->ny = hi[1] - lo[1] + 1, fg->nz = hi[2] - lo[2] + 1;
    for (int a = 0; a < 3; a++) fg->origin_mm[a] = g->origin_mm[a] + lo[a] * g->spacing_mm[a];
    return VP_OK;
}

/* Under --backend petsc rank 0 alone writes NIfTI and .vdb files, which asks it to hold (once
 * the ranks hold only their parts: to gather) a whole field: refused above this many bytes of
 * the largest chosen field as float32 (VP_PETSC_GATHER_MAX_BYTES in the environment lowers it,
 * for tests). */
#define VP_PETSC_GATHER_MAX_BYTES (1ull << 30)

static vp_status gather_limit(const vp_solve_config *c, const vp_solve_output_opts *o, const vp_grid *fg)
{
    if (c->backend != VP_BACKEND_PETSC || !o->fields || (!o->nifti && !o->vdb)) return VP_OK;
    unsigned long long lim = VP_PETSC_GATHER_MAX_BYTES;
    const char *e = getenv("VP_PETSC_GATHER_MAX_BYTES");
    if (e && *e) lim = strtoull(e, NULL, 10);
    int nc = 1;
    for (int f = 0; f < N_FIELDS; f++)
        if ((o->fields & k_fields[f].bit) && k_fields[f].ncomp > nc) nc = k_fields[f].ncomp;
    const unsigned long long bytes = (unsigned long long)vp_grid_count(fg) * 4ull * (unsigned long long)nc;
    if (bytes <= lim) return VP_OK;
    return vp_error_set(VP_ERR_ARG,
                        "fields: a field of the %dx%dx%d field box is %.3g GB, over the %.3g GB rank 0 may gather for "
                        "NIfTI or .vdb under --backend petsc: use --fields-format hdf5 (written by every rank)",
                        fg->nx, fg->ny, fg->nz, bytes * 1e-9, lim * 1e-9);
}

vp_status vp_solve_output_prepare(vp_solution *sol, const vp_solve_config *c, const vp_solve_output_opts *o)
{
    vp_grid fg;
    int lo[3];
    vp_status st = fields_grid(sol, o, &fg, lo); /* (one pass over the domain, for the check and the box) */
    if (st || (st = gather_limit(c, o, &fg))) return st;
    if (c->backend != VP_BACKEND_NATIVE || !(o->fields & VP_OUT_MAGE) || (o->fields & (VP_OUT_E | VP_OUT_J)) ||
        (!o->nifti && !o->vdb))
        return VP_OK;
    const int n[3] = {fg.nx, fg.ny, fg.nz};
    return vp_solve_kept_want(sol, lo, n);
}

static vp_status write_fields(const vp_solution *sol, const vp_solve_output_opts *o, const char *dir, const vp_grid *fg,
                              const int lo[3])
{
    vp_status st = VP_OK;
    if (!o->fields || (!o->nifti && !o->vdb)) return VP_OK;
    const size_t nxy = (size_t)fg->nx * fg->ny, nslab = nxy * SLAB;
    const int fn[3] = {fg->nx, fg->ny, fg->nz};
    vp_nifti_stream *ns[N_FIELDS] = {NULL};
    vp_vdb_fields_writer *vw = NULL;
    float *buf[N_FIELDS] = {NULL};
    int vdb_of[N_FIELDS], nv = 0;
    vp_field vf[N_FIELDS];
    vp_field_rows *fr = NULL;
    for (int f = 0; f < N_FIELDS && !st; f++) {
        vdb_of[f] = -1;
        if (!(o->fields & k_fields[f].bit)) continue;
        if (!(buf[f] = malloc(nslab * (size_t)k_fields[f].ncomp * sizeof(float))))
            st = vp_error_set(VP_ERR_MEM, "fields: out of memory");
        if (!st && o->nifti) {
            char path[8400];
            snprintf(path, sizeof path, "%s/%s%s", dir, k_fields[f].file, o->nifti == 2 ? ".nii" : ".nii.gz");
            st = vp_nifti_stream_open(&ns[f], path, fg, k_fields[f].ncomp, k_fields[f].descr, 1);
        }
        if (o->vdb) {
            vf[nv] = (vp_field){k_fields[f].name, k_fields[f].ncomp, NULL, k_fields[f].units};
            vdb_of[f] = nv++;
        }
    }
    if (!st && o->vdb) {
        char path[8400];
        snprintf(path, sizeof path, "%s/fields.vdb", dir);
        st = vp_vdb_fields_open(&vw, path, fg, vf, nv);
    }
    if (!st) st = vp_field_rows_init(sol, &fr);
    for (int k0 = 0; k0 < fg->nz && !st; k0 += SLAB) {
        const int nk = k0 + SLAB <= fg->nz ? SLAB : fg->nz - k0;
        int oom = 0;
#pragma omp parallel reduction(| : oom)
        {
            float *J = malloc(6 * (size_t)fg->nx * sizeof *J), *E = J ? J + 3 * (size_t)fg->nx : NULL;
            oom = !J;
#pragma omp for schedule(dynamic, 4)
            for (int r = 0; r < nk * fg->ny; r++) {
                if (!J) continue;
                const int kk = r / fg->ny, jj = r % fg->ny, j = lo[1] + jj, k = lo[2] + k0 + kk;
                const size_t at = (size_t)kk * nxy + (size_t)jj * fg->nx;
                float *const out[4] = {buf[0] ? buf[0] + at : NULL, buf[1] ? buf[1] + 3 * at : NULL,
                                       buf[2] ? buf[2] + 3 * at : NULL, buf[3] ? buf[3] + at : NULL};
                const float *kept = vp_solve_kept_row(sol, lo, fn, j, k); /* |E| alone: from the metrics pass */
                if (!kept) vp_solve_fields_row(sol, fr, j, k, lo[0], fg->nx, out, J, E);
                else {
                    if (out[0]) phi_row(sol, j, k, lo[0], fg->nx, out[0]);
                    memcpy(out[3], kept, (size_t)fg->nx * sizeof *kept);
                }
            }
            free(J);
        }
        if (oom) {
            st = vp_error_set(VP_ERR_MEM, "fields: out of memory");
            break;
        }
        /* each NIfTI stream compresses its slab's slices on all threads; the .vdb after them */
        for (int f = 0; f < N_FIELDS && !st; f++)
            if (ns[f]) st = vp_nifti_stream_slab(ns[f], buf[f], nk);
        for (int f = 0; f < N_FIELDS && !st && vw; f++)
            if (vdb_of[f] >= 0) st = vp_vdb_fields_slab(vw, vdb_of[f], k0, nk, buf[f]);
    }
    for (int f = 0; f < N_FIELDS; f++) {
        if (ns[f] && !st) st = vp_nifti_stream_close(ns[f]);
        else if (ns[f]) vp_nifti_stream_abort(ns[f]);
        free(buf[f]);
    }
    if (vw && !st) st = vp_vdb_fields_close(vw);
    else if (vw) vp_vdb_fields_abort(vw);
    vp_field_rows_free(fr);
    return st;
}

vp_status vp_solve_write(const vp_solution *sol, const vp_labels *v, const vp_solve_config *c,
                         const vp_solve_output_opts *o, const char *out_dir)
{
    char parent[4096], base[1024], tmp[6000], old[6000], path[6100];
    struct stat sb;
    vp_solution whole;
    memset(&whole, 0, sizeof whole);
    /* several ranks: rank 0 makes the folder and writes the files of one writer, every rank its
     * part of fields.h5; each step ends with every rank learning whether any failed */
    const int r0 = vp_petsc_rank() == 0;
    vp_status st = VP_OK;
    if (o->hdf5 && o->fields && c->backend != VP_BACKEND_PETSC)
        return vp_error_set(VP_ERR_ARG, "--fields-format hdf5: written by the PETSc backend only (--backend petsc under "
                                        "mpirun); the native solve writes nifti, nii or vdb");
    if (strlen(out_dir) >= sizeof parent) return vp_error_set(VP_ERR_ARG, "%s: path too long", out_dir);
    long pid = (long)getpid(); /* rank 0's: the ranks write into one temporary folder */
    if (vp_petsc_size() > 1) vp_petsc_bcast_long(&pid);
    snprintf(parent, sizeof parent, "%s", out_dir);
    snprintf(base, sizeof base, "%s", out_dir);
    snprintf(tmp, sizeof tmp, "%s/.vp-tmp-%ld-%s", dirname(parent), pid, basename(base));
    snprintf(parent, sizeof parent, "%s", out_dir);
    snprintf(old, sizeof old, "%s/.vp-old-%ld-%s", dirname(parent), pid, basename(base));
    if (r0 && stat(out_dir, &sb) == 0) {
        snprintf(path, sizeof path, "%s/results.json", out_dir);
        struct stat rb;
        if (!S_ISDIR(sb.st_mode) || (stat(path, &rb) != 0 && rmdir(out_dir) != 0 && errno != ENOENT))
            st = vp_error_set(VP_ERR_IO, "%s: exists and is not an earlier solve output (remove it or choose another -o/--output)",
                              out_dir);
    }
    vp_grid fg;
    int flo[3];
    if ((st = vp_petsc_agree(st)) || (st = vp_petsc_agree(fields_grid(sol, o, &fg, flo))) ||
        (st = vp_petsc_agree(gather_limit(c, o, &fg))))
        return st;
    if (r0 && mkdir(tmp, 0777) != 0) st = vp_error_set(VP_ERR_IO, "%s: cannot create: %s", tmp, strerror(errno));
    if ((st = vp_petsc_agree(st))) return st;
    double tw[4] = {0, 0, 0, 0}, t0 = vp_time_now(), c0 = vp_fd_cpu_now(); /* wall, wall, cpu, cpu */
    /* several ranks: rank 0 writes NIfTI, .vdb and figures from a whole view (vp_petsc_out.h) */
    if (((o->fields && (o->nifti || o->vdb)) || o->png) && (st = vp_solve_whole_view(sol, &whole))) goto fail;
    const vp_solution *ws = whole.sys ? &whole : sol;
    snprintf(path, sizeof path, "%s/regions.csv", tmp);
    if (r0 && !(st = write_regions_csv(sol, path))) st = write_fields(ws, o, tmp, &fg, flo);
    if ((st = vp_petsc_agree(st))) goto fail;
    if (o->hdf5 && o->fields) {
        snprintf(path, sizeof path, "%s/fields.h5", tmp);
        if ((st = vp_petsc_write_fields_h5(sol, &fg, flo, o->fields, path))) goto fail;
    }
    tw[0] = vp_time_now() - t0, tw[2] = vp_fd_cpu_now() - c0;
    t0 = vp_time_now(), c0 = vp_fd_cpu_now();
    if (r0 && o->png) st = vp_solve_figures(ws, tmp);
    vp_solve_whole_view_free(&whole);
    if ((st = vp_petsc_agree(st))) goto fail;
    tw[1] = vp_time_now() - t0, tw[3] = vp_fd_cpu_now() - c0;
    if (!r0) return vp_petsc_agree(VP_OK); /* rank 0's results.json and rename */
    snprintf(path, sizeof path, "%s/results.json", tmp);
    if ((st = write_results_json(sol, v, c, o, path, tw, &fg))) goto fail_r0;
    /* into place: an earlier output is moved aside first and removed after */
    int had_old = stat(out_dir, &sb) == 0;
    if (had_old && rename(out_dir, old) != 0) {
        st = vp_error_set(VP_ERR_IO, "%s: cannot replace: %s", out_dir, strerror(errno));
        goto fail_r0;
    }
    if (rename(tmp, out_dir) != 0) {
        st = vp_error_set(VP_ERR_IO, "%s: cannot create: %s", out_dir, strerror(errno));
        if (had_old) rename(old, out_dir);
        goto fail_r0;
    }
    if (had_old) rm_tree(old);
    vp_log_debug("solve: wrote %s (fields %.2f s, figures %.2f s)", out_dir, tw[0], tw[1]);
    return vp_petsc_agree(VP_OK);
fail:
    vp_solve_whole_view_free(&whole);
    if (r0) rm_tree(tmp);
    return st;
fail_r0: /* after the others' last step: they learn it here */
    rm_tree(tmp);
    return vp_petsc_agree(st);
}
