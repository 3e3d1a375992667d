/* openEMS export: a CSXCAD model (XML) whose FDTD mesh lines are the voxel faces, with the
 * tissues as a DiscMaterial (HDF5 file v2 as CSXCAD's CSPropDiscMaterial::ReadHDF5 reads it) or
 * as one Material per tissue built from merged voxel boxes (readable by every openEMS). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_h5_write.h"

/* Mesh line n of axis a in mm: the faces of the voxels (centres at origin + i*spacing). */
static double line_mm(const vp_grid *g, int a, int n)
{
    return g->origin_mm[a] + (n - 0.5) * g->spacing_mm[a];
}

static void xml_escape(FILE *fp, const char *s)
{
    for (; *s; s++) {
        if (*s == '&') fputs("&amp;", fp);
        else if (*s == '<') fputs("&lt;", fp);
        else if (*s == '>') fputs("&gt;", fp);
        else if (*s == '"') fputs("&quot;", fp);
        else fputc(*s, fp);
    }
}

static void write_lines(FILE *fp, const vp_grid *g, int a, const char *tag)
{
    int n = a == 0 ? g->nx : a == 1 ? g->ny : g->nz;
    fprintf(fp, "      <%s>", tag);
    for (int i = 0; i <= n; i++) fprintf(fp, "%s%.10g", i ? "," : "", line_mm(g, a, i));
    fprintf(fp, "</%s>\n", tag);
}

static void write_box(FILE *fp, const vp_grid *g, const int lo[3], const int hi[3], int priority)
{
    fprintf(fp, "          <Box Priority=\"%d\"><P1 X=\"%.10g\" Y=\"%.10g\" Z=\"%.10g\"/>"
                "<P2 X=\"%.10g\" Y=\"%.10g\" Z=\"%.10g\"/></Box>\n",
            priority, line_mm(g, 0, lo[0]), line_mm(g, 1, lo[1]), line_mm(g, 2, lo[2]), line_mm(g, 0, hi[0]),
            line_mm(g, 1, hi[1]), line_mm(g, 2, hi[2]));
}

/* Painter's order of the material indices: larger bounding boxes first (outer tissues: skin,
 * fat, muscle, ...), ties by index. A tissue's boxes may run through the voxels of every tissue
 * painted after it, which overwrite them by their higher Priority, so shells and tissues with
 * holes need far fewer boxes (the 4 mm head: 9,191 instead of 14,601 disjoint ones). */
static void paint_order(const vp_grid *g, const uint8_t *idx, int n, int *rank)
{
    int lo[256][3], hi[256][3], order[256];
    double vol[256];
    for (int t = 0; t < n; t++) lo[t][0] = lo[t][1] = lo[t][2] = INT32_MAX, hi[t][0] = hi[t][1] = hi[t][2] = -1;
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) {
                int t = idx[vp_grid_index(g, i, j, k)], c[3] = {i, j, k};
                for (int a = 0; a < 3; a++) {
                    if (c[a] < lo[t][a]) lo[t][a] = c[a];
                    if (c[a] > hi[t][a]) hi[t][a] = c[a];
                }
            }
    for (int t = 0; t < n; t++) {
        vol[t] = hi[t][0] < 0 ? 0 : 1;
        for (int a = 0; a < 3 && vol[t] > 0; a++) vol[t] *= hi[t][a] - lo[t][a] + 1;
        order[t] = t;
    }
    for (int a = 2; a < n; a++) /* insertion sort of 1..n-1 by volume, descending */
        for (int b = a; b > 1 && vol[order[b]] > vol[order[b - 1]]; b--) {
            int x = order[b];
            order[b] = order[b - 1], order[b - 1] = x;
        }
    rank[0] = 0;
    for (int r = 1; r < n; r++) rank[order[r]] = r;
}

/* Greedy cover of each tissue by boxes, in painter's order: from each of its voxels not yet
 * covered grow a run along x, then the run's rectangle along y, then the rectangle along z, over
 * voxels of this tissue or of tissues painted later (never air or earlier tissues). Writes one
 * <Material> per index with its boxes, Priority 10 + its rank. */
