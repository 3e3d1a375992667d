/* Caps: files of named positions in their own frame (a template head's MNI coordinates, a
 * digitiser's head frame), placed on a label volume by the affine map that best carries the
 * names the cap shares with the volume (its fiducials to the volume's landmarks, its 10-10 names
 * to the volume's proportional arcs) and then projected onto the skin. */
#include "vp_positions.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "points_file.h"
#include "scalp_arc.h"
#include "vp_data.h"
#include "vp_log.h"

/* A fit worse than this is a cap that does not belong to the head (another frame, mislabelled names). */
#define MAX_FIT_RMS_MM 15.0

vp_status vp_cap_read(const char *path, vp_cap *cap)
{
    char shipped[4096];
    const char *p = path;
    /* "caps/EEG10-10.csv" or "EEG10-10.csv" name a shipped cap when no such file is here */
    if (access(path, F_OK) != 0 && path[0] != '/') {
        const char *base = strncmp(path, "caps/", 5) == 0 ? path + 5 : path;
        char rel[4096];
        snprintf(rel, sizeof rel, "caps/%s", base);
        if (vp_data_path(rel, shipped, sizeof shipped) == VP_OK) p = shipped;
        vp_error_clear();
    }
    int *line;
    vp_status st = vp_points_read(p, cap, &line);
    free(line);
    return st;
}

/* The volume's point for a cap name: a fiducial landmark, or a 10-10 position (pos may be NULL
 * when the volume's 10-10 positions are not available). */
static const double *volume_point(const vp_labels *v, double (*pos)[3], const char *name)
{
    const char *c = vp_landmark_canonical(name);
    if (c && (strcmp(c, "nasion") == 0 || strcmp(c, "inion") == 0 || strcmp(c, "preauricular_left") == 0 ||
              strcmp(c, "preauricular_right") == 0)) {
        const vp_landmark *l = vp_labels_find_landmark(v, c);
        if (l) return l->xyz_mm;
    }
    int i = vp_1010_index(name);
    return pos && i >= 0 ? pos[i] : NULL;
}

/* Least-squares affine map y = A x + t from n point pairs: the 4x4 normal equations, solved by
 * Gaussian elimination with partial pivoting; 0 when the points do not span 3-D (too few, or
 * nearly coplanar: the smallest spread of the source points below 1% of the largest). */
static int fit_affine(const double (*x)[3], const double (*y)[3], int n, double m[3][4], double *rms)
{
    if (n < 4) return 0;
    double c[3] = {0, 0, 0}, cov[3][3] = {{0}};
    for (int i = 0; i < n; i++)
        for (int a = 0; a < 3; a++) c[a] += x[i][a] / n;
    for (int i = 0; i < n; i++)
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) cov[a][b] += (x[i][a] - c[a]) * (x[i][b] - c[b]) / n;
    /* det / (trace/3)^3 is 1 for an isotropic spread and 0 for a flat one */
    double tr = cov[0][0] + cov[1][1] + cov[2][2];
    double det = cov[0][0] * (cov[1][1] * cov[2][2] - cov[1][2] * cov[2][1]) -
                 cov[0][1] * (cov[1][0] * cov[2][2] - cov[1][2] * cov[2][0]) +
                 cov[0][2] * (cov[1][0] * cov[2][1] - cov[1][1] * cov[2][0]);
    if (!(tr > 0) || det / pow(tr / 3, 3) < 1e-4) return 0;
    double N[4][8] = {{0}};
    for (int i = 0; i < n; i++) {
        double f[4] = {x[i][0] - c[0], x[i][1] - c[1], x[i][2] - c[2], 1};
        for (int p = 0; p < 4; p++) {
            for (int q = 0; q < 4; q++) N[p][q] += f[p] * f[q];
            for (int a = 0; a < 3; a++) N[p][4 + a] += f[p] * y[i][a];
        }
    }
    for (int col = 0; col < 4; col++) {
        int piv = col;
        for (int r = col + 1; r < 4; r++)
            if (fabs(N[r][col]) > fabs(N[piv][col])) piv = r;
        if (!(fabs(N[piv][col]) > 1e-12)) return 0;
        for (int k = 0; k < 8; k++) {
            double t = N[col][k];
            N[col][k] = N[piv][k], N[piv][k] = t;
        }
        for (int r = 0; r < 4; r++) {
            if (r == col) continue;
            double f = N[r][col] / N[col][col];
            for (int k = 0; k < 8; k++) N[r][k] -= f * N[col][k];
        }
    }
    for (int a = 0; a < 3; a++) {
        for (int p = 0; p < 3; p++) m[a][p] = N[p][4 + a] / N[p][p];
        /* the translation, with the centring of x undone */
        m[a][3] = N[3][4 + a] / N[3][3] - (m[a][0] * c[0] + m[a][1] * c[1] + m[a][2] * c[2]);
    }
    double ss = 0;
    for (int i = 0; i < n; i++)
        for (int a = 0; a < 3; a++) {
            double e = m[a][0] * x[i][0] + m[a][1] * x[i][1] + m[a][2] * x[i][2] + m[a][3] - y[i][a];
            ss += e * e;
        }
    *rms = sqrt(ss / n);
    return 1;
}

