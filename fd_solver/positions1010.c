/* 10-10 electrode positions on the scalp of a label volume, by the standard proportional arcs
 * (Jasper 1958; the 10% extension of Chatrian et al. 1985 as drawn unambiguously by Jurcak,
 * Tsuzuki and Dan 2007, NeuroImage 34:1600; the same construction as Oostenveld and Praamstra 2001):
 *   - the midline nasion-inion arc over the vertex in 10% steps (Nz Fpz AFz Fz FCz Cz CPz Pz POz Oz Iz);
 *   - the coronal arc from the left to the right preauricular point over Cz (T9 T7 C5 C3 C1 Cz C2 .. T10);
 *   - the 10% circumference Fpz-T7-Oz (and -T8-) in 10% steps of each half (Fp1 AF7 F7 FT7 . TP7 P7 PO7 O1);
 *   - the 0% contour Nz-T9-Iz (and -T10-) the same way (F9 FT9 . TP9 P9 PO9 I1);
 *   - the transverse arcs from the 10% circumference over the midline (AF7-AFz-AF8, F7-Fz-F8, FT7-FCz-FT8,
 *     TP7-CPz-TP8, P7-Pz-P8, PO7-POz-PO8), divided in quarters of each half (F5 F3 F1; AF3 and PO3 at the half).
 * Each arc is a scalp curve of scalp_arc.c, measured over the scalp. */
#include "vp_electrode.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "scalp_arc.h"
#include "vp_positions.h"

const char *const vp_1010_names[] = {
    "Nz",  "Fp1", "Fpz",  "Fp2", "AF7", "AF3", "AFz", "AF4", "AF8", "F9",   "F7",  "F5",  "F3",  "F1",  "Fz",  "F2",
    "F4",  "F6",  "F8",   "F10", "FT9", "FT7", "FC5", "FC3", "FC1", "FCz",  "FC2", "FC4", "FC6", "FT8", "FT10", "T9",
    "T7",  "C5",  "C3",   "C1",  "Cz",  "C2",  "C4",  "C6",  "T8",  "T10",  "TP9", "TP7", "CP5", "CP3", "CP1", "CPz",
    "CP2", "CP4", "CP6",  "TP8", "TP10", "P9", "P7",  "P5",  "P3",  "P1",   "Pz",  "P2",  "P4",  "P6",  "P8",  "P10",
    "PO9", "PO7", "PO3",  "POz", "PO4", "PO8", "PO10", "O1", "Oz",  "O2",   "I1",  "Iz",  "I2",  NULL};

const char *const vp_1020_names[] = {"Nz", "Fpz", "Fp1", "Fp2", "Fz", "F3", "F4", "F7", "F8", "Cz",
                                     "C3", "C4", "T7", "T8", "P7", "P8", "Pz", "P3", "P4", "O1",
                                     "O2", "Oz", "Iz", "T3", "T4", "T5", "T6", NULL};

/* Old names: T3 T4 T5 T6 (Jasper 1958) and O9 O10 (the 10-5 names of I1 I2, Oostenveld 2001). */
static const char *const k_alias[][2] = {{"T3", "T7"}, {"T4", "T8"}, {"T5", "P7"},
                                          {"T6", "P8"}, {"O9", "I1"}, {"O10", "I2"}};

int vp_1010_index(const char *name)
{
    for (size_t a = 0; a < sizeof k_alias / sizeof k_alias[0]; a++)
        if (strcasecmp(name, k_alias[a][0]) == 0) name = k_alias[a][1];
    for (int i = 0; vp_1010_names[i]; i++)
        if (strcasecmp(name, vp_1010_names[i]) == 0) return i;
    return -1;
}

/* Position slot of a canonical name (the construction below only names listed positions). */
static double *at(double (*pos)[3], const char *name) { return pos[vp_1010_index(name)]; }

static vp_status landmark(const vp_labels *v, const char *name, double out[3])
{
    const vp_landmark *l = vp_labels_find_landmark(v, name);
    if (!l)
        return vp_error_set(VP_ERR_ARG,
                            "10-10 positions need the landmark '%s', which this volume lacks (give --landmarks FILE, "
                            "or find them with `voxphantom landmarks detect`)",
                            name);
    memcpy(out, l->xyz_mm, sizeof l->xyz_mm);
    return VP_OK;
}

/* A vertex for landmark sets without one: the scalp above the preauricular midpoint, along the
 * normal of the plane of the preauricular line and the nasion-inion line (towards superior). */
static vp_status vertex_from_fiducials(const vp_labels *v, const double nas[3], const double ini[3],
                                       const double lpa[3], const double rpa[3], double vtx[3])
{
    double lr[3], ap[3], d[3], m[3];
    for (int i = 0; i < 3; i++) lr[i] = rpa[i] - lpa[i], ap[i] = nas[i] - ini[i], m[i] = 0.5 * (lpa[i] + rpa[i]);
    d[0] = lr[1] * ap[2] - lr[2] * ap[1];
    d[1] = lr[2] * ap[0] - lr[0] * ap[2];
    d[2] = lr[0] * ap[1] - lr[1] * ap[0];
    if (!vp_normalise3(d)) return vp_error_set(VP_ERR_ARG, "10-10 positions: the landmarks are collinear");
    double t = vp_ray_to_scalp(v, m, d);
    if (t < 0) return vp_error_set(VP_ERR_ARG, "10-10 positions: no scalp above the preauricular points");
    for (int i = 0; i < 3; i++) vtx[i] = m[i] + t * d[i];
    return VP_OK;
}

