/* The anatomy of the procedural head-neck-shoulders phantom, as signed-distance-like fields (mm,
 * RAS+, origin midway between the preauricular points): adult proportions (head circumference
 * about 55 cm, biacromial width about 37 cm, skull 6.5 mm on the vault, 3 mm CSF, 2 mm skin),
 * tissues of the study's tDCS model (Fig. 5.1). Shapes: octant ellipsoids, capsules and rounded
 * boxes joined by smooth unions (phantom_sdf.h); the dimensions are documented in
 * docs/phantoms.md. */
#include "phantom_anatomy.h"

#include <math.h>

#include "phantom_sdf.h"

#define FAR 1e9

/* ---- outer body ------------------------------------------------------------------------------ */
/* Intracranial cavity before its floor is shaped: egg-shaped, longer behind the ears. */
static const ph_oell k_cavity_ell = {{0, -5, 28}, {65, 82, 63}, {65, 90, 63}};
static const ph_oell k_cerebellum = {{0, -56, -26}, {48, 28, 20}, {48, 28, 21}};
static const ph_rbox k_face = {{0, 45, -30}, {60, 45, 62}, 24};
static const ph_oell k_nose = {{0, 90, -4}, {11, 16, 20}, {11, 16, 20}};
static const ph_caps k_neck = {{0, -12, -40}, {0, -8, -180}, 56, 60};
static const ph_rbox k_torso = {{0, -4, -305}, {150, 104, 145}, 65};
static const ph_caps k_shoulder = {{30, -18, -186}, {188, -16, -206}, 32, 32};
static const ph_caps k_arm = {{196, -14, -214}, {212, -14, -400}, 40, 40};
/* The phantom ends in a shallow bowl below the upper chest (no grid-aligned cut). */
#define BOWL_Z (-345.0)
#define BOWL_K 0.0006
/* Scalp = cavity grown by skull 6.5 + fat 3.5 + skin 2 mm; occiput grown around the cerebellum. */
#define SCALP_OVER_CAVITY 12.0
#define SCALP_OVER_CEREBELLUM 16.5

/* ---- head interior --------------------------------------------------------------------------- */
static const ph_oell k_eye = {{31, 70, 12}, {12, 12, 12}, {12, 12, 12}};
static const ph_rbox k_facebone = {{0, 62, -20}, {42, 24, 20}, 10};   /* maxilla, cheekbones */
static const ph_rbox k_ethmoid = {{0, 64, 10}, {15, 22, 14}, 6};      /* nasal bones between the eyes */
static const ph_oell k_sinus_maxillary = {{20, 62, -18}, {11, 14, 13}, {11, 14, 13}};
static const ph_oell k_sinus_nasal = {{0, 66, -14}, {6, 20, 17}, {6, 20, 17}};
static const ph_oell k_tongue = {{0, 42, -56}, {24, 34, 17}, {24, 34, 17}};
static const ph_caps k_jaw[4] = {{{0, 76, -80}, {26, 66, -78}, 9, 9},
                                 {{26, 66, -78}, {40, 36, -74}, 9, 8},
                                 {{40, 36, -74}, {44, 10, -68}, 8, 8},
                                 {{44, 10, -68}, {48, 4, -14}, 7, 6}};
static const ph_oell k_ventricle = {{11, -4, 36}, {7, 28, 10}, {7, 28, 10}};
#define VENTRICLE_BEND 0.012 /* horns drop by this * (y - yc)^2 mm */
static const ph_caps k_brainstem = {{0, -26, 12}, {0, -34, -48}, 11, 10};

/* ---- neck and chest -------------------------------------------------------------------------- */
static const ph_caps k_trachea[2] = {{{0, 26, -92}, {0, 18, -180}, 8.5, 8.5}, {{0, 18, -180}, {0, 0, -262}, 8.5, 8.5}};
static const ph_caps k_bronchus = {{0, 0, -262}, {28, -8, -300}, 6, 6};
static const ph_caps k_aorta[4] = {{{14, 30, -350}, {10, 28, -250}, 12, 12},
                                   {{10, 28, -250}, {-6, 18, -214}, 12, 11},
                                   {{-6, 18, -214}, {-24, -18, -236}, 11, 11},
                                   {{-24, -18, -236}, {-24, -26, -350}, 11, 11}};
static const ph_caps k_cava = {{32, 20, -350}, {28, 14, -222}, 10, 10};
static const ph_oell k_lung = {{80, -4, -335}, {56, 70, 155}, {56, 66, 155}};
static const ph_caps k_spine[4] = {{{0, -16, -52}, {0, -12, -110}, 12, 12},
                                   {{0, -12, -110}, {0, -24, -180}, 12, 13},
                                   {{0, -24, -180}, {0, -40, -250}, 13, 15},
                                   {{0, -40, -250}, {0, -48, -352}, 15, 15}};
