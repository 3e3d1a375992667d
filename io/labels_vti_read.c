/* Reading VTK XML ImageData (.vti) label maps, as written by voxphantom, ParaView or VTK's
 * vtkXMLImageDataWriter: one piece; a 1-component integer array "labels" (else the active
 * scalars, else the first array) in PointData (values at voxel centres) or CellData (values of
 * cells, whose centres become the voxel centres); ascii, inline base64 ("binary") or appended
 * (raw or base64) data, uncompressed or vtkZLibDataCompressor blocks, UInt32 or UInt64 headers.
 * Reference: "VTK File Formats", VTK User's Guide, and vtkXMLWriter's binary data layout. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <zlib.h>

#include "vp_labels_simple.h"
#include "vp_nifti_common.h"

typedef struct {
    const char *path;
    const char *text; /* the whole file, NUL-terminated (raw appended data may hold NULs) */
    size_t len;
    int big_endian, hsize, zlib;
    const char *appended; /* first byte after the '_' of AppendedData, or NULL */
    int appended_b64;
} vti_file;

/* Value of attribute `name` in the tag starting at tag (up to its '>'); 0 when absent. */
static int attr(const char *tag, const char *name, char *out, size_t n)
{
    char t[4096];
    size_t tl = strcspn(tag, ">");
    snprintf(t, sizeof t, "%.*s", (int)(tl < sizeof t ? tl : sizeof t - 1), tag);
    size_t nl = strlen(name);
    for (const char *p = t; (p = strstr(p, name)) != NULL; p += nl)
        if (p > t && (p[-1] == ' ' || p[-1] == '\t' || p[-1] == '\n' || p[-1] == '\r') && p[nl] == '=' &&
            p[nl + 1] == '"') {
            const char *v = p + nl + 2, *q = strchr(v, '"');
            if (!q) return 0;
            snprintf(out, n, "%.*s", (int)(q - v), v);
            return 1;
        }
    return 0;
}

static int b64val(int c)
{
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
}

/* Decodes base64 text from *src (skipping white space) into n bytes; advances *src past the
 * 4-character groups used. Returns 0 on malformed or short input. */
static int b64_decode(const char **src, unsigned char *dst, size_t n)
{
    const char *p = *src;
    size_t got = 0;
    while (got < n) {
        int q[4], k = 0;
        while (k < 4) {
            if (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t') {
                p++;
                continue;
            }
            if (!*p) return 0;
            q[k++] = *p == '=' ? -2 : b64val(*p);
            if (q[k - 1] == -1) return 0;
            p++;
        }
        if (q[0] < 0 || q[1] < 0) return 0;
        unsigned v = (unsigned)q[0] << 18 | (unsigned)q[1] << 12 | (unsigned)(q[2] < 0 ? 0 : q[2]) << 6 |
                     (unsigned)(q[3] < 0 ? 0 : q[3]);
        unsigned char b[3] = {(unsigned char)(v >> 16), (unsigned char)(v >> 8), (unsigned char)v};
        int nb = q[2] < 0 ? 1 : q[3] < 0 ? 2 : 3;
        for (int i = 0; i < nb && got < n; i++) dst[got++] = b[i];
        if (nb < 3 && got < n) return 0;
    }
    *src = p;
    return 1;
}

static uint64_t read_uint(const vti_file *f, const unsigned char *p, int size)
{
    uint64_t v = 0;
    for (int i = 0; i < size; i++) v |= (uint64_t)p[f->big_endian ? size - 1 - i : i] << (8 * i);
    return v;
}

/* Reads `size` header bytes (raw or base64) from *src. */
static int take(const char **src, int b64, unsigned char *dst, size_t size, const char *limit)
{
    if (b64) return b64_decode(src, dst, size);
    if ((size_t)(limit - *src) < size) return 0;
    memcpy(dst, *src, size);
    *src += size;
    return 1;
}

