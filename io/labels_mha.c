/* MetaImage (.mha, one file: text header + zlib-compressed data) label maps. MetaImage world
 * coordinates are LPS (ITK); our RAS x and y run the other way, so the voxels are stored with
 * i and j reversed and the direction matrix stays the identity: ITK, Slicer and VTK (which reads
 * only Offset and ElementSpacing) then all place every voxel at its true LPS position.
 * Reading takes any 3-D scalar integer MetaImage (.mha, or .mhd + data file) with an
 * axis-aligned direction. Reference: the MetaIO documentation (Kitware, "MetaIO: Meta Image"). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include <zlib.h>

#include "vp_label_sidecars.h"
#include "vp_labels_io.h"
#include "vp_labels_simple.h"
#include "vp_log.h"
#include "vp_nifti_common.h"
#include "vp_outset.h"

vp_status vp_mha_write_labels(const char *path, const vp_labels *v)
{
    const vp_grid *g = &v->grid;
    size_t n = vp_grid_count(g);
    uint16_t *flip = malloc(n * sizeof(uint16_t));
    uLongf zlen = compressBound((uLong)(n * sizeof(uint16_t)));
    unsigned char *z = malloc(zlen);
    if (!flip || !z) {
        free(flip), free(z);
        return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    }
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++)
            for (int i = 0; i < g->nx; i++) {
                uint16_t id = v->labels[vp_grid_index(g, i, j, k)];
                flip[vp_grid_index(g, g->nx - 1 - i, g->ny - 1 - j, k)] = id;
            }
    int zr = compress2(z, &zlen, (const Bytef *)flip, (uLong)(n * sizeof(uint16_t)), 6);
    free(flip);
    if (zr != Z_OK) {
        free(z);
        return vp_error_set(VP_ERR_MEM, "%s: zlib compression failed", path);
    }
    /* LPS position of stored voxel 0 = our voxel (nx-1, ny-1, 0). */
    double ras[3];
    vp_grid_to_world(g, g->nx - 1, g->ny - 1, 0, ras);
    const uint16_t probe = 1;
    int msb = *(const unsigned char *)&probe == 0;

    vp_outset set;
    vp_outset_init(&set);
    vp_atomic *a;
    vp_status s = vp_outset_add(&set, path, 1, &a);
    if (!s) {
        fprintf(a->fp,
                "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = %s\n"
                "CompressedData = True\nCompressedDataSize = %lu\n"
                "TransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = %.17g %.17g %.17g\nCenterOfRotation = 0 0 0\n"
                "AnatomicalOrientation = RAI\nElementSpacing = %.17g %.17g %.17g\nDimSize = %d %d %d\n"
                "ElementType = MET_USHORT\nElementDataFile = LOCAL\n",
                msb ? "True" : "False", (unsigned long)zlen, -ras[0], -ras[1], ras[2], g->spacing_mm[0],
                g->spacing_mm[1], g->spacing_mm[2], g->nx, g->ny, g->nz);
        fwrite(z, 1, zlen, a->fp);
        char base[4096];
        size_t len = strlen(path);
        snprintf(base, sizeof base, "%.*s", (int)(len - 4), path);
        s = vp_label_sidecars_add(&set, base, &v->tissues);
        char tsv[4200];
        snprintf(tsv, sizeof tsv, "%s.tissues.tsv", base);
        if (!s) s = vp_outset_add(&set, tsv, 1, &a);
        if (!s) vp_tissue_table_print_tsv(a->fp, &v->tissues);
    }
    if (!s && v->regions) vp_log_warn("%s: MetaImage holds one layer; the regions are not written", path);
    free(z);
    if (s) {
        vp_outset_abort(&set);
        return s;
    }
    return vp_outset_commit(&set);
}

typedef struct {
    int ndims, dims[3], has_dims, msb, compressed, channels;
    double spacing[3], offset[3], dir[9];
    char type[32], datafile[1024];
    long header_bytes;
} mha_header;

static int parse_doubles(const char *s, double *out, int n)
{
    for (int i = 0; i < n; i++) {
        char *end;
        out[i] = strtod(s, &end);
        if (end == s) return 0;
        s = end;
    }
    return 1;
}