/* Positions at fractions 0.1 .. 0.9 of an arc, in steps of 0.1; NULL names are skipped. */
static void tenths(const vp_scalp_arc *arc, double (*pos)[3], const char *const names[9])
{
    for (int i = 0; i < 9; i++)
        if (names[i]) vp_scalp_arc_at(arc, 0.1 * (i + 1), at(pos, names[i]));
}

/* A transverse arc from `left` over `mid` to `right`; each half divided in quarters. */
static vp_status transverse(const vp_labels *v, vp_scalp_arc *arc, double (*pos)[3], const char *left,
                            const char *mid, const char *right, const char *const names[6])
{
    char what[64];
    snprintf(what, sizeof what, "%s-%s-%s", left, mid, right);
    vp_status st = vp_scalp_arc_build(v, at(pos, left), at(pos, right), at(pos, mid), what, arc);
    if (st) return st;
    double sm = vp_scalp_arc_length_of(arc, at(pos, mid)), L = vp_scalp_arc_length(arc);
    for (int q = 0; q < 3; q++) {
        if (names[q]) vp_scalp_arc_at_length(arc, 0.25 * (q + 1) * sm, at(pos, names[q]));
        if (names[3 + q]) vp_scalp_arc_at_length(arc, sm + 0.25 * (q + 1) * (L - sm), at(pos, names[3 + q]));
    }
    return VP_OK;
}

vp_status vp_1010_positions(const vp_labels *v, double (*pos)[3])
{
    double nas[3], ini[3], lpa[3], rpa[3], vtx[3];
    vp_status st;
    if ((st = landmark(v, "nasion", nas)) || (st = landmark(v, "inion", ini)) ||
        (st = landmark(v, "preauricular_left", lpa)) || (st = landmark(v, "preauricular_right", rpa)))
        return st;
    if (vp_labels_find_landmark(v, "vertex")) landmark(v, "vertex", vtx);
    else if ((st = vertex_from_fiducials(v, nas, ini, lpa, rpa, vtx))) return st;
    vp_scalp_arc *arc = malloc(sizeof *arc);
    if (!arc) return vp_error_set(VP_ERR_MEM, "10-10 positions: out of memory");
    static const char *const midline[9] = {"Fpz", "AFz", "Fz", "FCz", "Cz", "CPz", "Pz", "POz", "Oz"};
    static const char *const coronal[9] = {"T7", "C5", "C3", "C1", NULL, "C2", "C4", "C6", "T8"};
    static const char *const circ_l[9] = {"Fp1", "AF7", "F7", "FT7", NULL, "TP7", "P7", "PO7", "O1"};
    static const char *const circ_r[9] = {"Fp2", "AF8", "F8", "FT8", NULL, "TP8", "P8", "PO8", "O2"};
    static const char *const base_l[9] = {NULL, NULL, "F9", "FT9", NULL, "TP9", "P9", "PO9", "I1"};
    static const char *const base_r[9] = {NULL, NULL, "F10", "FT10", NULL, "TP10", "P10", "PO10", "I2"};
    static const struct {
        const char *left, *mid, *right, *names[6];
    } rows[6] = {
        {"AF7", "AFz", "AF8", {NULL, "AF3", NULL, NULL, "AF4", NULL}},
        {"F7", "Fz", "F8", {"F5", "F3", "F1", "F2", "F4", "F6"}},
        {"FT7", "FCz", "FT8", {"FC5", "FC3", "FC1", "FC2", "FC4", "FC6"}},
        {"TP7", "CPz", "TP8", {"CP5", "CP3", "CP1", "CP2", "CP4", "CP6"}},
        {"P7", "Pz", "P8", {"P5", "P3", "P1", "P2", "P4", "P6"}},
        {"PO7", "POz", "PO8", {NULL, "PO3", NULL, NULL, "PO4", NULL}},
    };
    /* nasion - inion over the vertex */
    if ((st = vp_scalp_arc_build(v, nas, ini, vtx, "nasion-inion", arc))) goto done;
    memcpy(at(pos, "Nz"), arc->p[0], sizeof arc->p[0]);
    memcpy(at(pos, "Iz"), arc->p[VP_ARC_SAMPLES - 1], sizeof arc->p[0]);
    tenths(arc, pos, midline);
    /* preauricular arc through Cz */
    if ((st = vp_scalp_arc_build(v, lpa, rpa, at(pos, "Cz"), "preauricular", arc))) goto done;
    memcpy(at(pos, "T9"), arc->p[0], sizeof arc->p[0]);
    memcpy(at(pos, "T10"), arc->p[VP_ARC_SAMPLES - 1], sizeof arc->p[0]);
    tenths(arc, pos, coronal);
    /* half circumferences Fpz - Oz through T7 and through T8 (10% level), Nz - Iz through T9 and T10 (0%) */
    if ((st = vp_scalp_arc_build(v, at(pos, "Fpz"), at(pos, "Oz"), at(pos, "T7"), "left circumference", arc))) goto done;
    tenths(arc, pos, circ_l);
    if ((st = vp_scalp_arc_build(v, at(pos, "Fpz"), at(pos, "Oz"), at(pos, "T8"), "right circumference", arc))) goto done;
    tenths(arc, pos, circ_r);
    if ((st = vp_scalp_arc_build(v, at(pos, "Nz"), at(pos, "Iz"), at(pos, "T9"), "left 0% contour", arc))) goto done;
    tenths(arc, pos, base_l);
    if ((st = vp_scalp_arc_build(v, at(pos, "Nz"), at(pos, "Iz"), at(pos, "T10"), "right 0% contour", arc))) goto done;
    tenths(arc, pos, base_r);
    for (int r = 0; r < 6 && !st; r++) st = transverse(v, arc, pos, rows[r].left, rows[r].mid, rows[r].right, rows[r].names);
done:
    free(arc);
    return st;
}