/* The fiducial frame of four points (nasion, inion, left and right preauricular): origin at the
 * preauricular midpoint, e0 towards the right one, e1 towards the nasion (orthogonalised), e2 up;
 * the scales are the preauricular and the nasion-inion distances. */
static int fiducial_frame(const double *f[4], double o[3], double e[3][3], double len[3])
{
    for (int a = 0; a < 3; a++) {
        o[a] = 0.5 * (f[2][a] + f[3][a]);
        e[0][a] = f[3][a] - f[2][a];
        e[1][a] = f[0][a] - f[1][a];
    }
    len[0] = sqrt(e[0][0] * e[0][0] + e[0][1] * e[0][1] + e[0][2] * e[0][2]);
    len[1] = sqrt(e[1][0] * e[1][0] + e[1][1] * e[1][1] + e[1][2] * e[1][2]);
    len[2] = 0.5 * (len[0] + len[1]);
    if (!(len[0] > 1e-6 && len[1] > 1e-6)) return 0;
    for (int a = 0; a < 3; a++) e[0][a] /= len[0];
    double d = e[1][0] * e[0][0] + e[1][1] * e[0][1] + e[1][2] * e[0][2];
    for (int a = 0; a < 3; a++) e[1][a] -= d * e[0][a];
    double n1 = sqrt(e[1][0] * e[1][0] + e[1][1] * e[1][1] + e[1][2] * e[1][2]);
    if (!(n1 > 1e-6)) return 0;
    for (int a = 0; a < 3; a++) e[1][a] /= n1;
    e[2][0] = e[0][1] * e[1][2] - e[0][2] * e[1][1];
    e[2][1] = e[0][2] * e[1][0] - e[0][0] * e[1][2];
    e[2][2] = e[0][0] * e[1][1] - e[0][1] * e[1][0];
    return 1;
}

/* The map from the cap's fiducial frame to the volume's, each axis scaled by the ratio of the
 * frames' lengths (what caps with only fiducials and their own names, such as EGI nets, allow). */
static int fit_fiducials(const vp_labels *v, const vp_cap *cap, double m[3][4])
{
    static const char *const names[4] = {"nasion", "inion", "preauricular_left", "preauricular_right"};
    const double *fc[4] = {NULL}, *fv[4];
    for (int k = 0; k < 4; k++) {
        const vp_landmark *l = vp_labels_find_landmark(v, names[k]);
        if (!l) return 0;
        fv[k] = l->xyz_mm;
        for (int i = 0; i < cap->n; i++) {
            const char *c = vp_landmark_canonical(cap->name[i]);
            if (c && strcmp(c, names[k]) == 0 && (!fc[k] || cap->fiducial[i])) fc[k] = cap->xyz[i];
        }
        if (!fc[k]) return 0;
    }
    double oc[3], ec[3][3], lc[3], ov[3], ev[3][3], lv[3];
    if (!fiducial_frame(fc, oc, ec, lc) || !fiducial_frame(fv, ov, ev, lv)) return 0;
    /* y = ov + sum_k ev_k (lv_k / lc_k) ec_k . (x - oc) */
    for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++) {
            m[a][b] = 0;
            for (int k = 0; k < 3; k++) m[a][b] += ev[k][a] * (lv[k] / lc[k]) * ec[k][b];
        }
        m[a][3] = ov[a] - (m[a][0] * oc[0] + m[a][1] * oc[1] + m[a][2] * oc[2]);
    }
    return 1;
}