static const ph_oell k_scapula_plate = {{90, -80, -258}, {40, 7, 62}, {40, 7, 62}};
#define SCAPULA_TILT 0.2618 /* rad: the plate follows the back of the ribcage */
static const ph_caps k_scapula_spine[2] = {{{56, -90, -212}, {150, -62, -200}, 6, 6},
                                           {{150, -62, -200}, {186, -34, -195}, 7, 7}};
static const ph_oell k_humerus_head = {{186, -14, -212}, {22, 22, 22}, {22, 22, 22}};
static const ph_caps k_humerus_shaft = {{188, -14, -212}, {208, -14, -400}, 12, 12};

static inline void fold(const double p[3], double q[3])
{
    q[0] = fabs(p[0]);
    q[1] = p[1];
    q[2] = p[2];
}

static double bowl(const double p[3])
{
    double zc = BOWL_Z + BOWL_K * (p[0] * p[0] + p[1] * p[1]);
    double gx = 2 * BOWL_K * p[0], gy = 2 * BOWL_K * p[1];
    return (zc - p[2]) / sqrt(1 + gx * gx + gy * gy);
}

double ph_body(const double p[3], uint32_t mask, double depth)
{
    double q[3];
    fold(p, q);
    double cut = bowl(q);
#define ON(part) (mask & (1u << (part)))
    /* Deep inside one part (and above the bowl) is deep inside the union: no need for the rest. */
    if (cut < -depth) {
        double d = FAR;
        if (ON(PH_TORSO) && (d = ph_rbox_sd(&k_torso, q)) < -depth) return ph_max(d, cut);
        if (ON(PH_NECK) && (d = ph_caps_sd(&k_neck, q)) < -depth) return ph_max(d, cut);
        if (ON(PH_HEAD) && (d = ph_oell_sd(&k_cavity_ell, q) - SCALP_OVER_CAVITY) < -depth) return ph_max(d, cut);
    }
    double head = FAR, trunk = FAR;
    if (ON(PH_HEAD))
        head = ph_smin(ph_oell_sd(&k_cavity_ell, q) - SCALP_OVER_CAVITY,
                       ph_oell_sd(&k_cerebellum, q) - SCALP_OVER_CEREBELLUM, 8);
    if (ON(PH_FACE)) head = ph_smin(head, ph_rbox_sd(&k_face, q), 15);
    if (ON(PH_NOSE)) head = ph_smin(head, ph_oell_sd(&k_nose, q), 6);
    if (ON(PH_NECK)) trunk = ph_caps_sd(&k_neck, q);
    if (ON(PH_TORSO)) trunk = ph_smin(trunk, ph_rbox_sd(&k_torso, q), 40);
    if (ON(PH_SHOULDER)) trunk = ph_smin(trunk, ph_caps_sd(&k_shoulder, q), 30);
    if (ON(PH_ARM)) trunk = ph_smin(trunk, ph_caps_sd(&k_arm, q), 20);
#undef ON
    return ph_max(ph_smin(head, trunk, 25), cut);
}

double ph_fat_mm(double z) { return 3.5 + 2.5 * ph_smoothstep(z, -60, -170); }

/* ---- head ------------------------------------------------------------------------------------ */
/* Cranial base: anterior fossa (above the orbits), middle fossa (temporal lobes), posterior
 * fossa (cerebellum), joined by smooth steps; distance normalised by the floor's slope. */
static double cranial_floor(const double p[3])
{
    /* Each fossa floor curves up laterally a little, so no floor is a grid plane. */
    double x = p[0], y = p[1];
    double sb = ph_smoothstep(y, -42, -22), sf = ph_smoothstep(y, 18, 40);
    double cx = 0.002 + 0.001 * sf;
    double zf = -50 + 30 * sb + 46 * sf + cx * x * x;
    double dzy = 30 * ph_smoothstep_d(y, -42, -22) + (46 + 0.001 * x * x) * ph_smoothstep_d(y, 18, 40);
    double dzx = 2 * cx * x;
    return (zf - p[2]) / sqrt(1 + dzx * dzx + dzy * dzy);
}

static double supratentorial(const double q[3]) { return ph_max(ph_oell_sd(&k_cavity_ell, q), cranial_floor(q)); }

double ph_cavity(const double p[3])
{
    double q[3];
    fold(p, q);
    return ph_smin(supratentorial(q), ph_oell_sd(&k_cerebellum, q) - PH_CSF_MM, 8);
}

double ph_cerebellum(const double p[3])
{
    double q[3];
    fold(p, q);
    return ph_oell_sd(&k_cerebellum, q);
}

