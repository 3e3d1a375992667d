/* The output folder of `voxphantom solve`: results.json, regions.csv, phi/E/J.nii.gz, fields.vdb
 * and the figures, written into a temporary folder beside the target and renamed into place
 * only when everything succeeded, so a failure leaves nothing behind. */
#include <cjson/cJSON.h>
#include <errno.h>
#include <ftw.h>
#include <libgen.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "vp_fields_io.h"
#include "vp_log.h"
#include "vp_solve.h"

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

static vp_status write_results_json(const vp_solution *sol, const vp_labels *v, const vp_solve_config *c,
                                    const vp_solve_output_opts *o, const char *path, const double *t_write)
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
        cJSON_AddNumberToObject(j, "contact_faces", (double)s->pad.n_contact);
        cJSON_AddNumberToObject(j, "pad_voxels", (double)s->pad.n_pad);
        cJSON_AddNumberToObject(j, "voltage_V", s->voltage_V);
        cJSON_AddItemToArray(els, j);
    }
    cJSON *cond = cJSON_AddObjectToObject(in, "conductivities_S_per_m");
    for (int i = 0; i < sol->tissues.n; i++) cJSON_AddNumberToObject(cond, sol->tissues.rows[i].name, sol->tissues.rows[i].sigma);

    cJSON *sv = cJSON_AddObjectToObject(root, "solver");
    const vp_fd_stats *st = &sol->stats;
    cJSON_AddNumberToObject(sv, "solves", sol->n_solves);
    cJSON_AddNumberToObject(sv, "iterations", st->iterations);
    cJSON_AddNumberToObject(sv, "rel_residual", st->rel_residual);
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

/* phi, E, J as NIfTI and the three in fields.vdb: four independent files (gzip and blosc are
 * single-threaded), written concurrently, one thread each. The error message is per thread:
 * the first failure's is set again on the caller's thread. */
static vp_status write_fields(const vp_solution *sol, const char *dir)
{
    size_t n = vp_grid_count(&sol->dom.grid);
    float *phi = vp_malloc_huge(n * sizeof(float));
    if (!phi) return vp_error_set(VP_ERR_MEM, "fields: out of memory");
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n; i++) phi[i] = (float)sol->phi[i];
    const vp_grid *g = &sol->dom.grid;
    vp_status st[4] = {VP_OK, VP_OK, VP_OK, VP_OK};
    char msg[4][1024];
#pragma omp parallel sections
    {
#pragma omp section
        {
            char path[8400];
            snprintf(path, sizeof path, "%s/phi.nii.gz", dir);
            if ((st[0] = vp_nifti_write_scalar(path, g, phi, "phi (V)"))) snprintf(msg[0], sizeof msg[0], "%s", vp_error_message());
        }
#pragma omp section
        {
            char path[8400];
            snprintf(path, sizeof path, "%s/E.nii.gz", dir);
            if ((st[1] = vp_nifti_write_vector(path, g, sol->E, "E (V/m)"))) snprintf(msg[1], sizeof msg[1], "%s", vp_error_message());
        }
#pragma omp section
        {
            char path[8400];
            snprintf(path, sizeof path, "%s/J.nii.gz", dir);
            if ((st[2] = vp_nifti_write_vector(path, g, sol->J, "J (A/m^2)"))) snprintf(msg[2], sizeof msg[2], "%s", vp_error_message());
        }
#pragma omp section
        {
            char path[8400];
            vp_field f[3] = {{"phi", 1, phi, "V"}, {"E", 3, sol->E, "V/m"}, {"J", 3, sol->J, "A/m^2"}};
            snprintf(path, sizeof path, "%s/fields.vdb", dir);
            if ((st[3] = vp_vdb_write_fields(path, g, f, 3))) snprintf(msg[3], sizeof msg[3], "%s", vp_error_message());
        }
    }
    free(phi);
    for (int q = 0; q < 4; q++)
        if (st[q]) return vp_error_set(st[q], "%s", msg[q]);
    return VP_OK;
}

vp_status vp_solve_write(const vp_solution *sol, const vp_labels *v, const vp_solve_config *c,
                         const vp_solve_output_opts *o, const char *out_dir)
{
    char parent[4096], base[1024], tmp[6000], old[6000], path[6100];
    struct stat sb;
    if (strlen(out_dir) >= sizeof parent) return vp_error_set(VP_ERR_ARG, "%s: path too long", out_dir);
    snprintf(parent, sizeof parent, "%s", out_dir);
    snprintf(base, sizeof base, "%s", out_dir);
    snprintf(tmp, sizeof tmp, "%s/.vp-tmp-%ld-%s", dirname(parent), (long)getpid(), basename(base));
    snprintf(parent, sizeof parent, "%s", out_dir);
    snprintf(old, sizeof old, "%s/.vp-old-%ld-%s", dirname(parent), (long)getpid(), basename(base));
    if (stat(out_dir, &sb) == 0) {
        snprintf(path, sizeof path, "%s/results.json", out_dir);
        struct stat rb;
        if (!S_ISDIR(sb.st_mode) || (stat(path, &rb) != 0 && rmdir(out_dir) != 0 && errno != ENOENT))
            return vp_error_set(VP_ERR_IO, "%s: exists and is not an earlier solve output (remove it or choose another --out)",
                                out_dir);
    }
    if (mkdir(tmp, 0777) != 0) return vp_error_set(VP_ERR_IO, "%s: cannot create: %s", tmp, strerror(errno));
    vp_status st;
    double tw[4] = {0, 0, 0, 0}, t0 = vp_time_now(), c0 = vp_fd_cpu_now(); /* wall, wall, cpu, cpu */
    snprintf(path, sizeof path, "%s/regions.csv", tmp);
    if ((st = write_regions_csv(sol, path))) goto fail;
    if ((st = write_fields(sol, tmp))) goto fail;
    tw[0] = vp_time_now() - t0, tw[2] = vp_fd_cpu_now() - c0;
    t0 = vp_time_now(), c0 = vp_fd_cpu_now();
    if (o->png && (st = vp_solve_figures(sol, tmp))) goto fail;
    tw[1] = vp_time_now() - t0, tw[3] = vp_fd_cpu_now() - c0;
    snprintf(path, sizeof path, "%s/results.json", tmp);
    if ((st = write_results_json(sol, v, c, o, path, tw))) goto fail;
    /* into place: an earlier output is moved aside first and removed after */
    int had_old = stat(out_dir, &sb) == 0;
    if (had_old && rename(out_dir, old) != 0) {
        st = vp_error_set(VP_ERR_IO, "%s: cannot replace: %s", out_dir, strerror(errno));
        goto fail;
    }
    if (rename(tmp, out_dir) != 0) {
        st = vp_error_set(VP_ERR_IO, "%s: cannot create: %s", out_dir, strerror(errno));
        if (had_old) rename(old, out_dir);
        goto fail;
    }
    if (had_old) rm_tree(old);
    vp_log_debug("solve: wrote %s (fields %.2f s, figures %.2f s)", out_dir, tw[0], tw[1]);
    return VP_OK;
fail:
    rm_tree(tmp);
    return st;
}
