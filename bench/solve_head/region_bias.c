/* Where the head phantom's region averages (Eq. 5.1) differ between resolutions: solves
 * C3 -> Fp2 (2 mA, dry skin, 5x5 cm voltage pads) on a head phantom file (one with level sets:
 * `voxphantom phantom head --res H -o hH.vdb`) and prints, per cortex region:
 *  - the grey-matter voxels, those of them touching CSF through a face, and those with no grey
 *    neighbour along some axis (a ribbon one voxel thin there); their volume, and the volume of
 *    grey matter the geometry puts inside them (4^3 samples a voxel): the region masks;
 *  - Jz_avg and Jxy_avg (A/m^2) with the library's per-voxel J ("lib", fd_solver/fields.c),
 *    with J = sigma_GM E from the central potential difference across the two neighbours
 *    where neither is grey matter ("cd", the tangential E is continuous), and as results.json
 *    reports them ("rep", the same as lib: a check of this program);
 *  - lib and cd split into voxels touching CSF and the rest, and lib weighted by each voxel's
 *    grey-matter volume fraction;
 * the count of grey-matter faces (inside grey matter) whose conductance is not sigma A / h, the
 * count of grey and white matter cells touching the skull through a face (a hole in the CSF as
 * the solve's cells see it), |mean Jz| / mean |Jz| per region (1: Jz of one sign), and the
 * tissue rows (white matter: a tissue no thin-layer rule touches, so its change with resolution
 * is the solution's).
 *   region_bias HEAD.vdb  */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_labels_io.h"
#include "vp_regions.h"
#include "vp_solve.h"

#define NREG 8
enum { S_N, S_JZ_FACE, S_JXY_FACE, S_JZ_SE, S_JXY_SE, S_JZ_CD, S_JXY_CD, S_THIN, S_W, S_JZ_W, S_JXY_W, S_JZ_SIGNED, S_K };