double ph_ventricles(const double p[3])
{
    double q[3];
    fold(p, q);
    q[2] += VENTRICLE_BEND * ph_sq(q[1] - k_ventricle.c[1]);
    return ph_oell_sd(&k_ventricle, q);
}

double ph_brainstem(const double p[3]) { return ph_caps_sd(&k_brainstem, p); }

double ph_cerebrum(const double p[3])
{
    double q[3];
    fold(p, q);
    double h = ph_max(supratentorial(q) + PH_CSF_MM, PH_CSF_MM - ph_oell_sd(&k_cerebellum, q));
    /* Longitudinal fissure, down to the corpus callosum and through at the poles; its walls
     * undulate (2 +- 1.4 mm from the midline) so that they are nowhere a grid plane: a flat
     * wall would be sampled differently by each voxel size. */
    double zcc = 50 - 70 * ph_smoothstep(fabs(q[1] + 5), 30, 70);
    double w = 2.0 + 1.4 * sin(0.11 * q[1]) * cos(0.09 * q[2]);
    double wy = 0.154 * cos(0.11 * q[1]) * cos(0.09 * q[2]), wz = -0.126 * sin(0.11 * q[1]) * sin(0.09 * q[2]);
    double slit = ph_max((q[0] - w) / sqrt(1 + wy * wy + wz * wz), zcc - q[2]);
    return ph_max(h, -slit);
}

double ph_grey_mm(const double p[3])
{
    /* 2-4 mm, corrugated so the grey/white boundary is not a parallel copy of the surface. */
    return 3.0 + sin(0.21 * fabs(p[0]) + 1.0) * sin(0.19 * p[1]) * sin(0.23 * p[2] + 0.5);
}

double ph_eye(const double p[3])
{
    double q[3];
    fold(p, q);
    return ph_oell_sd(&k_eye, q);
}

double ph_facebone(const double p[3]) { return ph_min(ph_rbox_sd(&k_facebone, p), ph_rbox_sd(&k_ethmoid, p)); }

double ph_sinus(const double p[3])
{
    double q[3];
    fold(p, q);
    return ph_min(ph_oell_sd(&k_sinus_maxillary, q), ph_oell_sd(&k_sinus_nasal, q));
}

double ph_tongue(const double p[3]) { return ph_oell_sd(&k_tongue, p); }

static double caps_chain(const ph_caps *c, int n, const double q[3])
{
    double d = FAR;
    for (int i = 0; i < n; i++) d = ph_min(d, ph_caps_sd(&c[i], q));
    return d;
}

double ph_jaw(const double p[3])
{
    double q[3];
    fold(p, q);
    return caps_chain(k_jaw, 4, q);
}

/* ---- neck and chest -------------------------------------------------------------------------- */
double ph_trachea(const double p[3])
{
    double q[3];
    fold(p, q);
    return ph_min(caps_chain(k_trachea, 2, q), ph_caps_sd(&k_bronchus, q));
}

double ph_aorta(const double p[3]) { return caps_chain(k_aorta, 4, p); }
double ph_cava(const double p[3]) { return ph_caps_sd(&k_cava, p); }

double ph_lung(const double p[3])
{
    double q[3];
    fold(p, q);
    return ph_oell_sd(&k_lung, q);
}

double ph_spine(const double p[3])
{
    double q[3];
    fold(p, q);
    return caps_chain(k_spine, 4, q);
}

double ph_scapula(const double p[3])
{
    double q[3];
    fold(p, q);
    double dx = q[0] - k_scapula_plate.c[0], dy = q[1] - k_scapula_plate.c[1];
    double c = cos(SCAPULA_TILT), s = sin(SCAPULA_TILT);
    double u[3] = {k_scapula_plate.c[0] + c * dx + s * dy, k_scapula_plate.c[1] - s * dx + c * dy, q[2]};
    return ph_min(ph_oell_sd(&k_scapula_plate, u), caps_chain(k_scapula_spine, 2, q));
}

double ph_humerus(const double p[3])
{
    double q[3];
    fold(p, q);
    return ph_min(ph_oell_sd(&k_humerus_head, q), ph_caps_sd(&k_humerus_shaft, q));
}

void ph_acromion_top(double xyz[3])
{
    const ph_caps *a = &k_scapula_spine[1];
    xyz[0] = a->b[0];
    xyz[1] = a->b[1];
    xyz[2] = a->b[2] + a->rb;
}

/* ---- bounds ---------------------------------------------------------------------------------- */
static void chain_box(const ph_caps *c, int n, double lo[3], double hi[3])
{
    for (int i = 0; i < n; i++) ph_caps_box(&c[i], lo, hi);
}

