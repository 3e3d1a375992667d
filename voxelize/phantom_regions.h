/* Parcellation of the head phantom's cortex into the sub-regions of the study's Fig. 5.2. */
#ifndef VP_PHANTOM_REGIONS_H
#define VP_PHANTOM_REGIONS_H

#include "vp_tissue.h"

/* Region id (VP_REGION_*) of a cortex point p (RAS mm). */
uint16_t ph_cortex_region(const double p[3]);
/* Fills the region table (names frontal, parietal, occipital, temporal, motor, somatosensory). */
vp_status ph_region_table(vp_tissue_table *t);

#endif
