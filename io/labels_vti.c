/* VTK XML ImageData (.vti) label maps for ParaView: RAS mm, Origin = centre of voxel 0, one point
 * per voxel centre, UInt16 PointData "labels" (and "regions"), raw appended binary with UInt64
 * block headers (VTK file format version 1.0); the tissue table goes to BASE.tissues.tsv. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_labels_io.h"
#include "vp_labels_simple.h"
#include "vp_outset.h"

vp_status vp_vti_write_labels(const char *path, const vp_labels *v)
{
    const vp_grid *g = &v->grid;
    uint64_t bytes = (uint64_t)vp_grid_count(g) * sizeof(uint16_t);
    const uint16_t probe = 1;
    int big = *(const unsigned char *)&probe == 0;
    vp_outset set;
    vp_outset_init(&set);
    vp_atomic *a, *t;
    char tsv[4200];
    size_t len = strlen(path);
    snprintf(tsv, sizeof tsv, "%.*s.tissues.tsv", (int)(len > 4 ? len - 4 : len), path);
    vp_status s = vp_outset_add(&set, path, 1, &a);
    if (!s) s = vp_outset_add(&set, tsv, 1, &t);
    if (s) {
        vp_outset_abort(&set);
        return s;
    }
    /* VTK XML has no place for the tissue table: it goes beside, as for MetaImage. */
    vp_tissue_table_print_tsv(t->fp, &v->tissues);
    FILE *fp = a->fp;
    fprintf(fp,
            "<?xml version=\"1.0\"?>\n"
            "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\">\n"
            "  <!-- voxphantom label map: RAS+ mm, points at voxel centres -->\n"
            "  <ImageData WholeExtent=\"0 %d 0 %d 0 %d\" Origin=\"%.17g %.17g %.17g\" Spacing=\"%.17g %.17g %.17g\">\n"
            "    <Piece Extent=\"0 %d 0 %d 0 %d\">\n"
            "      <PointData Scalars=\"labels\">\n"
            "        <DataArray type=\"UInt16\" Name=\"labels\" format=\"appended\" offset=\"0\"/>\n",
            big ? "BigEndian" : "LittleEndian", g->nx - 1, g->ny - 1, g->nz - 1, g->origin_mm[0], g->origin_mm[1],
            g->origin_mm[2], g->spacing_mm[0], g->spacing_mm[1], g->spacing_mm[2], g->nx - 1, g->ny - 1, g->nz - 1);
    if (v->regions)
        fprintf(fp, "        <DataArray type=\"UInt16\" Name=\"regions\" format=\"appended\" offset=\"%llu\"/>\n",
                (unsigned long long)(bytes + 8));
    fprintf(fp, "      </PointData>\n      <CellData>\n      </CellData>\n    </Piece>\n  </ImageData>\n"
                "  <AppendedData encoding=\"raw\">\n   _");
    fwrite(&bytes, sizeof bytes, 1, fp);
    fwrite(v->labels, 1, (size_t)bytes, fp);
    if (v->regions) {
        fwrite(&bytes, sizeof bytes, 1, fp);
        fwrite(v->regions, 1, (size_t)bytes, fp);
    }
    fprintf(fp, "\n  </AppendedData>\n</VTKFile>\n");
    return vp_outset_commit(&set);
}
