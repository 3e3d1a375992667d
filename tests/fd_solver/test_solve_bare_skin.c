/* Electrodes on the bare skin (--pad-thickness 0) of a column whose layers lie between the voxel
 * centres: a 6 x 6 mm column of core (0.5 S/m) under and over a resistive skin (0.01 S/m), its
 * sides at cell faces (insulated by air), a pad over each end, so the
 * current runs along z only and V0 = I sum_layers t / (sigma A) exactly. The ends lie off the
 * grid: at the top the outer cell is skin with the true surface 0.3 voxel above its
 * centre (the face 0.5 above); at the bottom the skin, 0.25 voxel thin, lies beyond the last
 * core cell's outer face, so that the electrode faces a cell of core whose
 * half cell crosses it (the head phantom's fat under a thin skin at 4 mm). The outer half
 * cells are the geometry's (vp_half_cell): with the cell's tissue over half a cell instead the
 * voltage BC lost the bottom skin and the top skin's last 0.2 voxel, and the 4 mm head's V0
 * fell from 16.7 V with pads to 0.75 V without. Both BCs give the exact V0 within 1e-5, and the
 * tissues' S sum to 1, the skin's its layers' share of the resistance. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_log.h"
#include "vp_solve.h"
#include "vp_test.h"
#include "vp_test_tissue.h"

#define NX 12
#define NZ 40
static const double XL = 2.5, XH = 8.5;     /* the column's sides (mm; voxel centres at i mm) */
static const double ZT = 33.3, TT = 0.7;    /* top surface and its skin's thickness */
static const double ZB = 4.25, TB = 0.25;   /* bottom surface (below the centre of cell 4) and its skin */
static const double SIG_SKIN = 0.01, SIG_CORE = 0.5, I = 1e-3;

enum { F_XL, F_XH, F_YL, F_YH, F_TOP, F_BOT, NF };

static double field(int f, int i, int j, int k)
{
    switch (f) {
    case F_XL: return XL - i;
    case F_XH: return i - XH;
    case F_YL: return XL - j;
    case F_YH: return j - XH;
    case F_TOP: return k - ZT;
    default: return ZB - k;
    }
}

static vp_geometry *column_geometry(const vp_tissue_table *tissues)
{
    const int n[3] = {NX, NX, NZ}, lo[3] = {0, 0, 0}, hi[3] = {NX - 1, NX - 1, NZ - 1};
    vp_geometry *geo = calloc(1, sizeof *geo);
    VP_CHECK_OK(vp_geometry_init(geo, n, 3.0));
    static const char *names[NF] = {"xl", "xh", "yl", "yh", "top", "bottom"};
    for (int f = 0; f < NF; f++) {
        int fi;
        VP_CHECK_OK(vp_geometry_add_field(geo, names[f], lo, hi, 1e4f, &fi));
        for (int bk = 0; bk < (NZ + 7) / 8; bk++)
            for (int bj = 0; bj < (NX + 7) / 8; bj++)
                for (int bi = 0; bi < (NX + 7) / 8; bi++) {
                    float *b = vp_levelset_alloc_block(&geo->field[fi].ls, bi, bj, bk);
                    for (int q = 0; q < 512; q++)
                        b[q] = (float)field(f, 8 * bi + q % 8, 8 * bj + q / 8 % 8, 8 * bk + q / 64);
                }
    }
    /* outside beyond any side; skin within its thickness of an end; core elsewhere */
    for (int f = 0; f < NF; f++) {
        vp_geom_cond out = {(uint8_t)f, 1, 0.0f};
        VP_CHECK_OK(vp_geometry_add_rule(geo, 0, 1, &out));
    }
    vp_geom_cond top = {F_TOP, 1, (float)-TT}, bot = {F_BOT, 1, (float)-TB};
    VP_CHECK_OK(vp_geometry_add_rule(geo, 1, 1, &top));
    VP_CHECK_OK(vp_geometry_add_rule(geo, 1, 1, &bot));
    VP_CHECK_OK(vp_geometry_add_rule(geo, 2, 0, NULL));
    VP_CHECK_OK(vp_geometry_finish(geo, tissues));
    return geo;
}

