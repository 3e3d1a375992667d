/* Cortex parcellation of the head phantom (study Fig. 5.2): the lateral (Sylvian) fissure bounds
 * the temporal lobe from above, a parieto-occipital plane bounds the occipital lobe, and the
 * central sulcus, running from just behind the vertex down and forwards to the Sylvian fissure,
 * separates the precentral strip (primary motor cortex, in front) from the postcentral strip
 * (somatosensory cortex, behind); the rest is frontal in front and parietal behind. Both
 * hemispheres share the regions. Planes in phantom coordinates (mm, origin between the ears). */
#include "phantom_regions.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "vp_phantom.h"

#define STRIP_MM 14.0 /* width of the pre- and postcentral gyri */

/* y of the central sulcus at height z: 12 mm behind the ear plane at the top of the brain
 * (z = 88), drifting forwards by a quarter of the descent. */
static double central_sulcus_y(double z) { return -12 + 0.25 * (88 - z); }
static double sylvian_z(double y) { return 14 + 0.2 * y; }
static double occipital_y(double z) { return -55 - 0.2 * (z - 28); }

uint16_t ph_cortex_region(const double p[3])
{
    double y = p[1], z = p[2];
    if (y < occipital_y(z)) return VP_REGION_OCCIPITAL;
    if (z < sylvian_z(y) && fabs(p[0]) > 18) return VP_REGION_TEMPORAL;
    double s = y - central_sulcus_y(z);
    if (s >= STRIP_MM) return VP_REGION_FRONTAL;
    if (s >= 0) return VP_REGION_MOTOR;
    if (s >= -STRIP_MM) return VP_REGION_SOMATOSENSORY;
    return VP_REGION_PARIETAL;
}

vp_status ph_region_table(vp_tissue_table *t)
{
    static const struct {
        const char *name;
        uint8_t rgb[3];
    } rows[6] = {{"frontal", {230, 120, 90}}, {"parietal", {120, 190, 110}}, {"occipital", {110, 140, 220}},
                 {"temporal", {230, 200, 80}}, {"motor", {220, 60, 160}},     {"somatosensory", {60, 200, 200}}};
    vp_tissue_table_init(t);
    for (int i = 0; i < 6; i++) {
        vp_tissue r;
        memset(&r, 0, sizeof r);
        r.id = (uint16_t)(VP_REGION_FRONTAL + i);
        snprintf(r.name, sizeof r.name, "%s", rows[i].name);
        memcpy(r.rgb, rows[i].rgb, 3);
        vp_status s = vp_tissue_table_add(t, &r);
        if (s) return s;
    }
    return VP_OK;
}