static void electrode(vp_electrode_spec *e, const char *name, const char *pos, double I)
{
    vp_electrode_spec_default(e);
    snprintf(e->name, sizeof e->name, "%s", name);
    snprintf(e->position, sizeof e->position, "%s", pos);
    e->current_A = I;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: region_bias HEAD.vdb\n");
        return 2;
    }
    vp_labels v;
    if (vp_labels_read(argv[1], NULL, &v)) {
        fprintf(stderr, "%s\n", vp_error_message());
        return 1;
    }
    vp_solve_config c;
    vp_solve_config_default(&c);
    c.n_el = 2;
    c.el = calloc(2, sizeof *c.el);
    electrode(&c.el[0], "anode", "C3", 0.002);
    electrode(&c.el[1], "cathode", "Fp2", -0.002);
    vp_solution sol;
    if (vp_solve_run(&v, &c, &sol)) {
        fprintf(stderr, "%s\n", vp_error_message());
        return 1;
    }
    const vp_grid *g = &sol.dom.grid;
    const vp_tissue *gm = vp_tissue_find_class(&sol.tissues, VP_CLASS_GM);
    const vp_tissue *csf = vp_tissue_find_class(&sol.tissues, VP_CLASS_CSF);
    const uint16_t *lab = sol.dom.labels, *reg = sol.dom.regions;
    const double h[3] = {g->spacing_mm[0] * 1e-3, g->spacing_mm[1] * 1e-3, g->spacing_mm[2] * 1e-3};
    const size_t st[3] = {1, (size_t)g->nx, (size_t)g->nx * g->ny};
    const float sg = sol.sigma_of_id[gm->id];
    double acc[NREG][2][S_K];
    memset(acc, 0, sizeof acc);
    double gmvol[NREG];
    memset(gmvol, 0, sizeof gmvol);
    size_t faces_same = 0, faces_off = 0, faces_off_csf = 0;
    double off_ratio = 0;
    vp_field_rows *fr;
    if (vp_field_rows_init(&sol, &fr)) return 1;
    float *J = malloc(6 * (size_t)g->nx * sizeof *J), *E = J + 3 * (size_t)g->nx;
    const double vox = h[0] * h[1] * h[2];
    const vp_geometry *geo = v.geometry;
    float vals[VP_GEOM_MAX_FIELDS];
    for (int k = 1; k + 1 < g->nz; k++)
        for (int j = 1; j + 1 < g->ny; j++) {
            int any = 0;
            size_t row = vp_grid_index(g, 0, j, k);
            for (int i = 0; i < g->nx && !any; i++) any = lab[row + i] == gm->id;
            if (!any) continue;
            vp_field_rows_get(fr, j, k, 0, g->nx, J, E);
            for (int i = 1; i + 1 < g->nx; i++) {
                size_t cc = row + (size_t)i;
                if (lab[cc] != gm->id || !reg || reg[cc] >= NREG) continue;
                double pc = vp_solution_phi(&sol, cc);
                if (!isfinite(pc)) continue;
                int touch = 0;
                double Jse[3], Jcd[3];
                int thin = 0;
                for (int a = 0; a < 3; a++) {
                    size_t cp = cc + st[a], cm = cc - st[a];
                    double pp = vp_solution_phi(&sol, cp), pm = vp_solution_phi(&sol, cm);
                    int sp = lab[cp] == gm->id && isfinite(pp), sm = lab[cm] == gm->id && isfinite(pm);
                    touch |= lab[cp] == csf->id || lab[cm] == csf->id;
                    if (sp && sm) Jse[a] = -sg * (pp - pm) / (2 * h[a]);
                    else if (sp) Jse[a] = -sg * (pp - pc) / h[a];
                    else if (sm) Jse[a] = -sg * (pc - pm) / h[a];
                    else Jse[a] = J[3 * i + a];
                    /* central difference of the potential across whatever the neighbours are
                     * (the tangential E is continuous) where neither is grey matter */
                    Jcd[a] = Jse[a];
                    if (!sp && !sm) {
                        thin = 1;
                        if (isfinite(pp) && isfinite(pm)) Jcd[a] = -sg * (pp - pm) / (2 * h[a]);
                        else if (isfinite(pp)) Jcd[a] = -sg * (pp - pc) / h[a];
                        else if (isfinite(pm)) Jcd[a] = -sg * (pc - pm) / h[a];
                    }
                    /* this voxel's + face inside grey matter: its conductance against sigma A / h */
                    if (sp) {
                        double gf = vp_fd_system_face(sol.sys, a, cc);
                        double g0 = sg * vp_face_area_m2(g, a) / h[a];
                        faces_same++;
                        if (fabs(gf / g0 - 1) > 1e-3) {
                            faces_off++;
                            off_ratio += gf / g0;
                            faces_off_csf += touch;
                        }
                    }
                }
                double *m = acc[reg[cc]][touch];
                const float *Jf = J + 3 * (size_t)i;
                m[S_N] += 1;
                /* weighted by the voxel's grey-matter volume fraction (4^3 samples) */
                double fgm = 1;
                if (geo) {
                    int ns = 0;
                    for (int q = 0; q < 64; q++) {
                        double p[3] = {i + sol.dom.off[0] + ((q & 3) + 0.5) / 4 - 0.5,
                                       j + sol.dom.off[1] + (((q >> 2) & 3) + 0.5) / 4 - 0.5,
                                       k + sol.dom.off[2] + ((q >> 4) + 0.5) / 4 - 0.5};
                        vp_geometry_values_at(geo, p, vals);
                        ns += vp_geometry_tissue(geo, vals) == gm->id;
                    }
                    fgm = ns / 64.0;
                }
                m[S_W] += fgm;
                m[S_JZ_SIGNED] += J[3 * i + 2];
                m[S_JZ_W] += fgm * fabs(J[3 * i + 2]);
                m[S_JXY_W] += fgm * hypot(J[3 * i], J[3 * i + 1]);
                m[S_JZ_FACE] += fabs(Jf[2]);
                m[S_JXY_FACE] += hypot(Jf[0], Jf[1]);
                m[S_JZ_SE] += fabs(Jse[2]);
                m[S_JXY_SE] += hypot(Jse[0], Jse[1]);
                m[S_JZ_CD] += fabs(Jcd[2]);
                m[S_JXY_CD] += hypot(Jcd[0], Jcd[1]);
                m[S_THIN] += thin;
            }
        }
    /* grey matter by volume in each region's voxels (the geometry, 4^3 samples a voxel; the
     * domain box is the source grid offset by dom.off) */
    if (geo)
        for (int k = 0; k < g->nz; k++)
            for (int j = 0; j < g->ny; j++)
                for (int i = 0; i < g->nx; i++) {
                    size_t cc = vp_grid_index(g, i, j, k);
                    if (!reg || !reg[cc] || reg[cc] >= NREG) continue;
                    int n = 0;
                    for (int s = 0; s < 64; s++) {
                        double p[3] = {i + sol.dom.off[0] + ((s & 3) + 0.5) / 4 - 0.5,
                                       j + sol.dom.off[1] + (((s >> 2) & 3) + 0.5) / 4 - 0.5,
                                       k + sol.dom.off[2] + ((s >> 4) + 0.5) / 4 - 0.5};
                        vp_geometry_values_at(geo, p, vals);
                        n += vp_geometry_tissue(geo, vals) == gm->id;
                    }
                    gmvol[reg[cc]] += vox * n / 64.0;
                }
    printf("%s: V0 %.4f V, h %.2f mm; grey-matter same-tissue faces %zu, of which %zu (%.1f%%) not sigma A/h "
           "(mean ratio %.2f; %zu at voxels touching CSF)\n",
           argv[1], sol.V0, g->spacing_mm[0], faces_same, faces_off, 100.0 * faces_off / (double)faces_same,
           faces_off ? off_ratio / faces_off : 0, faces_off_csf);
    printf("region          n_vox  touchCSF thin V_vox_cm3  V_gm_cm3 | Jz lib    Jz cd    Jz rep  | Jxy lib   Jxy cd   Jxy rep"
           " | Jz lib touch, rest | Jz cd touch, rest | Jz Jxy lib GM-weighted\n");
    for (int r = 0; r < sol.metrics.n_region; r++) {
        const vp_metric_row *row = &sol.metrics.region[r];
        int id = row->id;
        if (id >= NREG) continue;
        double *a = acc[id][0], *b = acc[id][1], n = a[S_N] + b[S_N];
        printf("%-14s %6.0f %8.0f %5.0f %9.2f %9.2f | %.5f %.5f %.5f | %.5f %.5f %.5f | %.5f %.5f | %.5f %.5f | %.5f %.5f\n",
               row->name, n,
               b[S_N], a[S_THIN] + b[S_THIN], n * vox * 1e6, gmvol[id] * 1e6, (a[S_JZ_FACE] + b[S_JZ_FACE]) / n,
               (a[S_JZ_CD] + b[S_JZ_CD]) / n, row->jz_avg, (a[S_JXY_FACE] + b[S_JXY_FACE]) / n,
               (a[S_JXY_CD] + b[S_JXY_CD]) / n, row->jxy_avg, b[S_JZ_FACE] / b[S_N], a[S_JZ_FACE] / a[S_N],
               b[S_JZ_CD] / b[S_N], a[S_JZ_CD] / a[S_N], (a[S_JZ_W] + b[S_JZ_W]) / (a[S_W] + b[S_W]),
               (a[S_JXY_W] + b[S_JXY_W]) / (a[S_W] + b[S_W]));
    }
    /* the CSF shell: brain voxels that touch the skull through a face (a hole in the CSF) */
    const vp_tissue *skull = vp_tissue_table_find_name(&sol.tissues, "skull");
    const vp_tissue *wm = vp_tissue_find_class(&sol.tissues, VP_CLASS_WM);
    size_t holes = 0, nbrain = 0;
    for (int k = 1; k + 1 < g->nz; k++)
        for (int j = 1; j + 1 < g->ny; j++)
            for (int i = 1; i + 1 < g->nx; i++) {
                size_t cc = vp_grid_index(g, i, j, k);
                if (lab[cc] != gm->id && (!wm || lab[cc] != wm->id)) continue;
                nbrain++;
                int t = 0;
                for (int a = 0; a < 3; a++) t |= skull && (lab[cc + st[a]] == skull->id || lab[cc - st[a]] == skull->id);
                holes += t;
            }
    printf("grey and white matter voxels touching the skull through a face: %zu of %zu\n", holes, nbrain);
    printf("region         |mean Jz| / mean |Jz| (1: one sign throughout)\n");
    for (int r = 0; r < sol.metrics.n_region; r++) {
        int id = sol.metrics.region[r].id;
        if (id >= NREG) continue;
        double *a = acc[id][0], *b = acc[id][1];
        printf("%-14s %.3f\n", sol.metrics.region[r].name, fabs(a[S_JZ_SIGNED] + b[S_JZ_SIGNED]) / (a[S_JZ_FACE] + b[S_JZ_FACE]));
    }
    printf("tissue          volume_cm3  Jz_avg   Jxy_avg  |E|_mean  |J|_mean\n");
    for (int t = 0; t < sol.metrics.n_tissue; t++) {
        const vp_metric_row *row = &sol.metrics.tissue[t];
        if (row->n_cells == 0 || !(row->sigma > 0)) continue;
        printf("%-14s %10.1f  %.5f %.5f %.5f %.5f\n", row->name, row->volume_m3 * 1e6, row->jz_avg, row->jxy_avg,
               row->e_mean, row->j_mean);
    }
    free(J);
    vp_field_rows_free(fr);
    vp_solution_free(&sol);
    vp_solve_config_free(&c);
    vp_labels_free(&v);
    return 0;
}
