/* Running a sweep: the cases in an order that shares work. Cases of one geometry (resolution and
 * scale) share the label volume; with current electrodes and superposition, every montage's pads
 * are placed once and each conductivity variant costs one solve per pad (the basis), every montage
 * being a sum of them; otherwise each montage's pads are placed once and each conductivity variant
 * re-assembles the faces and solves from the previous variant's potential. */
#include "vp_sweep.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "sweep_internal.h"
#include "vp_log.h"

/* ---- conductivities ---------------------------------------------------------------------- */

/* The conductivity table of a case: the volume's, then each conductivity axis's value in axis
 * order (absolute values, factors on the value so far, homogeneous groups at their
 * volume-weighted mean), into sol's table and sigma_of_id; counts: voxels per id of the domain. */
static vp_status apply_sigma(vp_solution *sol, const vp_tissue_table *base, const vp_sweep_spec *spec, const int *idx,
                             const uint64_t *counts)
{
    for (int r = 0; r < sol->tissues.n; r++) {
        vp_tissue *row = &sol->tissues.rows[r];
        if (row->id == sol->dom.pad_id) continue;
        const vp_tissue *b = vp_tissue_table_find_id(base, row->id);
        if (b) row->sigma = b->sigma;
    }
    for (int a = 0; a < spec->n_axis; a++) {
        if (spec->axis[a].kind != VP_AXIS_SIGMA) continue;
        const vp_sweep_sigma *s = &spec->axis[a].sigma[idx[a]];
        for (int q = 0; q < s->n_set; q++) {
            vp_tissue *row = (vp_tissue *)vp_tissue_table_find_name(&sol->tissues, s->set[q].tissue);
            if (!row) return vp_error_set(VP_ERR_ARG, "%s: the volume has no tissue '%s'", s->name, s->set[q].tissue);
            row->sigma = s->set[q].factor ? row->sigma * s->set[q].value : s->set[q].value;
        }
        if (s->n_homog) {
            double vs = 0, vol = 0;
            for (int q = 0; q < s->n_homog; q++) {
                const vp_tissue *row = vp_tissue_table_find_name(&sol->tissues, s->homog[q]);
                vs += row->sigma * (double)counts[row->id], vol += (double)counts[row->id];
            }
            if (vol > 0)
                for (int q = 0; q < s->n_homog; q++)
                    ((vp_tissue *)vp_tissue_table_find_name(&sol->tissues, s->homog[q]))->sigma = vs / vol;
        }
    }
    for (int r = 0; r < sol->tissues.n; r++) {
        const vp_tissue *row = &sol->tissues.rows[r];
        if (!isfinite(row->sigma) || row->sigma < 0)
            return vp_error_set(VP_ERR_ARG, "tissue '%s': conductivity %g S/m", row->name, row->sigma);
        sol->sigma_of_id[row->id] = (float)row->sigma;
    }
    return VP_OK;
}

/* ---- one group of cases: a geometry and a set of pads ------------------------------------- */

/* The indices of the cases of this group (same resolution, scale and, without superposition,
 * montage) whose conductivity values are `sv` (sigma axes only compared), one per montage. */
typedef struct {
    const vp_sweep_spec *spec;
    const vp_sweep_opts *o;
    const char *out;
    vp_sweep_log *log;
} run_ctx;

/* Electrodes of a montage on the union set of pads: the montage's currents where its electrodes
 * are, zero elsewhere. map[e] = union index of the montage's electrode e. */
static int same_electrode(const vp_electrode_spec *a, const vp_electrode_spec *b)
{
    return strcmp(a->position, b->position) == 0 && a->pad.shape == b->pad.shape && a->pad.size_mm[0] == b->pad.size_mm[0] &&
           a->pad.size_mm[1] == b->pad.size_mm[1] && a->pad.thickness_mm == b->pad.thickness_mm &&
           a->pad.angle_deg == b->pad.angle_deg;
}

static vp_status union_pads(const vp_sweep_axis *ma, vp_solve_config *u, int **maps)
{
    vp_solve_config_default(u);
    for (int m = 0; m < ma->n; m++) {
        const vp_solve_config *c = &ma->montage[m].el;
        maps[m] = malloc((size_t)c->n_el * sizeof(int));
        if (!maps[m]) return vp_error_set(VP_ERR_MEM, "sweep: out of memory");
        for (int e = 0; e < c->n_el; e++) {
            int k = 0;
            while (k < u->n_el && !same_electrode(&u->el[k], &c->el[e])) k++;
            if (k == u->n_el) {
                vp_electrode_spec *g = realloc(u->el, ((size_t)u->n_el + 1) * sizeof *g);
                if (!g) return vp_error_set(VP_ERR_MEM, "sweep: out of memory");
                u->el = g;
                u->el[k] = c->el[e];
                snprintf(u->el[k].name, VP_NAME_MAX, "%.60s", c->el[e].position);
                u->n_el++;
            }
            maps[m][e] = k;
        }
    }
    return VP_OK;
}