void ph_struct_bounds(ph_struct s, ph_bounds *b)
{
    double *lo = b->lo, *hi = b->hi, margin = 1;
    for (int i = 0; i < 3; i++) lo[i] = FAR, hi[i] = -FAR;
    b->paired = 1;
    switch (s) {
    case PH_HEAD:
        ph_oell_box(&k_cavity_ell, lo, hi), ph_oell_box(&k_cerebellum, lo, hi);
        margin = SCALP_OVER_CEREBELLUM + 40;
        break;
    case PH_FACE: ph_rbox_box(&k_face, lo, hi), margin = 40; break;
    case PH_NOSE: ph_oell_box(&k_nose, lo, hi), margin = 40; break;
    case PH_NECK: ph_caps_box(&k_neck, lo, hi), margin = 40; break;
    case PH_TORSO: ph_rbox_box(&k_torso, lo, hi), margin = 40; break;
    case PH_SHOULDER: ph_caps_box(&k_shoulder, lo, hi), margin = 40; break;
    case PH_ARM: ph_caps_box(&k_arm, lo, hi), margin = 40; break;
    case PH_SINUS: ph_oell_box(&k_sinus_maxillary, lo, hi), ph_oell_box(&k_sinus_nasal, lo, hi); break;
    case PH_EYE: ph_oell_box(&k_eye, lo, hi); break;
    case PH_CRANIUM:
        ph_oell_box(&k_cavity_ell, lo, hi), ph_oell_box(&k_cerebellum, lo, hi);
        margin = PH_CSF_MM + PH_SKULL_MM + 12;
        break;
    case PH_FACEBONE: ph_rbox_box(&k_facebone, lo, hi), ph_rbox_box(&k_ethmoid, lo, hi); break;
    case PH_TONGUE: ph_oell_box(&k_tongue, lo, hi); break;
    case PH_JAW: chain_box(k_jaw, 4, lo, hi); break;
    case PH_TRACHEA: chain_box(k_trachea, 2, lo, hi), ph_caps_box(&k_bronchus, lo, hi); break;
    case PH_AORTA: chain_box(k_aorta, 4, lo, hi), b->paired = 0; break;
    case PH_CAVA: ph_caps_box(&k_cava, lo, hi), b->paired = 0; break;
    case PH_LUNG: ph_oell_box(&k_lung, lo, hi); break;
    case PH_SPINE: chain_box(k_spine, 4, lo, hi); break;
    case PH_SCAPULA: {
        double r = k_scapula_plate.rp[0]; /* rotated plate: bound by its largest semi-axis */
        double c[3] = {k_scapula_plate.c[0], k_scapula_plate.c[1], k_scapula_plate.c[2]};
        ph_box_grow(lo, hi, c, r);
        lo[2] = ph_min(lo[2], c[2] - k_scapula_plate.rp[2]), hi[2] = ph_max(hi[2], c[2] + k_scapula_plate.rp[2]);
        chain_box(k_scapula_spine, 2, lo, hi);
        break;
    }
    case PH_HUMERUS: ph_oell_box(&k_humerus_head, lo, hi), ph_caps_box(&k_humerus_shaft, lo, hi); break;
    default: break;
    }
    for (int i = 0; i < 3; i++) lo[i] -= margin, hi[i] += margin;
    if (b->paired && lo[0] < 0) lo[0] = 0;
}

void ph_body_box(double lo[3], double hi[3])
{
    /* Tight box of the skin: the parts' boxes (no blending margin), grown by the blend reach,
     * cut by the bowl below. */
    for (int i = 0; i < 3; i++) lo[i] = FAR, hi[i] = -FAR;
    ph_oell_box(&k_cavity_ell, lo, hi);
    double clo[3] = {FAR, FAR, FAR}, chi[3] = {-FAR, -FAR, -FAR};
    ph_oell_box(&k_cerebellum, clo, chi);
    for (int i = 0; i < 3; i++) {
        lo[i] -= SCALP_OVER_CAVITY, hi[i] += SCALP_OVER_CAVITY;
        lo[i] = ph_min(lo[i], clo[i] - SCALP_OVER_CEREBELLUM), hi[i] = ph_max(hi[i], chi[i] + SCALP_OVER_CEREBELLUM);
    }
    ph_rbox_box(&k_face, lo, hi);
    ph_oell_box(&k_nose, lo, hi);
    ph_caps_box(&k_neck, lo, hi);
    ph_rbox_box(&k_torso, lo, hi);
    ph_caps_box(&k_shoulder, lo, hi);
    ph_caps_box(&k_arm, lo, hi);
    double xmax = ph_max(-lo[0], hi[0]);
    lo[0] = -xmax, hi[0] = xmax;
    for (int i = 0; i < 3; i++) lo[i] -= 8, hi[i] += 8; /* smooth unions bulge a few mm */
    lo[2] = ph_max(lo[2], BOWL_Z - 8);
}
