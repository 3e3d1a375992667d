/* A picture of closed tissue surfaces for `voxphantom report`: orthographic projection, a
 * per-pixel z-buffer with barycentric triangle rasterisation, Lambert shading (two-sided, so a
 * clipped or inward face still shows) and translucent surfaces (their front faces only) blended
 * over the opaque ones. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vp_report.h"

typedef struct {
    int w, h;
    float *z;
    uint8_t *rgb;
    double m[3][3]; /* world -> view rotation: rows are the screen x, screen y (up), depth (to viewer) */
    double scale, cx, cy, c0[3];
} view;

static void project(const view *v, const double *p, double out[3])
{
    double d[3] = {p[0] - v->c0[0], p[1] - v->c0[1], p[2] - v->c0[2]};
    double r[3];
    for (int i = 0; i < 3; i++) r[i] = v->m[i][0] * d[0] + v->m[i][1] * d[1] + v->m[i][2] * d[2];
    out[0] = v->cx + v->scale * r[0];
    out[1] = v->cy - v->scale * r[1];
    out[2] = r[2];
}

static void draw_mesh(view *v, const vp_mesh *m, const uint8_t col[3], double alpha, int pass)
{
    const double light[3] = {0.35, 0.45, 0.82};
    for (int32_t t = 0; t < m->nt; t++) {
        double q[3][3];
        for (int k = 0; k < 3; k++) project(v, m->P + 3 * (size_t)m->t[3 * (size_t)t + k], q[k]);
        double ux = q[1][0] - q[0][0], uy = q[1][1] - q[0][1], wx = q[2][0] - q[0][0], wy = q[2][1] - q[0][1];
        double area = ux * wy - uy * wx;
        if (fabs(area) < 1e-12) continue;
        /* normal in view space (y flipped back to up) for the shading */
        double a[3] = {q[1][0] - q[0][0], -(q[1][1] - q[0][1]), q[1][2] - q[0][2]};
        double b[3] = {q[2][0] - q[0][0], -(q[2][1] - q[0][1]), q[2][2] - q[0][2]};
        double n[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
        double nn = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (nn <= 0) continue;
        /* a translucent surface shows only its side facing the viewer (outward normals), so that
         * its far side does not darken the picture a second time */
        if (pass == 1 && n[2] < 0) continue;
        double lam = fabs(n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / nn;
        double shade = 0.3 + 0.7 * lam;
        int x0 = (int)floor(fmin(q[0][0], fmin(q[1][0], q[2][0]))), x1 = (int)ceil(fmax(q[0][0], fmax(q[1][0], q[2][0])));
        int y0 = (int)floor(fmin(q[0][1], fmin(q[1][1], q[2][1]))), y1 = (int)ceil(fmax(q[0][1], fmax(q[1][1], q[2][1])));
        if (x0 < 0) x0 = 0;
        if (y0 < 0) y0 = 0;
        if (x1 > v->w - 1) x1 = v->w - 1;
        if (y1 > v->h - 1) y1 = v->h - 1;
        for (int y = y0; y <= y1; y++)
            for (int x = x0; x <= x1; x++) {
                double px = x + 0.5 - q[0][0], py = y + 0.5 - q[0][1];
                double l1 = (px * wy - py * wx) / area, l2 = (ux * py - uy * px) / area, l0 = 1 - l1 - l2;
                if (l0 < 0 || l1 < 0 || l2 < 0) continue;
                float z = (float)(l0 * q[0][2] + l1 * q[1][2] + l2 * q[2][2]);
                size_t i = (size_t)y * v->w + x;
                if (z <= v->z[i]) continue;
                uint8_t *o = v->rgb + 3 * i;
                if (pass == 0) {
                    v->z[i] = z;
                    for (int c = 0; c < 3; c++) o[c] = (uint8_t)lround(fmin(255, col[c] * shade));
                } else {
                    /* translucent: blend without writing depth, so what lies behind stays visible */
                    for (int c = 0; c < 3; c++) o[c] = (uint8_t)lround(fmin(255, (1 - alpha) * o[c] + alpha * col[c] * shade));
                }
            }
    }
}

vp_status vp_mesh_render(const vp_mesh *meshes, int n, const uint8_t *rgb, const double *alpha, double az_deg,
                         double el_deg, int w, int h, uint8_t *rgb_out)
{
    if (w < 1 || h < 1 || n < 1) return vp_error_set(VP_ERR_ARG, "render: nothing to draw");
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < n; k++)
        for (int32_t p = 0; p < meshes[k].np; p++)
            for (int a = 0; a < 3; a++) lo[a] = fmin(lo[a], meshes[k].P[3 * (size_t)p + a]), hi[a] = fmax(hi[a], meshes[k].P[3 * (size_t)p + a]);
    if (!(hi[0] >= lo[0])) return vp_error_set(VP_ERR_ARG, "render: the surfaces have no nodes");
    view v = {w, h, malloc((size_t)w * h * sizeof(float)), rgb_out, {{0}}, 1, w / 2.0, h / 2.0, {0}};
    if (!v.z) return vp_error_set(VP_ERR_MEM, "render: out of memory");
    for (size_t i = 0; i < (size_t)w * h; i++) v.z[i] = -INFINITY;
    for (size_t i = 0; i < (size_t)w * h * 3; i++) rgb_out[i] = 255;
    /* camera: looking from the front (+y, the face) turned by az about z, raised by el */
    double az = az_deg * M_PI / 180, el = el_deg * M_PI / 180;
    double dir[3] = {sin(az) * cos(el), cos(az) * cos(el), sin(el)}; /* towards the viewer */
    double right[3] = {-cos(az), sin(az), 0};                         /* screen x: patient's right seen from the front */
    double up[3] = {dir[1] * right[2] - dir[2] * right[1], dir[2] * right[0] - dir[0] * right[2], dir[0] * right[1] - dir[1] * right[0]};
    if (up[2] < 0) up[0] = -up[0], up[1] = -up[1], up[2] = -up[2];
    for (int a = 0; a < 3; a++) v.m[0][a] = right[a], v.m[1][a] = up[a], v.m[2][a] = dir[a], v.c0[a] = 0.5 * (lo[a] + hi[a]);
    double rad = 0.5 * sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
    v.scale = 0.5 * fmin(w, h) / (rad > 0 ? rad : 1) * 0.98;
    for (int pass = 0; pass < 2; pass++)
        for (int k = 0; k < n; k++) {
            int translucent = alpha && alpha[k] < 1;
            if (translucent == pass) draw_mesh(&v, &meshes[k], rgb + 3 * k, alpha ? alpha[k] : 1, pass);
        }
    free(v.z);
    return VP_OK;
}