/* Case q done already (resume) */
static int case_done(const run_ctx *x, size_t q)
{
    return x->log->done[q];
}

static void set_currents(vp_solution *sol, const vp_solve_config *mc, const int *map)
{
    for (int e = 0; e < sol->n_el; e++) sol->el[e].spec.current_A = 0;
    for (int e = 0; e < mc->n_el; e++) sol->el[map[e]].spec.current_A += mc->el[e].current_A;
}

/* The cases of a geometry with current electrodes on one set of pads: per conductivity variant,
 * a basis solve per pad (pad e +I0, the last pad -I0), then each montage by superposition. */
static void run_superposed(run_ctx *x, const vp_labels *v, size_t *cases, size_t ncases, const vp_sweep_axis *ma, int am)
{
    const vp_sweep_spec *spec = x->spec;
    vp_solve_config u;
    int **maps = calloc((size_t)ma->n, sizeof *maps);
    vp_solution sol;
    memset(&sol, 0, sizeof sol);
    double **basis = NULL;
    uint64_t *counts = NULL;
    vp_tissue_table base;
    vp_tissue_table_init(&base);
    vp_status st = maps ? union_pads(ma, &u, maps) : vp_error_set(VP_ERR_MEM, "sweep: out of memory");
    const double I0 = 1e-3;
    sweep_timer tp;
    sweep_timer_start(&tp);
    if (!st) {
        u.bc = VP_BC_CURRENT, u.faces = spec->base.faces, u.solve = spec->base.solve, u.pad_sigma = spec->base.pad_sigma;
        /* a valid montage for the preparation: the first pad against the last */
        for (int e = 0; e < u.n_el; e++) u.el[e].current_A = e == 0 ? I0 : (e == u.n_el - 1 ? -I0 : 0);
        st = vp_solve_prepare(v, &u, &sol);
    }
    if (!st) st = vp_tissue_table_copy(&base, &sol.tissues);
    if (!st && !(counts = calloc(65536, sizeof *counts))) st = vp_error_set(VP_ERR_MEM, "sweep: out of memory");
    if (!st) vp_labels_histogram(sol.dom.labels, vp_grid_count(&sol.dom.grid), counts);
    double t_prep = sweep_timer_wall(&tp); /* the pads of every montage, charged to the first case solved */
    const int nb = u.n_el - 1;
    if (!st && !(basis = calloc((size_t)nb, sizeof *basis))) st = vp_error_set(VP_ERR_MEM, "sweep: out of memory");
    /* the cases in groups of one conductivity variant: all montages of a variant come from one basis */
    for (size_t c0 = 0; c0 < ncases && !st;) {
        int idx0[VP_SWEEP_MAX_AXES], idx[VP_SWEEP_MAX_AXES];
        char name[256];
        vp_sweep_case(spec, cases[c0], idx0, name);
        size_t c1 = c0;
        int todo = 0;
        for (; c1 < ncases; c1++) {
            vp_sweep_case(spec, cases[c1], idx, name);
            int same = 1;
            for (int a = 0; a < spec->n_axis; a++) same &= a == am || idx[a] == idx0[a];
            if (!same) break;
            todo |= !case_done(x, cases[c1]);
        }
        if (!todo) {
            c0 = c1;
            continue;
        }
        sweep_timer t;
        sweep_timer_start(&t);
        vp_status cs = apply_sigma(&sol, &base, spec, idx0, counts);
        if (!cs) cs = vp_solve_assemble(&sol);
        double t_asm = sweep_timer_wall(&t), t_setup = 0, t_solve = 0;
        int iters = 0, cold = 0;
        for (int b = 0; b < nb && !cs; b++) {
            for (int e = 0; e < u.n_el; e++) sol.el[e].spec.current_A = e == b ? I0 : (e == nb ? -I0 : 0);
            int it0 = sol.stats.iterations;
            const double s0 = sol.times.t_setup, v0 = sol.times.t_solve;
            cs = vp_solve_currents(&sol, &u, basis[b]); /* warm: the basis of the previous variant */
            iters += sol.stats.iterations - it0;
            t_setup += sol.times.t_setup - s0, t_solve += sol.times.t_solve - v0;
            if (!cs && spec->measure_cold && basis[b]) {
                size_t n = vp_fd_system_size(sol.sys);
                double *keep = vp_malloc_huge(n * sizeof(double));
                if (keep) {
                    memcpy(keep, sol.phi, n * sizeof(double));
                    it0 = sol.stats.iterations;
                    cs = vp_solve_currents(&sol, &u, NULL);
                    cold += sol.stats.iterations - it0;
                    memcpy(sol.phi, keep, n * sizeof(double));
                    free(keep);
                }
            }
            if (cs) break;
            size_t n = vp_fd_system_size(sol.sys);
            if (!basis[b] && !(basis[b] = vp_malloc_huge(n * sizeof(double)))) cs = vp_error_set(VP_ERR_MEM, "sweep: out of memory");
            else memcpy(basis[b], sol.phi, n * sizeof(double));
        }
        int charged = 0; /* the variant's assembly and bases go to its first case */
        for (size_t c = c0; c < c1; c++) {
            if (case_done(x, cases[c])) continue;
            vp_sweep_case(spec, cases[c], idx, name);
            vp_status s2 = cs;
            sweep_timer tc;
            sweep_timer_start(&tc);
            if (!s2) {
                const vp_solve_config *mc = &ma->montage[idx[am]].el;
                set_currents(&sol, mc, maps[idx[am]]);
                /* phi = sum over pads of (I_pad / I0) basis_pad: the last pad takes the balance */
                size_t n = vp_fd_system_size(sol.sys);
#pragma omp parallel for schedule(static)
                for (size_t i = 0; i < n; i++) {
                    double p = 0;
                    for (int b = 0; b < nb; b++) p += sol.el[b].spec.current_A / I0 * basis[b][i];
                    sol.phi[i] = p;
                }
                s2 = vp_solve_set_potential(&sol, sol.phi);
                if (!s2) s2 = vp_solve_finish(&sol, v);
            }
            sweep_case_stats cst = {iters, spec->measure_cold ? cold : -1, nb, charged ? 0 : t_prep, charged ? 0 : t_asm,
                                    charged ? 0 : t_setup, charged ? 0 : t_solve, sweep_timer_wall(&tc)};
            charged = 1, t_prep = 0;
            sweep_record(x->log, x->out, spec, v, cases[c], name, s2 ? NULL : &sol, &cst, s2 ? vp_error_message() : NULL,
                         x->o);
        }
        c0 = c1;
    }
    if (st)
        for (size_t c = 0; c < ncases; c++)
            if (!case_done(x, cases[c])) {
                char name[256];
                int idx[VP_SWEEP_MAX_AXES];
                vp_sweep_case(spec, cases[c], idx, name);
                sweep_record(x->log, x->out, spec, v, cases[c], name, NULL, NULL, vp_error_message(), x->o);
            }
    for (int b = 0; basis && b < nb; b++) free(basis[b]);
    free(basis), free(counts);
    for (int m = 0; maps && m < ma->n; m++) free(maps[m]);
    free(maps);
    vp_tissue_table_free(&base);
    vp_solve_config_free(&u);
    vp_solution_free(&sol);
}