/* The decoded bytes of a binary data array starting at src (after VTK's block header). */
static vp_status binary_block(const vti_file *f, const char *src, int b64, unsigned char **out, size_t *out_len)
{
    const char *limit = f->text + f->len;
    unsigned char h[24];
    int hs = f->hsize;
    if (!f->zlib) {
        /* One header integer (byte count), encoded together with the data in base64. */
        if (!b64) {
            if (!take(&src, 0, h, (size_t)hs, limit)) goto short_data;
            size_t n = (size_t)read_uint(f, h, hs);
            if ((size_t)(limit - src) < n) goto short_data;
            *out = malloc(n ? n : 1);
            if (!*out) return vp_error_set(VP_ERR_MEM, "%s: out of memory", f->path);
            memcpy(*out, src, n);
            *out_len = n;
            return VP_OK;
        }
        unsigned char first[12];
        const char *peek = src;
        if (!b64_decode(&peek, first, (size_t)hs)) goto short_data;
        uint64_t n64 = read_uint(f, first, hs);
        /* base64 holds 3 bytes per 4 characters: more than the text left is a corrupt count */
        if (n64 > (uint64_t)(limit - src) / 4 * 3 + 3) goto short_data;
        size_t n = (size_t)n64;
        unsigned char *all = malloc((size_t)hs + n);
        if (!all) return vp_error_set(VP_ERR_MEM, "%s: out of memory", f->path);
        if (!b64_decode(&src, all, (size_t)hs + n)) {
            free(all);
            goto short_data;
        }
        memmove(all, all + hs, n);
        *out = all;
        *out_len = n;
        return VP_OK;
    }
    /* zlib: [nblocks][block size][last block size][compressed size of each block], then the
     * blocks; in base64 the header and the data are encoded separately. */
    const char *peek = src;
    if (!take(&peek, b64, h, (size_t)hs, limit)) goto short_data;
    uint64_t nb = read_uint(f, h, hs);
    if (nb > (1u << 24)) return vp_error_set(VP_ERR_FORMAT, "%s: implausible block count %llu", f->path, (unsigned long long)nb);
    size_t hbytes = (size_t)(3 + nb) * (size_t)hs;
    unsigned char *hdr = malloc(hbytes);
    if (!hdr) return vp_error_set(VP_ERR_MEM, "%s: out of memory", f->path);
    if (!take(&src, b64, hdr, hbytes, limit)) {
        free(hdr);
        goto short_data;
    }
    uint64_t bs = read_uint(f, hdr + hs, hs), last = read_uint(f, hdr + 2 * hs, hs);
    /* Sizes from the file, checked before anything that large is allocated (in double: they
     * may overflow): the compressed blocks must fit in what is left of the text (3/4 of it in
     * base64), and inflate cannot give more than 1032 bytes per byte (deflate's limit). */
    double dtotal = nb ? (double)(nb - 1) * (double)bs + (double)(last ? last : bs) : 0, dcsum = 0;
    for (uint64_t b = 0; b < nb; b++) dcsum += (double)read_uint(f, hdr + (3 + b) * hs, hs);
    double room = (double)(limit - src) * (b64 ? 0.75 : 1.0) + 3;
    if (dcsum > room || dtotal > 1032.0 * dcsum + 64.0 * (double)nb || (last > bs && nb > 0)) {
        free(hdr);
        return vp_error_set(VP_ERR_FORMAT, "%s: zlib block header says %.4g compressed and %.4g plain bytes, more than "
                            "the file holds", f->path, dcsum, dtotal);
    }
    size_t total = (size_t)dtotal, csum = (size_t)dcsum;
    unsigned char *comp = malloc(csum ? csum : 1), *dst = malloc(total ? total : 1);
    vp_status s = VP_OK;
    if (!comp || !dst) s = vp_error_set(VP_ERR_MEM, "%s: out of memory", f->path);
    if (!s && !take(&src, b64, comp, csum, limit)) s = vp_error_set(VP_ERR_FORMAT, "%s: data truncated", f->path);
    size_t co = 0, uo = 0;
    for (uint64_t b = 0; !s && b < nb; b++) {
        size_t cl = (size_t)read_uint(f, hdr + (3 + b) * hs, hs);
        uLongf ul = (uLongf)(b + 1 == nb && last ? last : bs);
        if (uncompress(dst + uo, &ul, comp + co, (uLong)cl) != Z_OK)
            s = vp_error_set(VP_ERR_FORMAT, "%s: corrupt zlib block %llu", f->path, (unsigned long long)b);
        co += cl, uo += ul;
    }
    free(hdr);
    free(comp);
    if (s) {
        free(dst);
        return s;
    }
    *out = dst;
    *out_len = uo;
    return VP_OK;
short_data:
    return vp_error_set(VP_ERR_FORMAT, "%s: data array truncated or malformed", f->path);
}

