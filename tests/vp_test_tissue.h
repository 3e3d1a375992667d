/* A tissue row for the C tests that build their own tissue tables (id, name, conductivity). */
#ifndef VP_TEST_TISSUE_H
#define VP_TEST_TISSUE_H

#include <stdio.h>
#include <string.h>

#include "vp_test.h"
#include "vp_tissue.h"

static inline void vp_test_add_tissue(vp_tissue_table *t, uint16_t id, const char *name, double sigma)
{
    vp_tissue r;
    memset(&r, 0, sizeof r);
    r.id = id;
    snprintf(r.name, sizeof r.name, "%s", name);
    r.sigma = sigma;
    VP_CHECK_OK(vp_tissue_table_add(t, &r));
}

#endif
