/* ITK-SNAP label description files and 3D Slicer colour tables (formats as ITK-SNAP's
 * "Label Description File" export and Slicer's vtkMRMLColorTableStorageNode write them). */
#include <stdio.h>
#include <string.h>

#include "vp_label_sidecars.h"

void vp_write_itksnap_labels(FILE *fp, const vp_tissue_table *t)
{
    fprintf(fp, "################################################\n"
                "# ITK-SnAP Label Description File\n"
                "# File format: \n"
                "# IDX   -R-  -G-  -B-  -A--  VIS MSH  LABEL\n"
                "# Fields: \n"
                "#    IDX:   Zero-based index \n"
                "#    -R-:   Red color component (0..255)\n"
                "#    -G-:   Green color component (0..255)\n"
                "#    -B-:   Blue color component (0..255)\n"
                "#    -A-:   Label transparency (0.00 .. 1.00)\n"
                "#    VIS:   Label visibility (0 or 1)\n"
                "#    IDX:   Label mesh visibility (0 or 1)\n"
                "#  LABEL:   Label description \n"
                "# Written by voxphantom\n"
                "################################################\n");
    fprintf(fp, "%5d %5d %4d %4d %8g %2d %2d    \"%s\"\n", 0, 0, 0, 0, 0.0, 0, 0, "Clear Label");
    for (int i = 0; i < t->n; i++) {
        const vp_tissue *r = &t->rows[i];
        char name[VP_NAME_MAX];
        snprintf(name, sizeof name, "%s", r->name);
        for (char *c = name; *c; c++)
            if (*c == '"') *c = '\'';
        fprintf(fp, "%5u %5u %4u %4u %8g %2d %2d    \"%s\"\n", (unsigned)r->id, r->rgb[0], r->rgb[1], r->rgb[2], 1.0,
                1, 1, name);
    }
}

void vp_write_slicer_ctbl(FILE *fp, const vp_tissue_table *t)
{
    fprintf(fp, "# Color table file written by voxphantom\n# %d values\n", t->n + 1);
    fprintf(fp, "0 Background 0 0 0 0\n");
    for (int i = 0; i < t->n; i++) {
        const vp_tissue *r = &t->rows[i];
        char name[VP_NAME_MAX];
        snprintf(name, sizeof name, "%s", r->name);
        for (char *c = name; *c; c++)
            if (*c == ' ' || *c == '\t') *c = '_';
        fprintf(fp, "%u %s %u %u %u 255\n", (unsigned)r->id, name, r->rgb[0], r->rgb[1], r->rgb[2]);
    }
}

vp_status vp_label_sidecars_add(vp_outset *o, const char *base, const vp_tissue_table *t)
{
    char path[4096];
    vp_atomic *a;
    snprintf(path, sizeof path, "%s.label.txt", base);
    vp_status s = vp_outset_add(o, path, 1, &a);
    if (s) return s;
    vp_write_itksnap_labels(a->fp, t);
    snprintf(path, sizeof path, "%s.ctbl", base);
    if ((s = vp_outset_add(o, path, 1, &a))) return s;
    vp_write_slicer_ctbl(a->fp, t);
    return VP_OK;
}