static vp_status read_header(FILE *fp, const char *path, mha_header *h)
{
    memset(h, 0, sizeof *h);
    h->channels = 1;
    for (int a = 0; a < 3; a++) h->spacing[a] = 1, h->dir[4 * a] = 1;
    char line[2048];
    while (fgets(line, sizeof line, fp)) {
        char *eq = strchr(line, '=');
        if (!eq) {
            char q[48];
            return vp_error_set(VP_ERR_FORMAT, "%s: not a MetaImage header line: %s", path,
                                vp_quote(line, strlen(line), q, sizeof q));
        }
        char *k = line, *v = eq + 1;
        *eq = '\0';
        while (*k == ' ') k++;
        for (char *e = eq - 1; e >= k && (*e == ' ' || *e == '\t'); e--) *e = '\0';
        while (*v == ' ') v++;
        v[strcspn(v, "\r\n")] = '\0';
        for (char *e = v + strlen(v) - 1; e >= v && *e == ' '; e--) *e = '\0';
        if (!strcasecmp(k, "NDims")) h->ndims = atoi(v);
        else if (!strcasecmp(k, "DimSize")) h->has_dims = sscanf(v, "%d %d %d", &h->dims[0], &h->dims[1], &h->dims[2]) == 3;
        else if (!strcasecmp(k, "ElementSpacing")) parse_doubles(v, h->spacing, 3);
        else if (!strcasecmp(k, "Offset") || !strcasecmp(k, "Origin") || !strcasecmp(k, "Position"))
            parse_doubles(v, h->offset, 3);
        else if (!strcasecmp(k, "TransformMatrix") || !strcasecmp(k, "Rotation") || !strcasecmp(k, "Orientation"))
            parse_doubles(v, h->dir, 9);
        else if (!strcasecmp(k, "BinaryDataByteOrderMSB") || !strcasecmp(k, "ElementByteOrderMSB"))
            h->msb = !strcasecmp(v, "True");
        else if (!strcasecmp(k, "CompressedData")) h->compressed = !strcasecmp(v, "True");
        else if (!strcasecmp(k, "ElementNumberOfChannels")) h->channels = atoi(v);
        else if (!strcasecmp(k, "ElementType")) snprintf(h->type, sizeof h->type, "%s", v);
        else if (!strcasecmp(k, "ElementDataFile")) {
            snprintf(h->datafile, sizeof h->datafile, "%s", v);
            h->header_bytes = ftell(fp);
            return VP_OK;
        }
    }
    return vp_error_set(VP_ERR_FORMAT, "%s: MetaImage header without ElementDataFile", path);
}

/* The stream holding the element bytes (fp itself for LOCAL, else the data file, opened here)
 * and how many bytes it has left. */
static vp_status open_data(FILE *fp, const char *path, const mha_header *h, FILE **df, size_t *avail)
{
    *df = fp;
    if (!h->datafile[0]) return vp_error_set(VP_ERR_FORMAT, "%s: ElementDataFile is empty", path);
    if (strcasecmp(h->datafile, "LOCAL") != 0) {
        char dpath[4096], q[48];
        if (strchr(h->datafile, ' ') || strchr(h->datafile, '%'))
            return vp_error_set(VP_ERR_FORMAT, "%s: lists of data files are not supported (ElementDataFile %s)", path,
                                vp_quote(h->datafile, strlen(h->datafile), q, sizeof q));
        const char *slash = strrchr(path, '/');
        if (h->datafile[0] == '/') snprintf(dpath, sizeof dpath, "%s", h->datafile);
        else snprintf(dpath, sizeof dpath, "%.*s%s", slash ? (int)(slash - path + 1) : 0, path, h->datafile);
        *df = fopen(dpath, "rb");
        if (!*df) return vp_error_set(VP_ERR_IO, "%s: cannot open its data file %s: %s", path, dpath, strerror(errno));
    }
    long here = ftell(*df);
    struct stat st;
    if (here < 0 || fstat(fileno(*df), &st) != 0 || !S_ISREG(st.st_mode)) {
        if (*df != fp) fclose(*df);
        *df = NULL;
        return vp_error_set(VP_ERR_IO, "%s: its voxel data is not a regular file", path);
    }
    *avail = st.st_size > here ? (size_t)(st.st_size - here) : 0;
    return VP_OK;
}

/* Reads `want` element bytes (decompressed) from df. */
static vp_status read_elements(FILE *df, const char *path, const mha_header *h, unsigned char *dst, size_t want)
{
    if (!h->compressed)
        return fread(dst, 1, want, df) == want ? VP_OK : vp_error_set(VP_ERR_FORMAT, "%s: voxel data truncated", path);
    z_stream z;
    memset(&z, 0, sizeof z);
    if (inflateInit(&z) != Z_OK) return vp_error_set(VP_ERR_MEM, "%s: zlib init failed", path);
    unsigned char buf[1 << 16];
    size_t done = 0;
    int zr = Z_OK;
    while (done < want && zr != Z_STREAM_END) {
        if (!z.avail_in) {
            z.avail_in = (uInt)fread(buf, 1, sizeof buf, df);
            if (!z.avail_in) break;
            z.next_in = buf;
        }
        /* avail_out is 32 bits: large volumes inflate in 1 GiB pieces */
        size_t piece = want - done < ((size_t)1 << 30) ? want - done : (size_t)1 << 30;
        z.next_out = dst + done;
        z.avail_out = (uInt)piece;
        zr = inflate(&z, Z_NO_FLUSH);
        done += piece - z.avail_out;
        if (zr != Z_OK && zr != Z_STREAM_END) break;
    }
    inflateEnd(&z);
    return done == want ? VP_OK : vp_error_set(VP_ERR_FORMAT, "%s: compressed voxel data truncated or corrupt", path);
}