vp_status vp_1020_position(const vp_labels *v, const char *name, double xyz_mm[3])
{
    int is1020 = 0;
    for (int i = 0; vp_1020_names[i] && !is1020; i++) is1020 = strcasecmp(name, vp_1020_names[i]) == 0;
    if (!is1020) return vp_error_set(VP_ERR_ARG, "'%s' is not a 10-20 position", name);
    double(*pos)[3] = malloc(sizeof(double[VP_1010_COUNT][3]));
    if (!pos) return vp_error_set(VP_ERR_MEM, "10-20 positions: out of memory");
    vp_status st = vp_1010_positions(v, pos);
    if (!st) memcpy(xyz_mm, pos[vp_1010_index(name)], 3 * sizeof(double));
    free(pos);
    return st;
}

vp_status vp_position_resolve(const vp_labels *v, const char *spec, double xyz_mm[3])
{
    double(*table)[3] = NULL;
    vp_status st = vp_position_resolve_table(v, spec, &table, xyz_mm);
    free(table);
    return st;
}

vp_status vp_position_resolve_table(const vp_labels *v, const char *spec, double (**table)[3], double xyz_mm[3])
{
    /* RAS coordinates: three comma-separated numbers */
    if (strchr(spec, ',')) {
        char *end;
        const char *s = spec;
        for (int a = 0; a < 3; a++) {
            xyz_mm[a] = strtod(s, &end);
            if (end == s || !isfinite(xyz_mm[a]) || (a < 2 && *end != ',') || (a == 2 && *end != '\0'))
                return vp_error_set(VP_ERR_ARG, "position '%s': expected x,y,z in mm", spec);
            s = end + 1;
        }
        return VP_OK;
    }
    /* a landmark (given, detected, measured or placed by a cap) before the arcs' position */
    for (int i = 0; i < v->n_landmarks; i++)
        if (strcasecmp(v->landmarks[i].name, spec) == 0) {
            memcpy(xyz_mm, v->landmarks[i].xyz_mm, sizeof v->landmarks[i].xyz_mm);
            return VP_OK;
        }
    int idx = vp_1010_index(spec);
    if (idx >= 0) {
        /* a measured or cap position stored under the canonical name of an alias (T3 -> T7) */
        const vp_landmark *l = vp_labels_find_landmark(v, vp_1010_names[idx]);
        if (l) {
            memcpy(xyz_mm, l->xyz_mm, sizeof l->xyz_mm);
            return VP_OK;
        }
        if (!*table) {
            double(*pos)[3] = malloc(sizeof(double[VP_1010_COUNT][3]));
            if (!pos) return vp_error_set(VP_ERR_MEM, "10-10 positions: out of memory");
            vp_status st = vp_1010_positions(v, pos);
            if (st) {
                free(pos);
                return st;
            }
            *table = pos;
        }
        memcpy(xyz_mm, (*table)[idx], 3 * sizeof(double));
        return VP_OK;
    }
    /* a landmark by an alias (LPA, NAS, RPA, IN) */
    const char *canon = vp_landmark_canonical(spec);
    const vp_landmark *l = canon ? vp_labels_find_landmark(v, canon) : NULL;
    if (l) {
        memcpy(xyz_mm, l->xyz_mm, sizeof l->xyz_mm);
        return VP_OK;
    }
    char known[512] = "";
    for (int i = 0; i < v->n_landmarks; i++) {
        size_t n = strlen(known);
        if (n + strlen(v->landmarks[i].name) + 8 >= sizeof known) {
            snprintf(known + n, sizeof known - n, ", ...");
            break;
        }
        snprintf(known + n, sizeof known - n, "%s%s", n ? ", " : "", v->landmarks[i].name);
    }
    return vp_error_set(VP_ERR_ARG,
                        "position '%s' is neither a 10-10 name (Fp1, C3, FC5, ...), a landmark of the volume (%s) nor "
                        "x,y,z in mm",
                        spec, known[0] ? known : "none");
}
