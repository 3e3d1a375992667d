/* Synthetic VHP-like cryosection photographs of a label volume. Colours per tissue after the
 * VHP-Female photographs (blue gelatin, yellow fat, red-brown muscle, ivory bone); texture is
 * hashed value noise, noise is Gaussian (Box-Muller), both from counter-based hashes so every
 * slice renders the same whatever the thread order. */
#include "vp_cryosim.h"

#include <math.h>
#include <string.h>
#include <strings.h>

void vp_cryosim_defaults(vp_cryosim_opts *o)
{
    o->noise = 6.0;
    o->jitter_px = 0.0;
    o->drift_px = 0.0;
    o->texture = 0.04;
    o->texture_cell_px = 5.0;
    o->gradient = 0.06;
    o->seed = 1;
    o->palette = NULL;
    o->gel[0] = 40, o->gel[1] = 130, o->gel[2] = 192;
}

typedef struct {
    const char *name;
    uint8_t rgb[3];
} named_rgb;

/* Pairwise at least ~30 apart in RGB, none with blue well above red (that is gelatin). */
static const named_rgb k_palette[] = {
    {"skin", {222, 180, 150}},        {"fat", {238, 218, 140}},        {"muscle", {150, 45, 40}},
    {"skull", {232, 228, 205}},       {"jaw", {205, 190, 150}},        {"spine", {200, 140, 110}},
    {"scapula", {180, 170, 120}},     {"humerus", {250, 205, 180}},    {"csf", {70, 75, 80}},
    {"grey_matter", {160, 120, 115}}, {"white_matter", {212, 196, 192}}, {"cerebellum", {128, 92, 88}},
    {"ventricles", {100, 58, 72}},     {"eye", {232, 236, 238}},        {"tongue", {190, 85, 105}},
    {"sinus", {18, 16, 16}},          {"lung", {205, 120, 128}},       {"trachea", {150, 160, 140}},
    {"aorta", {110, 20, 30}},         {"vena_cava", {80, 30, 62}},     {"bone", {232, 228, 205}},
};

void vp_cryosim_tissue_rgb(const vp_tissue *t, uint8_t rgb[3])
{
    for (size_t i = 0; i < sizeof k_palette / sizeof k_palette[0]; i++)
        if (strcasecmp(t->name, k_palette[i].name) == 0) {
            memcpy(rgb, k_palette[i].rgb, 3);
            return;
        }
    memcpy(rgb, t->rgb, 3);
    if (rgb[2] > rgb[0]) { /* blue-dominant display colours would read as gelatin */
        uint8_t s = rgb[0];
        rgb[0] = rgb[2], rgb[2] = s;
    }
}

static uint64_t mix64(uint64_t x)
{
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}

static double u01(uint64_t h) { return ((h >> 11) + 0.5) * (1.0 / 9007199254740992.0); }

static uint64_t key(uint64_t seed, uint64_t a, uint64_t b, uint64_t c, uint64_t d)
{
    return mix64(seed ^ mix64((a * 0x9E3779B97F4A7C15ULL) ^ mix64((b + 0x632BE59BD9B4E019ULL) ^ mix64(c ^ mix64(d)))));
}

/* Smooth value noise in [-1, 1] with cells of `cell` pixels. */
static double value_noise(uint64_t seed, int tissue, int k, double x, double y, double cell)
{
    double fx = x / cell, fy = y / cell;
    int ix = (int)floor(fx), iy = (int)floor(fy);
    double tx = fx - ix, ty = fy - iy;
    tx = tx * tx * (3 - 2 * tx), ty = ty * ty * (3 - 2 * ty);
    double v[4];
    for (int c = 0; c < 4; c++)
        v[c] = 2 * u01(key(seed, (uint64_t)tissue, (uint64_t)k, (uint64_t)(uint32_t)(ix + (c & 1)),
                           (uint64_t)(uint32_t)(iy + (c >> 1)))) - 1;
    return (v[0] * (1 - tx) + v[1] * tx) * (1 - ty) + (v[2] * (1 - tx) + v[3] * tx) * ty;
}

void vp_cryosim_jitter(const vp_cryosim_opts *o, int k, int nz, int *dx, int *dy)
{
    *dx = *dy = 0;
    if (o->jitter_px > 0) {
        int J = (int)floor(o->jitter_px);
        *dx = (int)floor(u01(key(o->seed, 0xD1, (uint64_t)k, 1, 0)) * (2 * J + 1)) - J;
        *dy = (int)floor(u01(key(o->seed, 0xD1, (uint64_t)k, 2, 0)) * (2 * J + 1)) - J;
    }
    if (o->drift_px > 0 && nz > 1) {
        double t = (double)k / (nz - 1);
        *dx += (int)lround(o->drift_px * t);
        *dy += (int)lround(0.5 * o->drift_px * sin(3.141592653589793 * t));
    }
}

vp_status vp_cryosim_slice(const vp_labels *v, int k, const vp_cryosim_opts *o, uint8_t *rgb, uint16_t *truth)
{
    const vp_grid *g = &v->grid;
    if (k < 0 || k >= g->nz) return vp_error_set(VP_ERR_ARG, "cryosim: slice %d outside 0..%d", k, g->nz - 1);
    static const uint8_t unknown[3] = {128, 128, 100};
    int dx, dy;
    vp_cryosim_jitter(o, k, g->nz, &dx, &dy);
    const int nx = g->nx, ny = g->ny;
    const uint16_t *sl = v->labels + (size_t)nx * ny * k;
    uint16_t last_id = 0xFFFF;
    uint8_t last_rgb[3] = {0, 0, 0};
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            int si = i - dx, sj = j - dy;
            uint16_t id = (si >= 0 && sj >= 0 && si < nx && sj < ny) ? sl[(size_t)sj * nx + si] : 0;
            truth[(size_t)j * nx + i] = id;
            const uint8_t *base;
            if (id == 0) {
                base = o->gel;
            } else {
                if (id != last_id) {
                    const vp_tissue *p = o->palette ? vp_tissue_table_find_id(o->palette, id) : NULL;
                    const vp_tissue *t = vp_tissue_table_find_id(&v->tissues, id);
                    if (p) memcpy(last_rgb, p->rgb, 3);
                    else if (t) vp_cryosim_tissue_rgb(t, last_rgb);
                    else memcpy(last_rgb, unknown, 3);
                    last_id = id;
                }
                base = last_rgb;
            }
            /* Texture is attached to the anatomy (source coordinates), illumination to the frame. */
            double tex = 1 + o->texture * value_noise(o->seed, id, k, si, sj, o->texture_cell_px);
            double ill = 1 + o->gradient * ((double)i / nx - 0.5 + 0.5 * ((double)j / ny - 0.5));
            uint64_t h = key(o->seed, 0xA0, (uint64_t)k, (uint64_t)j, (uint64_t)i);
            for (int c = 0; c < 3; c++) {
                double n = 0;
                if (o->noise > 0) {
                    uint64_t h1 = mix64(h + (uint64_t)c * 2 + 1), h2 = mix64(h + (uint64_t)c * 2 + 2);
                    n = o->noise * sqrt(-2 * log(u01(h1))) * cos(6.283185307179586 * u01(h2));
                }
                double val = base[c] * tex * ill + n;
                rgb[3 * ((size_t)j * nx + i) + c] = (uint8_t)(val < 0 ? 0 : val > 255 ? 255 : lround(val));
            }
        }
    return VP_OK;
}
