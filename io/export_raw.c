/* Raw uint8 voxel phantoms: the Virtual Population (IT'IS) style (OUT.raw + OUT.txt listing
 * "index R G B name" with colours in 0..1, the grid extent and the spatial steps in metres, as
 * gprMax's user_libs reader parses it) and the NICT style (headerless OUT.raw + a text sidecar). */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "export_writers.h"

static vp_status write_raw(const vp_labels *v, const vp_export_materials *m, const char *path, vp_outset *os)
{
    uint8_t *idx;
    vp_status s = vp_export_index_volume(v, m, &idx);
    if (s) return s;
    vp_atomic *a;
    s = vp_outset_add(os, path, 1, &a);
    size_t n = vp_grid_count(&v->grid);
    if (!s && fwrite(idx, 1, n, a->fp) != n) s = vp_error_set(VP_ERR_IO, "%s: write failed", path);
    free(idx);
    return s;
}

/* BASE.raw (the voxels) and an open BASE.txt sidecar, the two files both raw formats write;
 * raw receives the .raw path (4096 bytes). */
static vp_status write_raw_and_sidecar(const vp_labels *v, const vp_export_materials *m, const char *base,
                                       vp_outset *os, char raw[4096], vp_atomic **sidecar)
{
    char txt[4096];
    snprintf(raw, 4096, "%s.raw", base);
    snprintf(txt, sizeof txt, "%s.txt", base);
    vp_status s = write_raw(v, m, raw, os);
    if (!s) s = vp_outset_add(os, txt, 1, sidecar);
    return s;
}

/* Virtual Population names are [A-Za-z0-9_/]. */
static void write_vpop_name(FILE *fp, const char *s)
{
    for (; *s; s++) fputc(isalnum((unsigned char)*s) || *s == '_' || *s == '/' ? *s : '_', fp);
}

vp_status vp_export_vpop(const vp_labels *v, const vp_export_materials *m, const char *base, vp_outset *os)
{
    const vp_grid *g = &v->grid;
    char raw[4096];
    vp_atomic *a;
    vp_status s = write_raw_and_sidecar(v, m, base, os, raw, &a);
    if (s) return s;
    for (int t = 1; t < m->n; t++) {
        const vp_tissue *r = m->row[t];
        fprintf(a->fp, "%d\t%.6f\t%.6f\t%.6f\t", t, r->rgb[0] / 255.0, r->rgb[1] / 255.0, r->rgb[2] / 255.0);
        write_vpop_name(a->fp, r->name);
        fputc('\n', a->fp);
    }
    fprintf(a->fp, "\nGrid extent (number of cells)\nnx\t%d\nny\t%d\nnz\t%d\n", g->nx, g->ny, g->nz);
    fprintf(a->fp, "\nSpatial steps [m]\ndx\t%.9g\ndy\t%.9g\ndz\t%.9g\n", g->spacing_mm[0] * 1e-3,
            g->spacing_mm[1] * 1e-3, g->spacing_mm[2] * 1e-3);
    return VP_OK;
}

vp_status vp_export_nict(const vp_labels *v, const vp_export_materials *m, const char *base, vp_outset *os)
{
    const vp_grid *g = &v->grid;
    char raw[4096];
    vp_atomic *a;
    vp_status s = write_raw_and_sidecar(v, m, base, os, raw, &a);
    if (s) return s;
    const char *name = strrchr(raw, '/') ? strrchr(raw, '/') + 1 : raw;
    FILE *fp = a->fp;
    fprintf(fp, "# voxphantom raw voxel phantom (NICT style): %s\n", name);
    fprintf(fp, "data\t%s\ntype\tuint8 (one byte per voxel, no header)\n", name);
    fprintf(fp, "order\tx fastest, then y, then z (x right, y anterior, z superior: RAS+)\n");
    fprintf(fp, "dims\t%d\t%d\t%d\n", g->nx, g->ny, g->nz);
    fprintf(fp, "spacing_mm\t%.9g\t%.9g\t%.9g\n", g->spacing_mm[0], g->spacing_mm[1], g->spacing_mm[2]);
    fprintf(fp, "origin_mm\t%.9g\t%.9g\t%.9g\t(centre of voxel 0,0,0)\n", g->origin_mm[0], g->origin_mm[1],
            g->origin_mm[2]);
    if (m->eps_r) fprintf(fp, "frequency_Hz\t%.9g\t(Gabriel 1996 properties below)\n", m->freq_hz);
    fprintf(fp, "# index\ttissue_id\tname%s\n", m->eps_r ? "\teps_r\tsigma_S_per_m" : "");
    for (int t = 0; t < m->n; t++) {
        fprintf(fp, "%d\t%d\t%s", t, t ? m->row[t]->id : 0, t ? m->row[t]->name : "outside");
        if (m->eps_r) fprintf(fp, "\t%.9g\t%.9g", m->eps_r[t], m->sigma[t]);
        fputc('\n', fp);
    }
    return VP_OK;
}