static int type_size(const char *t, int *sgn)
{
    static const struct { const char *n; int size, sgn; } types[] = {
        {"Int8", 1, 1}, {"UInt8", 1, 0}, {"Int16", 2, 1}, {"UInt16", 2, 0}, {"Int32", 4, 1},
        {"UInt32", 4, 0}, {"Int64", 8, 1}, {"UInt64", 8, 0}, {"Float32", -4, 1}, {"Float64", -8, 1}};
    for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
        if (!strcmp(t, types[i].n)) return *sgn = types[i].sgn, types[i].size;
    return 0;
}

/* The values of one DataArray (tag points at "<DataArray") as uint16 ids, in file order. */
static vp_status read_array(const vti_file *f, const char *tag, size_t n, uint16_t *ids)
{
    char type[32] = "", format[32] = "", ncomp[16] = "1", offset[32] = "0";
    attr(tag, "type", type, sizeof type);
    attr(tag, "format", format, sizeof format);
    attr(tag, "NumberOfComponents", ncomp, sizeof ncomp);
    attr(tag, "offset", offset, sizeof offset);
    int sgn, size = type_size(type, &sgn);
    if (!size) return vp_error_set(VP_ERR_FORMAT, "%s: data type '%s' cannot hold label ids", f->path, type);
    if (atoi(ncomp) != 1) return vp_error_set(VP_ERR_FORMAT, "%s: label array has %s components", f->path, ncomp);
    const char *body = strchr(tag, '>');
    if (!body) return vp_error_set(VP_ERR_FORMAT, "%s: malformed DataArray", f->path);
    body++;
    if (!strcmp(format, "ascii")) {
        char *p = (char *)body;
        for (size_t q = 0; q < n; q++) {
            char *end;
            double v = strtod(p, &end);
            if (end == p || !(v >= 0 && v <= 65535 && v == (double)(long)v))
                return vp_error_set(VP_ERR_FORMAT, "%s: ascii value %zu is missing or not a label id", f->path, q);
            ids[q] = (uint16_t)v;
            p = end;
        }
        return VP_OK;
    }
    unsigned char *bytes = NULL;
    size_t len = 0;
    vp_status s;
    if (!strcmp(format, "binary")) s = binary_block(f, body, 1, &bytes, &len);
    else if (!strcmp(format, "appended")) {
        if (!f->appended) return vp_error_set(VP_ERR_FORMAT, "%s: appended array without AppendedData", f->path);
        size_t off = (size_t)strtoull(offset, NULL, 10);
        if (off >= (size_t)(f->text + f->len - f->appended))
            return vp_error_set(VP_ERR_FORMAT, "%s: array offset beyond the end of the file", f->path);
        s = binary_block(f, f->appended + off, f->appended_b64, &bytes, &len);
    } else return vp_error_set(VP_ERR_FORMAT, "%s: unknown DataArray format '%s'", f->path, format);
    if (s) return s;
    int as = size < 0 ? -size : size;
    if (len < n * (size_t)as) {
        free(bytes);
        return vp_error_set(VP_ERR_FORMAT, "%s: label array holds %zu bytes, expected %zu", f->path, len, n * (size_t)as);
    }
    for (size_t q = 0; q < n; q++) {
        const unsigned char *p = bytes + q * (size_t)as;
        double v;
        if (size < 0) {
            unsigned char b[8];
            for (int i = 0; i < as; i++) b[i] = p[f->big_endian ? as - 1 - i : i];
            if (as == 4) {
                float x;
                memcpy(&x, b, 4);
                v = x;
            } else memcpy(&v, b, 8);
        } else {
            uint64_t u = read_uint(f, p, as);
            if (sgn && as < 8 && (u >> (8 * as - 1))) u |= ~(uint64_t)0 << (8 * as);
            v = sgn ? (double)(int64_t)u : (double)u;
        }
        if (!(v >= 0 && v <= 65535 && v == (double)(long)v)) {
            free(bytes);
            return vp_error_set(VP_ERR_FORMAT, "%s: value %g at %zu is not a label id in 0..65535", f->path, v, q);
        }
        ids[q] = (uint16_t)v;
    }
    free(bytes);
    return VP_OK;
}