vp_status vp_cap_apply(vp_labels *v, const vp_cap *cap, const char *what, double *rms_mm)
{
    vp_status st = VP_OK;
    double(*pos)[3] = malloc(sizeof(double[VP_1010_COUNT][3]));
    double(*x)[3] = malloc(sizeof(double[3]) * (size_t)cap->n), (*y)[3] = malloc(sizeof(double[3]) * (size_t)cap->n);
    vp_skin skin = {0};
    if (!pos || !x || !y) {
        st = vp_error_set(VP_ERR_MEM, "%s: out of memory", what);
        goto done;
    }
    int have_landmarks = vp_labels_find_landmark(v, "nasion") || vp_labels_find_landmark(v, "inion") ||
                         vp_labels_find_landmark(v, "preauricular_left") ||
                         vp_labels_find_landmark(v, "preauricular_right");
    int have_1010 = have_landmarks && vp_1010_positions(v, pos) == VP_OK;
    vp_error_clear();
    int n = 0;
    for (int i = 0; i < cap->n; i++) {
        const double *q = volume_point(v, have_1010 ? pos : NULL, cap->name[i]);
        if (!q) continue;
        memcpy(x[n], cap->xyz[i], sizeof x[n]);
        memcpy(y[n], q, sizeof y[n]);
        n++;
    }
    double m[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}, rms = 0;
    char how[128];
    if (!have_landmarks) {
        snprintf(how, sizeof how, "in the volume's own frame (it has no landmarks)");
    } else if (fit_affine((const double(*)[3])x, (const double(*)[3])y, n, m, &rms)) {
        snprintf(how, sizeof how, "by an affine fit to %d shared names, rms %.1f mm", n, rms);
    } else if (fit_fiducials(v, cap, m)) {
        snprintf(how, sizeof how, "by its fiducials (Nz, Iz, LPA, RPA) on the volume's landmarks");
    } else {
        st = vp_error_set(VP_ERR_ARG,
                          "%s: the cap shares %d names with the volume's landmarks and 10-10 positions, too few to place "
                          "it (it needs the fiducials Nz, Iz, LPA and RPA, or 4 or more shared names that span the head)",
                          what, n);
        goto done;
    }
    if (rms_mm) *rms_mm = rms;
    if (have_landmarks && rms > MAX_FIT_RMS_MM) {
        st = vp_error_set(VP_ERR_ARG, "%s: the cap does not fit the head (rms %.1f mm over %d shared names)", what, rms, n);
        goto done;
    }
    /* a fitted cap goes onto the scalp along rays from the head's centre (the landmarks' mean), as
     * a cap sits on a head; a cap in the volume's own frame to the nearest skin, within a limit */
    double centre[3] = {0, 0, 0};
    int nc = 0;
    for (int i = 0; i < v->n_landmarks; i++) {
        const char *c = v->landmarks[i].name;
        if (strcmp(c, "nasion") && strcmp(c, "inion") && strcmp(c, "preauricular_left") && strcmp(c, "preauricular_right"))
            continue;
        for (int a = 0; a < 3; a++) centre[a] += v->landmarks[i].xyz_mm[a];
        nc++;
    }
    for (int a = 0; a < 3 && nc; a++) centre[a] /= nc;
    if (!have_landmarks && (st = vp_skin_build(v, &skin))) goto done;
    for (int i = 0; i < cap->n && !st; i++) {
        if (cap->fiducial[i]) continue; /* the cap's fiducials place it; the volume keeps its own */
        double p[3], s[3];
        for (int a = 0; a < 3; a++)
            p[a] = m[a][0] * cap->xyz[i][0] + m[a][1] * cap->xyz[i][1] + m[a][2] * cap->xyz[i][2] + m[a][3];
        if (have_landmarks) {
            double d[3] = {p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]};
            double t = vp_normalise3(d) ? vp_ray_to_scalp(v, centre, d) : -1;
            if (t < 0) {
                st = vp_error_set(VP_ERR_ARG, "%s: no scalp in the direction of position '%s'", what, cap->name[i]);
                break;
            }
            for (int a = 0; a < 3; a++) s[a] = centre[a] + t * d[a];
        } else {
            double dist = vp_skin_nearest(&skin, p, s);
            if (dist > VP_LANDMARK_MAX_OFF_SKIN_MM) {
                st = vp_error_set(VP_ERR_ARG,
                                  "%s: position '%s' lies %.1f mm from the skin (more than %g mm): give the volume's "
                                  "landmarks so that the cap can be fitted",
                                  what, cap->name[i], dist, VP_LANDMARK_MAX_OFF_SKIN_MM);
                break;
            }
        }
        st = vp_labels_set_landmark(v, cap->name[i], s);
    }
    if (!st) vp_log_info("%s: %d positions placed %s", what, cap->n, how);
done:
    vp_skin_free(&skin);
    free(pos), free(x), free(y);
    return st;
}