vp_status vp_mha_read_labels(const char *path, vp_labels *out)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    mha_header h;
    vp_status s = read_header(fp, path, &h);
    static const struct { const char *name; int size, is_signed; } types[] = {
        {"MET_UCHAR", 1, 0}, {"MET_CHAR", 1, 1}, {"MET_USHORT", 2, 0}, {"MET_SHORT", 2, 1},
        {"MET_UINT", 4, 0},  {"MET_INT", 4, 1},  {"MET_ULONG", 4, 0},  {"MET_LONG", 4, 1}};
    int size = 0, sgn = 0;
    for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
        if (!strcmp(h.type, types[i].name)) size = types[i].size, sgn = types[i].is_signed;
    if (!s && (h.ndims != 3 || !h.has_dims || h.channels != 1))
        s = vp_error_set(VP_ERR_FORMAT, "%s: a label map is a 3-D scalar MetaImage", path);
    if (!s && !size) {
        char q[40];
        s = vp_error_set(VP_ERR_FORMAT, "%s: element type %s cannot hold label ids", path,
                         vp_quote(h.type, strlen(h.type), q, sizeof q));
    }
    vp_grid g;
    vp_nifti_orient o;
    if (!s) {
        /* LPS -> RAS: negate x and y; column a of the direction is dir[3a..3a+2] (MetaIO order). */
        double m[3][4], flip[3] = {-1, -1, 1};
        for (int r = 0; r < 3; r++) {
            for (int a = 0; a < 3; a++) m[r][a] = flip[r] * h.dir[3 * a + r] * h.spacing[a];
            m[r][3] = flip[r] * h.offset[r];
        }
        s = vp_affine_grid(m, h.dims, path, &g, &o);
    }
    unsigned char *raw = NULL;
    size_t n = 0, avail = 0;
    FILE *df = NULL;
    if (!s) s = open_data(fp, path, &h, &df, &avail);
    /* The data must be able to hold what the header says before anything that large is
     * allocated: raw bytes one for one, zlib streams at most 1032 bytes per byte (deflate's
     * limit). */
    double want = s ? 0 : (double)h.dims[0] * h.dims[1] * h.dims[2] * size;
    if (!s && (h.compressed ? want > 1032.0 * (double)avail + 64 : want > (double)avail))
        s = vp_error_set(VP_ERR_FORMAT, "%s: header says %d x %d x %d voxels of %d bytes (%.4g bytes), but the %s holds "
                         "%zu bytes: truncated", path, h.dims[0], h.dims[1], h.dims[2], size, want,
                         h.compressed ? "compressed data" : "data", avail);
    if (!s) s = vp_labels_alloc(out, &g, 0);
    if (!s) {
        n = vp_grid_count(&g);
        raw = malloc(n * (size_t)size);
        if (!raw) s = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    }
    if (!s) s = read_elements(df, path, &h, raw, n * (size_t)size);
    if (df && df != fp) fclose(df);
    fclose(fp);
    const uint16_t probe = 1;
    int swap = h.msb != (*(const unsigned char *)&probe == 0);
    for (size_t q = 0; !s && q < n; q++) {
        unsigned char *p = raw + q * (size_t)size;
        if (swap)
            for (int b = 0; b < size / 2; b++) {
                unsigned char t = p[b];
                p[b] = p[size - 1 - b], p[size - 1 - b] = t;
            }
        int64_t v = 0;
        switch (size) {
        case 1: v = sgn ? *(int8_t *)p : *(uint8_t *)p; break;
        case 2: { uint16_t u; memcpy(&u, p, 2); v = sgn ? (int16_t)u : u; } break;
        default: { uint32_t u; memcpy(&u, p, 4); v = sgn ? (int64_t)(int32_t)u : (int64_t)u; } break;
        }
        int i = (int)(q % (size_t)h.dims[0]), j = (int)(q / (size_t)h.dims[0] % (size_t)h.dims[1]),
            k = (int)(q / ((size_t)h.dims[0] * (size_t)h.dims[1]));
        if (v < 0 || v > 65535)
            s = vp_error_set(VP_ERR_FORMAT, "%s: voxel (%d,%d,%d) = %lld is not a label id in 0..65535", path, i, j, k,
                             (long long)v);
        else out->labels[vp_nifti_ras_index(&g, &o, h.dims, i, j, k)] = (uint16_t)v;
    }
    free(raw);
    return s;
}
