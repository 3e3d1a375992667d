/* The continuous anatomy of the procedural head phantom: one signed-distance-like field per
 * structure (negative inside, mm, RAS+, origin midway between the preauricular points), built
 * from the primitives of phantom_sdf.h. Paired structures are evaluated at (|x|, y, z), which
 * makes the phantom exactly mirror-symmetric apart from the great vessels. Each structure has
 * bounds so that a voxel loop can skip what is far away. */
#ifndef VP_PHANTOM_ANATOMY_H
#define VP_PHANTOM_ANATOMY_H

#include <stdint.h>

typedef enum {
    /* parts of the outer body surface */
    PH_HEAD, PH_FACE, PH_NOSE, PH_NECK, PH_TORSO, PH_SHOULDER, PH_ARM,
    /* interior structures */
    PH_SINUS, PH_EYE, PH_CRANIUM, PH_FACEBONE, PH_TONGUE, PH_JAW, PH_TRACHEA, PH_AORTA, PH_CAVA, PH_LUNG,
    PH_SPINE, PH_SCAPULA, PH_HUMERUS,
    PH_N_STRUCT
} ph_struct;

#define PH_N_BODY_PARTS (PH_ARM + 1)
#define PH_ALL_PARTS (~(uint32_t)0)

/* Bounds of a structure, x in |x| for paired ones, widened by the blending margin. */
typedef struct {
    double lo[3], hi[3];
    int paired;
} ph_bounds;

void ph_struct_bounds(ph_struct s, ph_bounds *b);
/* Bounding box of the whole body (mm). */
void ph_body_box(double lo[3], double hi[3]);

/* Outer body surface: parts in `mask` (bit PH_x) take part, the others count as far away.
 * Exact down to -depth; deeper points may return any value below -depth (a shortcut). */
double ph_body(const double p[3], uint32_t mask, double depth);
/* Fat thickness under the 2 mm skin at height z (mm). */
double ph_fat_mm(double z);

/* Interior structures. p is RAS mm; paired structures fold x themselves. */
double ph_sinus(const double p[3]);
double ph_eye(const double p[3]);
double ph_facebone(const double p[3]);
double ph_tongue(const double p[3]);
double ph_jaw(const double p[3]);
double ph_trachea(const double p[3]);
double ph_aorta(const double p[3]);
double ph_cava(const double p[3]);
double ph_lung(const double p[3]);
double ph_spine(const double p[3]);
double ph_scapula(const double p[3]);
double ph_humerus(const double p[3]);

/* Cranium: the intracranial cavity (CSF, brain) and its contents. */
#define PH_CSF_MM 3.0   /* CSF between brain and skull */
#define PH_SKULL_MM 8.0 /* skull = cavity offset outward by this, clipped by the fat (6.5 mm on the vault) */
double ph_cavity(const double p[3]);
double ph_cerebellum(const double p[3]);
double ph_ventricles(const double p[3]);
double ph_brainstem(const double p[3]);
/* Cerebral hemispheres (cavity minus 3 mm of CSF, tentorium above the cerebellum, longitudinal
 * fissure) and the depth of the grey/white boundary below their surface. */
double ph_cerebrum(const double p[3]);
double ph_grey_mm(const double p[3]);

/* Acromion top (x > 0 side) for the shoulder landmarks. */
void ph_acromion_top(double xyz[3]);

#endif
