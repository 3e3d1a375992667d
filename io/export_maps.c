/* Per-voxel eps_r and sigma (S/m) float maps beside an exported label image: NIfTI through
 * io/vp_fields_io.h, MetaImage (as the label .mha: LPS, i and j reversed) and VTK XML
 * ImageData (RAS, points at voxel centres, raw appended data) written here. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "export_writers.h"
#include "vp_fields_io.h"

/* The label .mha convention of io/labels_mha.c: i and j stored reversed, identity direction,
 * Offset = LPS position of our voxel (nx-1, ny-1, 0), so VTK (Offset only), ITK and Slicer agree. */
static vp_status write_mha(FILE *fp, const vp_grid *g, const float *data, const char *path)
{
    double ras[3];
    vp_grid_to_world(g, g->nx - 1, g->ny - 1, 0, ras);
    fprintf(fp, "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
                "CompressedData = False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\n"
                "Offset = %.17g %.17g %.17g\nCenterOfRotation = 0 0 0\nAnatomicalOrientation = RAI\n"
                "ElementSpacing = %.17g %.17g %.17g\nDimSize = %d %d %d\nElementType = MET_FLOAT\n"
                "ElementDataFile = LOCAL\n",
            -ras[0], -ras[1], ras[2], g->spacing_mm[0], g->spacing_mm[1], g->spacing_mm[2], g->nx, g->ny, g->nz);
    float *row = malloc((size_t)g->nx * sizeof *row);
    if (!row) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    vp_status s = VP_OK;
    for (int k = 0; k < g->nz && !s; k++)
        for (int j = g->ny - 1; j >= 0 && !s; j--) {
            for (int i = 0; i < g->nx; i++) row[g->nx - 1 - i] = data[vp_grid_index(g, i, j, k)];
            if (fwrite(row, sizeof *row, (size_t)g->nx, fp) != (size_t)g->nx)
                s = vp_error_set(VP_ERR_IO, "%s: write failed", path);
        }
    free(row);
    return s;
}

static vp_status write_vti(FILE *fp, const vp_grid *g, const float *data, const char *name, const char *path)
{
    fprintf(fp, "<?xml version=\"1.0\"?>\n"
                "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
                "  <ImageData WholeExtent=\"0 %d 0 %d 0 %d\" Origin=\"%.10g %.10g %.10g\" Spacing=\"%.10g %.10g %.10g\""
                " Direction=\"1 0 0 0 1 0 0 0 1\">\n"
                "    <Piece Extent=\"0 %d 0 %d 0 %d\">\n"
                "      <PointData Scalars=\"%s\">\n"
                "        <DataArray type=\"Float32\" Name=\"%s\" format=\"appended\" offset=\"0\"/>\n"
                "      </PointData>\n      <CellData/>\n    </Piece>\n  </ImageData>\n"
                "  <AppendedData encoding=\"raw\">\n   _",
            g->nx - 1, g->ny - 1, g->nz - 1, g->origin_mm[0], g->origin_mm[1], g->origin_mm[2], g->spacing_mm[0],
            g->spacing_mm[1], g->spacing_mm[2], g->nx - 1, g->ny - 1, g->nz - 1, name, name);
    size_t n = vp_grid_count(g);
    uint64_t bytes = (uint64_t)n * sizeof *data;
    if (fwrite(&bytes, sizeof bytes, 1, fp) != 1 || fwrite(data, sizeof *data, n, fp) != n)
        return vp_error_set(VP_ERR_IO, "%s: write failed", path);
    fprintf(fp, "\n  </AppendedData>\n</VTKFile>\n");
    return VP_OK;
}

vp_status vp_export_maps(const vp_labels *v, const vp_export_materials *m, double freq_hz, const char *base,
                         const char *ext, vp_outset *os)
{
    const vp_grid *g = &v->grid;
    size_t n = vp_grid_count(g);
    float *data = malloc(n ? n * sizeof *data : 1);
    if (!data) return vp_error_set(VP_ERR_MEM, "out of memory (%zu voxels)", n);
    vp_status s = VP_OK;
    for (int q = 0; q < 2 && !s; q++) {
        const char *name = q ? "sigma" : "eps_r";
        const double *val = q ? m->sigma : m->eps_r;
        for (size_t i = 0; i < n; i++) data[i] = (float)val[m->index_of_id[v->labels[i]]];
        char path[4096], descr[80];
        snprintf(path, sizeof path, "%s_%s%s", base, name, ext);
        snprintf(descr, sizeof descr, "%s at %.6g Hz (Gabriel 1996)%s", name, freq_hz, q ? ", S/m" : "");
        vp_atomic *a;
        int is_nifti = strstr(ext, ".nii") != NULL;
        if ((s = vp_outset_add(os, path, !is_nifti, &a))) break;
        if (is_nifti) s = vp_nifti_write_scalar(a->tmp, g, data, descr);
        else if (strcmp(ext, ".mha") == 0) s = write_mha(a->fp, g, data, path);
        else s = write_vti(a->fp, g, data, name, path);
    }
    free(data);
    return s;
}