/* Finished potentials kept as first guesses for later cases of a montage, with the conductivities
 * they were solved for: the previous case, and the last SWEEP_ANCHORS cases that start a run of
 * the innermost conductivity axis (the `table` of each skin, say). A case starts from the nearest
 * of them in conductivities (sum over tissues of |log sigma ratio|): a variant that sets one tissue
 * +20% is nearer to its run's first case than to the previous variant, which differs in two. */
#define SWEEP_ANCHORS 2
typedef struct {
    double *phi;  /* storage order; voltage electrodes: over V_1 (the first basis at 1 V) */
    double *sig;  /* conductivity per tissue row */
    size_t when;  /* 1 + the case counter when kept; 0: empty */
} sweep_guess;

static double sigma_distance(const vp_solution *sol, const double *sig)
{
    double d = 0;
    for (int r = 0; r < sol->tissues.n; r++) {
        const double a = sol->tissues.rows[r].sigma, b = sig[r];
        if (a == b) continue;
        d += a > 0 && b > 0 ? fabs(log(a / b)) : 1e3;
    }
    return d;
}

/* the kept potential nearest to sol's conductivities (the newest among equals), or NULL */
static const double *nearest_guess(const vp_solution *sol, const sweep_guess *g, int ng)
{
    const sweep_guess *best = NULL;
    double bd = INFINITY;
    for (int q = 0; q < ng; q++) {
        if (!g[q].when) continue;
        const double d = sigma_distance(sol, g[q].sig);
        if (d < bd || (d == bd && g[q].when > best->when)) bd = d, best = &g[q];
    }
    return best ? best->phi : NULL;
}