static void electrode(vp_electrode_spec *e, const char *name, double z, double amps)
{
    vp_electrode_spec_default(e);
    snprintf(e->name, sizeof e->name, "%s", name);
    snprintf(e->position, sizeof e->position, "%.2f,%.2f,%.2f", 0.5 * (XL + XH), 0.5 * (XL + XH), z);
    e->current_A = amps;
    e->pad.shape = VP_PAD_RECT;
    e->pad.size_mm[0] = e->pad.size_mm[1] = XH - XL - 0.2; /* the end faces, not the sides (3 mm out) */
    e->pad.thickness_mm = 0;
}

static void run(vp_labels *v, vp_bc_kind bc, double exact)
{
    vp_solve_config c;
    vp_solve_config_default(&c);
    c.bc = bc;
    c.faces = VP_FACES_SUBVOXEL;
    c.solve.tol = 1e-11;
    c.solve.max_iter = 1000;
    c.n_el = 2;
    c.el = calloc(2, sizeof *c.el);
    electrode(&c.el[0], "top", ZT, I);
    electrode(&c.el[1], "bottom", ZB, -I);
    vp_solution sol;
    VP_CHECK_OK(vp_solve_run(v, &c, &sol));
    if (!vp_test_failures) {
        /* the electrodes touch the column's ends only: 36 faces along z each */
        for (int e = 0; e < 2; e++) {
            const vp_pad *p = &sol.el[e].pad;
            size_t along_z = 0;
            for (size_t i = 0; i < p->n_outer; i++) along_z += p->outer[i].axis == 2;
            printf("electrode %d: %zu faces, %zu along z\n", e, p->n_outer, along_z);
            VP_CHECK(p->n_outer == 36 && along_z == 36);
        }
        printf("%s BC: V0 %.8g V, exact %.8g V (%+.2e)\n", bc == VP_BC_VOLTAGE ? "voltage" : "current", sol.V0, exact,
               sol.V0 / exact - 1);
        VP_CHECK_REL(sol.V0, exact, 1e-5);
        /* S: each tissue's share of V0, the skin's its layers' share of the resistance */
        double S_skin = NAN, S_sum = 0;
        for (int r = 0; r < sol.metrics.n_tissue; r++) {
            S_sum += sol.metrics.tissue[r].S;
            if (strcmp(sol.metrics.tissue[r].name, "skin") == 0) S_skin = sol.metrics.tissue[r].S;
        }
        VP_CHECK_REL(S_sum, 1.0, 1e-6);
        const double r_skin = (TT + TB) / SIG_SKIN, r_core = (ZT - ZB - TT - TB) / SIG_CORE;
        VP_CHECK_REL(S_skin, r_skin / (r_skin + r_core), 1e-5);
        vp_solution_free(&sol);
    }
    vp_solve_config_free(&c);
}

int main(void)
{
    vp_log_set_level(VP_LOG_WARN);
    vp_labels v;
    vp_grid g = {NX, NX, NZ, {1, 1, 1}, {0, 0, 0}};
    vp_labels_init(&v);
    VP_CHECK_OK(vp_labels_alloc(&v, &g, 0));
    vp_test_add_tissue(&v.tissues, 1, "skin", SIG_SKIN);
    vp_test_add_tissue(&v.tissues, 2, "core", SIG_CORE);
    vp_geometry *geo = column_geometry(&v.tissues);
    if (vp_test_failures) VP_TEST_END();
    /* the labels: the geometry's tissue at every centre */
    float val[VP_GEOM_MAX_FIELDS];
    size_t skin_top = 0, core_bottom = 0;
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NX; j++)
            for (int i = 0; i < NX; i++) {
                vp_geometry_values(geo, i, j, k, val);
                const uint16_t t = vp_geometry_tissue(geo, val);
                v.labels[vp_grid_index(&g, i, j, k)] = t;
                skin_top += k == 33 && t == 1;
                core_bottom += k == 5 && t == 2;
            }
    /* the two cases under test: a skin cell under the top face, a core cell over the bottom one */
    VP_CHECK(skin_top == 36 && core_bottom == 36);
    vp_labels_set_geometry(&v, geo);
    const double A = (XH - XL) * (XH - XL) * 1e-6;
    const double R = ((TT + TB) / SIG_SKIN + (ZT - ZB - TT - TB) / SIG_CORE) * 1e-3 / A;
    run(&v, VP_BC_VOLTAGE, I * R);
    run(&v, VP_BC_CURRENT, I * R);
    vp_labels_free(&v);
    VP_TEST_END();
}