/* In the section [sec, sec_end): the DataArray named name, else (want_default) the one named
 * by the section's Scalars attribute, else the first. */
static const char *find_array(const char *sec, const char *sec_end, const char *name, int want_default)
{
    char buf[128], scal[128];
    const char *first = NULL;
    for (const char *p = strstr(sec, "<DataArray"); p && p < sec_end; p = strstr(p + 1, "<DataArray")) {
        if (!first) first = p;
        if (attr(p, "Name", buf, sizeof buf) && !strcmp(buf, name)) return p;
    }
    if (!want_default) return NULL;
    if (attr(sec, "Scalars", scal, sizeof scal))
        for (const char *p = strstr(sec, "<DataArray"); p && p < sec_end; p = strstr(p + 1, "<DataArray"))
            if (attr(p, "Name", buf, sizeof buf) && !strcmp(buf, scal)) return p;
    return first;
}

static vp_status parse(vti_file *f, vp_labels *out)
{
    const char *vf = strstr(f->text, "<VTKFile"), *im = strstr(f->text, "<ImageData");
    char v[512];
    if (!vf || !im || !attr(vf, "type", v, sizeof v) || strcmp(v, "ImageData"))
        return vp_error_set(VP_ERR_FORMAT, "%s: not a VTK XML ImageData file", f->path);
    f->big_endian = attr(vf, "byte_order", v, sizeof v) && !strcmp(v, "BigEndian");
    f->hsize = attr(vf, "header_type", v, sizeof v) && !strcmp(v, "UInt64") ? 8 : 4;
    f->zlib = attr(vf, "compressor", v, sizeof v) && v[0];
    if (f->zlib && strcmp(v, "vtkZLibDataCompressor"))
        return vp_error_set(VP_ERR_FORMAT, "%s: compressor %s not supported (zlib only)", f->path, v);
    const char *ap = strstr(f->text, "<AppendedData");
    if (ap) {
        f->appended_b64 = !(attr(ap, "encoding", v, sizeof v) && !strcmp(v, "raw"));
        const char *u = strchr(ap, '>');
        u = u ? strchr(u, '_') : NULL;
        if (!u) return vp_error_set(VP_ERR_FORMAT, "%s: AppendedData without '_'", f->path);
        f->appended = u + 1;
    }
    int ext[6];
    double org[3] = {0, 0, 0}, sp[3] = {1, 1, 1}, dir[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (!attr(im, "WholeExtent", v, sizeof v) ||
        sscanf(v, "%d %d %d %d %d %d", &ext[0], &ext[1], &ext[2], &ext[3], &ext[4], &ext[5]) != 6)
        return vp_error_set(VP_ERR_FORMAT, "%s: ImageData without WholeExtent", f->path);
    if (attr(im, "Origin", v, sizeof v)) sscanf(v, "%lf %lf %lf", &org[0], &org[1], &org[2]);
    if (attr(im, "Spacing", v, sizeof v)) sscanf(v, "%lf %lf %lf", &sp[0], &sp[1], &sp[2]);
    if (attr(im, "Direction", v, sizeof v))
        sscanf(v, "%lf %lf %lf %lf %lf %lf %lf %lf %lf", &dir[0], &dir[1], &dir[2], &dir[3], &dir[4], &dir[5], &dir[6],
               &dir[7], &dir[8]);
    const char *piece = strstr(im, "<Piece");
    if (!piece) return vp_error_set(VP_ERR_FORMAT, "%s: no Piece", f->path);
    const char *piece2 = strstr(piece + 1, "<Piece");
    if (piece2 && (!f->appended || piece2 < f->appended))
        return vp_error_set(VP_ERR_FORMAT, "%s: several pieces are not supported", f->path);
    const char *arr = NULL, *rarr = NULL;
    int cells = 0;
    for (int c = 0; c < 2 && !arr; c++) {
        const char *sec = strstr(piece, c ? "<CellData" : "<PointData");
        const char *end = sec ? strstr(sec, c ? "</CellData" : "</PointData") : NULL;
        if (!sec || !end) continue;
        arr = find_array(sec, end, "labels", 1);
        rarr = find_array(sec, end, "regions", 0);
        if (rarr == arr) rarr = NULL;
        cells = c;
    }
    if (!arr) return vp_error_set(VP_ERR_FORMAT, "%s: no data array in PointData or CellData", f->path);
    /* Points: voxel (i) at origin + ext_lo*spacing; cells: their centres, half a spacing in. */
    int fd[3];
    double m[3][4];
    for (int a = 0; a < 3; a++) {
        long long n = (long long)ext[2 * a + 1] - ext[2 * a] + (cells ? 0 : 1); /* int would overflow */
        if (n < 1 || n > 2147483647LL) return vp_error_set(VP_ERR_FORMAT, "%s: empty or bad extent", f->path);
        fd[a] = (int)n;
    }
    for (int r = 0; r < 3; r++) {
        m[r][3] = org[r];
        for (int a = 0; a < 3; a++) {
            m[r][a] = dir[3 * r + a] * sp[a];
            m[r][3] += m[r][a] * (ext[2 * a] + (cells ? 0.5 : 0));
        }
    }
    if (fd[0] < 1 || fd[1] < 1 || fd[2] < 1) return vp_error_set(VP_ERR_FORMAT, "%s: empty extent", f->path);
    /* Before the volume is allocated: a file of len bytes holds at most 1032 len values (zlib's
     * ratio; raw and base64 data hold fewer), so a larger extent is corrupt or truncated. */
    double nvox = (double)fd[0] * fd[1] * fd[2];
    if (nvox > 1032.0 * (double)f->len + 1032)
        return vp_error_set(VP_ERR_FORMAT, "%s: WholeExtent gives %d x %d x %d voxels, more than a file of %zu bytes holds",
                            f->path, fd[0], fd[1], fd[2], f->len);
    vp_grid g;
    vp_nifti_orient o;
    vp_status s = vp_affine_grid(m, fd, f->path, &g, &o);
    if (!s) s = vp_labels_alloc(out, &g, rarr != NULL);
    size_t n = s ? 0 : vp_grid_count(&g);
    uint16_t *tmp = s ? NULL : malloc(n * sizeof(uint16_t));
    if (!s && !tmp) s = vp_error_set(VP_ERR_MEM, "%s: out of memory", f->path);
    for (int layer = 0; layer < 2 && !s; layer++) {
        const char *a = layer ? rarr : arr;
        uint16_t *dst = layer ? out->regions : out->labels;
        if (!a) continue;
        if ((s = read_array(f, a, n, tmp))) break;
        size_t q = 0;
        for (int k = 0; k < fd[2]; k++)
            for (int j = 0; j < fd[1]; j++)
                for (int i = 0; i < fd[0]; i++) dst[vp_nifti_ras_index(&g, &o, fd, i, j, k)] = tmp[q++];
    }
    free(tmp);
    return s;
}

vp_status vp_vti_read_labels(const char *path, vp_labels *out)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    fseek(fp, 0, SEEK_END);
    long len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    char *text = len >= 0 ? malloc((size_t)len + 1) : NULL;
    if (!text) {
        fclose(fp);
        return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    }
    size_t got = fread(text, 1, (size_t)len, fp);
    fclose(fp);
    text[got] = '\0';
    /* Raw appended data may contain NULs: the XML part is searched only up to the first one. */
    vti_file f = {path, text, got, 0, 4, 0, NULL, 0};
    vp_status s = parse(&f, out);
    free(text);
    return s;
}