/* keeps sol's potential (times scale) in g (allocated on first use); 0 when out of memory */
static int keep_guess(const vp_solution *sol, size_t n, double scale, size_t when, sweep_guess *g)
{
    if (!g->phi && !(g->phi = vp_malloc_huge(n * sizeof(double)))) return 0;
    if (!g->sig && !(g->sig = malloc(((size_t)sol->tissues.n + 1) * sizeof(double)))) return 0;
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n; i++) g->phi[i] = sol->phi[i] * scale;
    for (int r = 0; r < sol->tissues.n; r++) g->sig[r] = sol->tissues.rows[r].sigma;
    g->when = when;
    return 1;
}

/* whether the case starts a run of the innermost conductivity axis with more than one value */
static int starts_run(const vp_sweep_spec *spec, const int *idx)
{
    for (int a = spec->n_axis - 1; a >= 0; a--)
        if (spec->axis[a].kind == VP_AXIS_SIGMA && spec->axis[a].n > 1) return idx[a] == 0;
    return 0;
}

/* The cases of one montage on one geometry: pads once, each conductivity variant re-assembled
 * and solved from the nearest finished potential. */
static void run_montage(run_ctx *x, const vp_labels *v, size_t *cases, size_t ncases, const vp_solve_config *mc)
{
    const vp_sweep_spec *spec = x->spec;
    vp_solve_config c = *mc;
    c.faces = spec->base.faces, c.solve = spec->base.solve, c.pad_sigma = spec->base.pad_sigma;
    vp_solution sol;
    memset(&sol, 0, sizeof sol);
    vp_tissue_table base;
    vp_tissue_table_init(&base);
    uint64_t *counts = NULL;
    sweep_guess guess[1 + SWEEP_ANCHORS]; /* [0]: the previous case; then the anchors */
    memset(guess, 0, sizeof guess);
    size_t n_solved = 0;
    sweep_timer tp;
    sweep_timer_start(&tp);
    vp_status st = vp_solve_prepare(v, &c, &sol);
    if (!st) st = vp_tissue_table_copy(&base, &sol.tissues);
    if (!st && !(counts = calloc(65536, sizeof *counts))) st = vp_error_set(VP_ERR_MEM, "sweep: out of memory");
    if (!st) vp_labels_histogram(sol.dom.labels, vp_grid_count(&sol.dom.grid), counts);
    double t_prep = sweep_timer_wall(&tp); /* the montage's domain and pads, charged to its first case */
    for (size_t q = 0; q < ncases; q++) {
        if (case_done(x, cases[q])) continue;
        int idx[VP_SWEEP_MAX_AXES];
        char name[256];
        vp_sweep_case(spec, cases[q], idx, name);
        vp_status cs = st;
        sweep_timer t;
        sweep_timer_start(&t);
        if (!cs) cs = apply_sigma(&sol, &base, spec, idx, counts);
        if (!cs) cs = vp_solve_assemble(&sol);
        double t_asm = sweep_timer_wall(&t);
        int it0 = sol.stats.iterations, iters = 0, cold = -1;
        /* a kept potential is a guess for the first basis solve: with voltage electrodes that basis
         * is the potential for the first electrode at 1 V, a kept one divided by its V_1 */
        size_t n = sol.sys ? vp_fd_system_size(sol.sys) : 0;
        const double *prev = cs ? NULL : nearest_guess(&sol, guess, 1 + SWEEP_ANCHORS);
        const double s0 = sol.times.t_setup, v0 = sol.times.t_solve;
        if (!cs) cs = vp_solve_currents(&sol, &c, prev);
        iters = sol.stats.iterations - it0;
        const double t_setup = sol.times.t_setup - s0, t_solve = sol.times.t_solve - v0;
        if (!cs && spec->measure_cold && prev) {
            double *keep = vp_malloc_huge(n * sizeof(double));
            if (keep) {
                memcpy(keep, sol.phi, n * sizeof(double));
                double V[2] = {sol.V0, sol.impedance};
                it0 = sol.stats.iterations;
                cs = vp_solve_currents(&sol, &c, NULL);
                cold = sol.stats.iterations - it0;
                memcpy(sol.phi, keep, n * sizeof(double));
                sol.V0 = V[0], sol.impedance = V[1];
                free(keep);
            }
        }
        sweep_timer tm;
        sweep_timer_start(&tm);
        if (!cs) {
            const double v1 = sol.el[0].voltage_V, scale = c.bc == VP_BC_VOLTAGE && v1 != 0 ? 1 / v1 : 1;
            n_solved++;
            keep_guess(&sol, n, scale, n_solved, &guess[0]);
            if (starts_run(spec, idx)) { /* in the oldest anchor's place */
                int o = 1;
                for (int a = 2; a <= SWEEP_ANCHORS; a++)
                    if (guess[a].when < guess[o].when) o = a;
                keep_guess(&sol, n, scale, n_solved, &guess[o]);
            }
            cs = vp_solve_finish(&sol, v);
        }
        sweep_case_stats cst = {iters, cold, 1, t_prep, t_asm, t_setup, t_solve, sweep_timer_wall(&tm)};
        t_prep = 0;
        sweep_record(x->log, x->out, spec, v, cases[q], name, cs ? NULL : &sol, &cst, cs ? vp_error_message() : NULL, x->o);
    }
    for (int g = 0; g <= SWEEP_ANCHORS; g++) free(guess[g].phi), free(guess[g].sig);
    free(counts);
    vp_tissue_table_free(&base);
    vp_solution_free(&sol);
}