static vp_status write_boxes(FILE *fp, const vp_grid *g, const uint8_t *idx, const vp_export_materials *m)
{
    size_t n = vp_grid_count(g);
    uint8_t *done = calloc(n ? n : 1, 1); /* the index whose boxes covered the voxel last */
    if (!done) return vp_error_set(VP_ERR_MEM, "out of memory (%zu voxels)", n);
    int rank[256];
    paint_order(g, idx, m->n, rank);
    for (int r = 1; r < m->n; r++) {
        int t = 1;
        while (rank[t] != r) t++;
        fprintf(fp, "      <Material ID=\"%d\" Name=\"", t);
        xml_escape(fp, m->row[t]->name);
        fprintf(fp, "\">\n        <Property Epsilon=\"%.9g\" Kappa=\"%.9g\" Mue=\"1\" Sigma=\"0\"/>\n"
                    "        <Primitives>\n",
                m->eps_r[t], m->sigma[t]);
        for (int k = 0; k < g->nz; k++)
            for (int j = 0; j < g->ny; j++)
                for (int i = 0; i < g->nx; i++) {
                    size_t p = vp_grid_index(g, i, j, k);
                    if (idx[p] != t || done[p] == t) continue;
#define FREE(ii, jj, kk) (idx[vp_grid_index(g, ii, jj, kk)] && rank[idx[vp_grid_index(g, ii, jj, kk)]] >= r && \
                          done[vp_grid_index(g, ii, jj, kk)] != t)
                    int i1 = i + 1, j1 = j + 1, k1 = k + 1;
                    while (i1 < g->nx && FREE(i1, j, k)) i1++;
                    for (int ok = 1; ok && j1 < g->ny;) {
                        for (int a = i; a < i1 && ok; a++) ok = FREE(a, j1, k);
                        if (ok) j1++;
                    }
                    for (int ok = 1; ok && k1 < g->nz;) {
                        for (int b = j; b < j1 && ok; b++)
                            for (int a = i; a < i1 && ok; a++) ok = FREE(a, b, k1);
                        if (ok) k1++;
                    }
#undef FREE
                    for (int c = k; c < k1; c++)
                        for (int b = j; b < j1; b++) memset(done + vp_grid_index(g, i, b, c), t, (size_t)(i1 - i));
                    write_box(fp, g, (int[3]){i, j, k}, (int[3]){i1, j1, k1}, 10 + r);
                }
        fprintf(fp, "        </Primitives>\n      </Material>\n");
    }
    free(done);
    return VP_OK;
}

static vp_status write_h5(const char *tmp, const char *shown, const vp_labels *v, const vp_export_materials *m,
                          const uint8_t *idx)
{
    const vp_grid *g = &v->grid;
    hid_t f;
    vp_status s = vp_h5_create(tmp, shown, &f);
    if (s) return s;
    double version = 2.0;
    s = vp_h5_attr(f, "Version", H5T_NATIVE_DOUBLE, 0, &version, shown);
    /* CSXCAD indexes cells x fastest: pos = x + y*nx + z*nx*ny, i.e. C-order dims (nz, ny, nx). */
    hsize_t dims[3] = {(hsize_t)g->nz, (hsize_t)g->ny, (hsize_t)g->nx};
    hid_t d = -1;
    if (!s) s = vp_h5_dataset(f, "/DiscData", H5T_NATIVE_UINT8, 3, dims, idx, 1, shown, &d);
    float *attr = malloc((size_t)m->n * sizeof *attr);
    if (!s && !attr) s = vp_error_set(VP_ERR_MEM, "out of memory");
    if (!s) {
        int32_t db = m->n;
        s = vp_h5_attr(d, "DB_Size", H5T_NATIVE_INT32, 0, &db, shown);
        const char *names[5] = {"epsR", "kappa", "mueR", "sigma", "density"};
        for (int a = 0; a < 5 && !s; a++) {
            for (int t = 0; t < m->n; t++)
                attr[t] = a == 0 ? (float)m->eps_r[t] : a == 1 ? (float)m->sigma[t] : a == 2 ? 1.0f : a == 3 ? 0.0f
                          /* density: voxphantom has no tissue densities; nominal water for SAR */
                          : (t ? 1000.0f : 0.0f);
            s = vp_h5_attr(d, names[a], H5T_NATIVE_FLOAT, (hsize_t)m->n, attr, shown);
        }
    }
    if (!s) {
        size_t len = 0;
        for (int t = 0; t < m->n; t++) len += strlen(t ? m->row[t]->name : "outside") + 1;
        char *names = malloc(len + 1);
        if (!names) s = vp_error_set(VP_ERR_MEM, "out of memory");
        else {
            names[0] = '\0';
            for (int t = 0; t < m->n; t++) {
                if (t) strcat(names, ",");
                strcat(names, t ? m->row[t]->name : "outside");
            }
            s = vp_h5_attr_string(d, "Name", names, shown);
            free(names);
        }
    }
    if (d >= 0) H5Dclose(d);
    for (int a = 0; a < 3 && !s; a++) {
        int n = a == 0 ? g->nx : a == 1 ? g->ny : g->nz;
        double *lines = malloc((size_t)(n + 1) * sizeof *lines);
        if (!lines) {
            s = vp_error_set(VP_ERR_MEM, "out of memory");
            break;
        }
        for (int i = 0; i <= n; i++) lines[i] = line_mm(g, a, i);
        hsize_t len = (hsize_t)(n + 1);
        const char *path[3] = {"/mesh/x", "/mesh/y", "/mesh/z"};
        s = vp_h5_dataset(f, path[a], H5T_NATIVE_DOUBLE, 1, &len, lines, 0, shown, NULL);
        free(lines);
    }
    free(attr);
    vp_status c = vp_h5_close(f, shown);
    return s ? s : c;
}

/* The whole model: FDTD settings, the tissues (a DiscMaterial reading h5_name, or boxes when
 * h5_name is NULL) and the mesh lines. */
static vp_status write_model(FILE *fp, const vp_grid *g, const uint8_t *idx, const vp_export_materials *m, double f,
                             const char *h5_name)
{
    vp_status s = VP_OK;
    fprintf(fp, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                "<!-- voxphantom phantom for openEMS: %d x %d x %d voxels of %g x %g x %g mm, tissue properties of\n"
                "     Gabriel et al. 1996 at %.9g Hz. Lengths in mm (DeltaUnit 1e-3); mesh lines are the voxel faces,\n"
                "     one FDTD cell per voxel. Add excitation, probes and boundaries for your study. -->\n"
                "<openEMS>\n"
                "  <FDTD NumberOfTimesteps=\"10000\" endCriteria=\"1e-5\" f_max=\"%.9g\">\n"
                "    <Excitation Type=\"0\" f0=\"%.9g\" fc=\"%.9g\"/>\n"
                "    <BoundaryCond xmin=\"2\" xmax=\"2\" ymin=\"2\" ymax=\"2\" zmin=\"2\" zmax=\"2\"/>\n"
                "  </FDTD>\n"
                "  <ContinuousStructure CoordSystem=\"0\">\n"
                "    <Properties>\n",
            g->nx, g->ny, g->nz, g->spacing_mm[0], g->spacing_mm[1], g->spacing_mm[2], f, 2 * f, f, f / 2);
    if (!h5_name) {
        s = write_boxes(fp, g, idx, m);
    } else {
        /* Debian's openEMS 0.0.35 (CSXCAD 0.6.2) reads the file attributes from this element. */
        fprintf(fp, "      <DiscMaterial ID=\"0\" Name=\"voxphantom\" File=\"");
        xml_escape(fp, h5_name);
        fprintf(fp, "\" Type=\"0\" UseDBBackground=\"1\" Scale=\"1\">\n"
                    "        <Property Epsilon=\"1\" Kappa=\"0\" Mue=\"1\" Sigma=\"0\"/>\n"
                    "        <Primitives>\n");
        write_box(fp, g, (int[3]){0, 0, 0}, (int[3]){g->nx, g->ny, g->nz}, 10);
        fprintf(fp, "        </Primitives>\n      </DiscMaterial>\n");
    }
    fprintf(fp, "    </Properties>\n    <RectilinearGrid DeltaUnit=\"0.001\" CoordSystem=\"0\">\n");
    write_lines(fp, g, 0, "XLines");
    write_lines(fp, g, 1, "YLines");
    write_lines(fp, g, 2, "ZLines");
    fprintf(fp, "    </RectilinearGrid>\n  </ContinuousStructure>\n</openEMS>\n");
    return s;
}

/* Default: OUT.xml + OUT.h5 (DiscMaterial, for an openEMS whose CSXCAD reads it) and
 * OUT_boxes.xml (boxes, which every openEMS reads, Debian 12's included); --boxes: OUT.xml alone,
 * boxes. */
vp_status vp_export_openems(const vp_labels *v, const vp_export_materials *m, const vp_export_options *o,
                            const char *base, vp_outset *os)
{
    const vp_grid *g = &v->grid;
    uint8_t *idx;
    vp_status s = vp_export_index_volume(v, m, &idx);
    if (s) return s;
    char xml_path[4096], h5_path[4096], boxes_path[4096];
    snprintf(xml_path, sizeof xml_path, "%s.xml", base);
    snprintf(h5_path, sizeof h5_path, "%s.h5", base);
    snprintf(boxes_path, sizeof boxes_path, "%s_boxes.xml", base);
    const char *h5_name = strrchr(h5_path, '/') ? strrchr(h5_path, '/') + 1 : h5_path;
    vp_atomic *h5 = NULL, *xml = NULL, *boxes = NULL;
    if (!o->openems_boxes) {
        s = vp_outset_add(os, h5_path, 0, &h5);
        if (!s) s = write_h5(h5->tmp, h5_path, v, m, idx);
        if (!s) s = vp_outset_add(os, boxes_path, 1, &boxes);
        if (!s) s = write_model(boxes->fp, g, idx, m, o->freq_hz, NULL);
    }
    if (!s) s = vp_outset_add(os, xml_path, 1, &xml);
    if (!s) s = write_model(xml->fp, g, idx, m, o->freq_hz, o->openems_boxes ? NULL : h5_name);
    free(idx);
    return s;
}