/* ---- the sweep ------------------------------------------------------------------------------ */

vp_status vp_sweep_run(const vp_labels *v, const vp_sweep_spec *spec, const vp_sweep_opts *o, const char *out_dir)
{
    vp_sweep_log log;
    vp_status st = sweep_log_open(&log, spec, o, out_dir);
    if (st) return st;
    int am = -1, ar = -1, as = -1;
    for (int a = 0; a < spec->n_axis; a++) {
        if (spec->axis[a].kind == VP_AXIS_MONTAGE) am = a;
        if (spec->axis[a].kind == VP_AXIS_RES) ar = a;
        if (spec->axis[a].kind == VP_AXIS_SCALE) as = a;
    }
    size_t *cases = malloc(spec->n_cases * sizeof *cases);
    if (!cases) {
        sweep_log_close(&log);
        return vp_error_set(VP_ERR_MEM, "sweep: out of memory");
    }
    run_ctx x = {spec, o, out_dir, &log};
    const int nres = ar >= 0 ? spec->axis[ar].n : 1, nsc = as >= 0 ? spec->axis[as].n : 1;
    const vp_sweep_axis *ma = &spec->axis[am];
    for (int ir = 0; ir < nres && !st; ir++)
        for (int is = 0; is < nsc && !st; is++) {
            /* this geometry's cases: every case with these resolution and scale values */
            size_t nc = 0;
            int todo = 0;
            for (size_t q = 0; q < spec->n_cases; q++) {
                int idx[VP_SWEEP_MAX_AXES];
                char name[256];
                vp_sweep_case(spec, q, idx, name);
                if ((ar >= 0 && idx[ar] != ir) || (as >= 0 && idx[as] != is)) continue;
                cases[nc++] = q;
                todo |= !log.done[q];
            }
            if (!todo) continue;
            vp_labels g;
            vp_status gs = sweep_geometry(v, o, ar >= 0 ? spec->axis[ar].num[ir] : 0, as >= 0 ? spec->axis[as].num[is] : 1, &g);
            if (gs) {
                for (size_t q = 0; q < nc; q++) {
                    int idx[VP_SWEEP_MAX_AXES];
                    char name[256];
                    vp_sweep_case(spec, cases[q], idx, name);
                    if (!log.done[cases[q]]) sweep_record(&log, out_dir, spec, v, cases[q], name, NULL, NULL, vp_error_message(), o);
                }
                continue;
            }
            if (spec->superposition) {
                run_superposed(&x, &g, cases, nc, ma, am);
            } else {
                /* montage by montage, the montage's cases in spec order */
                size_t *mine = malloc(nc * sizeof *mine);
                for (int m = 0; m < ma->n && mine; m++) {
                    size_t k = 0;
                    for (size_t q = 0; q < nc; q++) {
                        int idx[VP_SWEEP_MAX_AXES];
                        char name[256];
                        vp_sweep_case(spec, cases[q], idx, name);
                        if (idx[am] == m) mine[k++] = cases[q];
                    }
                    run_montage(&x, &g, mine, k, &ma->montage[m].el);
                }
                if (!mine) st = vp_error_set(VP_ERR_MEM, "sweep: out of memory");
                free(mine);
            }
            if (g.labels != v->labels) vp_labels_free(&g);
        }
    free(cases);
    vp_status cl = sweep_log_close(&log);
    if (!st) st = cl;
    if (!st && log.n_ok == 0 && log.n_failed > 0)
        st = vp_error_set(VP_ERR_ARG, "sweep: every case failed (first: %s)", log.first_error);
    return st;
}
