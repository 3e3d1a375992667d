/* NIfTI-1 / Analyze 7.5 plumbing over libniftiio: geometry both ways, safe writing and reading.
 * Reference: the NIfTI-1 header definition (nifti1.h, "3D IMAGE (VOLUME) ORIENTATION AND
 * LOCATION IN SPACE"); the SPM Analyze "originator" convention for Analyze files. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <zlib.h>

#include "vp_log.h"
#include "vp_nifti_common.h"

/* libniftiio prints some of its errors itself ("** ERROR: nifti_convert_nhdr2nim: bad datatype"),
 * whatever its debug level. While it reads, stderr goes to a memory file; what it printed is
 * dropped, or becomes the reason in our one-line message. The redirection is process-wide:
 * nothing else may print from another thread meanwhile (readers run on the calling thread). */
typedef struct {
    int saved, fd;
} err_catch;

static void catch_begin(err_catch *c)
{
    fflush(stderr);
    c->fd = memfd_create("vp-nifti-stderr", 0);
    c->saved = c->fd >= 0 ? dup(STDERR_FILENO) : -1;
    if (c->saved < 0 || dup2(c->fd, STDERR_FILENO) < 0) {
        if (c->saved >= 0) close(c->saved);
        if (c->fd >= 0) close(c->fd);
        c->fd = c->saved = -1;
    }
}

/* Restores stderr; the library's last message, without its "** ERROR: function:" prefix, into
 * why (empty when it printed nothing). */
static void catch_end(err_catch *c, char *why, size_t n)
{
    why[0] = '\0';
    if (c->fd < 0) return;
    fflush(stderr);
    dup2(c->saved, STDERR_FILENO);
    close(c->saved);
    char buf[1024];
    ssize_t got = pread(c->fd, buf, sizeof buf - 1, 0);
    close(c->fd);
    if (got <= 0) return;
    buf[got] = '\0';
    char *line = buf, *nl;
    while ((nl = strchr(line, '\n')) && nl[1]) line = nl + 1; /* the last line says most */
    line[strcspn(line, "\n")] = '\0';
    char *p = strstr(line, "ERROR:");
    if (p) line = p + 6;
    while (*line == ' ') line++;
    size_t id = strspn(line, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_");
    if (id && line[id] == ':') line += id + 1; /* "nifti_convert_nhdr2nim: bad datatype" */
    while (*line == ' ') line++;
    vp_quote(line, strlen(line), why, n);
}

static mat44 grid_affine(const vp_grid *g)
{
    mat44 m;
    memset(&m, 0, sizeof m);
    for (int a = 0; a < 3; a++) {
        m.m[a][a] = (float)g->spacing_mm[a];
        m.m[a][3] = (float)g->origin_mm[a];
    }
    m.m[3][3] = 1;
    return m;
}

static nifti_image *new_image(const vp_grid *g, int datatype, int nu, const char *descrip, int with_data)
{
    int dims[8] = {nu > 1 ? 5 : 3, g->nx, g->ny, g->nz, 1, nu > 1 ? nu : 1, 1, 1};
    nifti_set_debug_level(0);
    nifti_image *nim = nifti_make_new_nim(dims, datatype, with_data);
    if (!nim) return NULL;
    nim->dx = nim->pixdim[1] = (float)g->spacing_mm[0];
    nim->dy = nim->pixdim[2] = (float)g->spacing_mm[1];
    nim->dz = nim->pixdim[3] = (float)g->spacing_mm[2];
    nim->xyz_units = NIFTI_UNITS_MM;
    nim->time_units = NIFTI_UNITS_UNKNOWN;
    mat44 m = grid_affine(g);
    nim->qform_code = NIFTI_XFORM_SCANNER_ANAT;
    nim->sform_code = NIFTI_XFORM_SCANNER_ANAT;
    nim->qto_xyz = m;
    nim->sto_xyz = m;
    nim->qto_ijk = nifti_mat44_inverse(m);
    nim->sto_ijk = nim->qto_ijk;
    float dx, dy, dz;
    nifti_mat44_to_quatern(m, &nim->quatern_b, &nim->quatern_c, &nim->quatern_d, &nim->qoffset_x, &nim->qoffset_y,
                           &nim->qoffset_z, &dx, &dy, &dz, &nim->qfac);
    if (descrip) snprintf(nim->descrip, sizeof nim->descrip, "%s", descrip);
    return nim;
}

nifti_image *vp_nifti_new(const vp_grid *g, int datatype, int nu, const char *descrip)
{
    return new_image(g, datatype, nu, descrip, 1);
}

nifti_image *vp_nifti_new_header(const vp_grid *g, int datatype, int nu, const char *descrip)
{
    return new_image(g, datatype, nu, descrip, 0);
}

void vp_nifti_header_bytes(const nifti_image *nim, unsigned char out[VP_NIFTI_HEADER_BYTES])
{
    nifti_1_header h = nifti_convert_nim2nhdr(nim);
    h.vox_offset = VP_NIFTI_HEADER_BYTES;
    memcpy(h.magic, "n+1", 4);
    memset(out, 0, VP_NIFTI_HEADER_BYTES); /* the 4 bytes after the header: no extensions */
    memcpy(out, &h, sizeof h);
}

vp_status vp_nifti_save(nifti_image *nim, const char *tmp, const char *target, const char *mode)
{
    free(nim->fname);
    free(nim->iname);
    nim->fname = nifti_strdup(tmp);
    nim->iname = nifti_strdup(tmp);
    nim->nifti_type = NIFTI_FTYPE_NIFTI1_1;
    nifti_set_iname_offset(nim);
    nifti_set_debug_level(0);
    /* nifti_image_write reports nothing; check that the file came out whole. */
    unlink(tmp);
    nifti_image_write_hdr_img(nim, 1, mode ? mode : "wb");
    struct stat st;
    if (stat(tmp, &st) != 0) return vp_error_set(VP_ERR_IO, "%s: NIfTI write failed: %s", target, strerror(errno));
    size_t want = (size_t)nim->iname_offset + nim->nvox * (size_t)nim->nbyper;
    int gz = strlen(tmp) > 3 && strcmp(tmp + strlen(tmp) - 3, ".gz") == 0;
    if ((!gz && (size_t)st.st_size != want) || st.st_size == 0) {
        unlink(tmp);
        return vp_error_set(VP_ERR_IO, "%s: NIfTI write incomplete (disk full?)", target);
    }
    return VP_OK;
}

/* libniftiio accepts short reads silently: check that the image file holds every voxel. */
static vp_status check_complete(const nifti_image *nim, const char *path)
{
    char img[4096];
    snprintf(img, sizeof img - 3, "%s", nim->iname ? nim->iname : path);
    if (access(img, F_OK) != 0) strcat(img, ".gz"); /* libniftiio finds NAME.img.gz for NAME.img too */
    size_t want = (size_t)nim->iname_offset + nim->nvox * (size_t)nim->nbyper;
    size_t len = strlen(img);
    if (len > 3 && strcmp(img + len - 3, ".gz") == 0) {
        gzFile gz = gzopen(img, "rb");
        if (!gz) return vp_error_set(VP_ERR_IO, "%s: cannot open %s", path, img);
        static char buf[1 << 16];
        size_t got = 0;
        int r;
        while ((r = gzread(gz, buf, sizeof buf)) > 0) got += (size_t)r;
        int err;
        gzerror(gz, &err);
        gzclose(gz);
        if (r < 0 || err != Z_OK || got < want)
            return vp_error_set(VP_ERR_FORMAT, "%s: truncated or corrupt gzip data (%zu of %zu bytes)", path, got, want);
        return VP_OK;
    }
    struct stat st;
    if (stat(img, &st) != 0) return vp_error_set(VP_ERR_IO, "%s: image file %s missing", path, img);
    if ((size_t)st.st_size < want)
        return vp_error_set(VP_ERR_FORMAT, "%s: truncated (%lld of %zu bytes)", path, (long long)st.st_size, want);
    return VP_OK;
}

/* nifti_image_read(path, 0) with libniftiio's own messages caught; NULL with our error set. */
static nifti_image *read_header(const char *path)
{
    nifti_set_debug_level(0);
    err_catch c;
    char why[160];
    catch_begin(&c);
    nifti_image *nim = nifti_image_read(path, 0);
    catch_end(&c, why, sizeof why);
    if (!nim)
        vp_error_set(VP_ERR_FORMAT, "%s: not a readable NIfTI-1 or Analyze 7.5 file%s%s%s", path,
                     why[0] ? " (libniftiio: " : "", why, why[0] ? ")" : "");
    return nim;
}

vp_status vp_nifti_open(const char *path, nifti_image **out)
{
    *out = NULL;
    struct stat st;
    if (stat(path, &st) != 0) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    nifti_image *nim = read_header(path);
    if (!nim) return VP_ERR_FORMAT;
    vp_status s = check_complete(nim, path);
    if (s) {
        nifti_image_free(nim);
        return s;
    }
    err_catch c;
    char why[160];
    catch_begin(&c);
    int bad = nifti_image_load(nim) != 0 || !nim->data;
    catch_end(&c, why, sizeof why);
    if (bad) {
        nifti_image_free(nim);
        return vp_error_set(VP_ERR_FORMAT, "%s: image data missing or truncated%s%s%s", path, why[0] ? " (libniftiio: " : "",
                            why, why[0] ? ")" : "");
    }
    *out = nim;
    return VP_OK;
}

/* The SPM originator (1-based voxel at 0 mm) of an Analyze header, from its raw bytes 253..258. */
static int analyze_originator(const nifti_image *nim, double org[3])
{
    const char *hdr = nim->fname;
    if (!hdr) return 0;
    FILE *fp = fopen(hdr, "rb");
    if (!fp) return 0;
    unsigned char b[348];
    int ok = fread(b, 1, sizeof b, fp) == sizeof b;
    fclose(fp);
    if (!ok) return 0;
    int swap = !(b[0] == 0x5c && b[1] == 0x01 && b[2] == 0 && b[3] == 0);
    int any = 0;
    for (int a = 0; a < 3; a++) {
        const unsigned char *p = b + 253 + 2 * a;
        int16_t v = swap ? (int16_t)(p[0] << 8 | p[1]) : (int16_t)(p[1] << 8 | p[0]);
        org[a] = v;
        any |= v != 0;
    }
    return any;
}

/* The shortest decimal that rounds to the same float32: a header's 0.800000011920929 was
 * written for 0.8, and geometry read back should say so. */
static double float_decimal(float f)
{
    char buf[32];
    for (int p = 1; p <= 9; p++) {
        snprintf(buf, sizeof buf, "%.*g", p, (double)f);
        double d = strtod(buf, NULL);
        if ((float)d == f) return d;
    }
    return f;
}

void vp_nifti_affine(const nifti_image *nim, double m[3][4])
{
    int fd[3] = {nim->nx, nim->ny, nim->nz};
    memset(m, 0, 12 * sizeof(double));
    if (nim->sform_code > 0 || nim->qform_code > 0) {
        const mat44 *x = nim->sform_code > 0 ? &nim->sto_xyz : &nim->qto_xyz;
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 4; c++) m[r][c] = float_decimal(x->m[r][c]);
    } else {
        double d[3] = {fabs(float_decimal(nim->dx)), fabs(float_decimal(nim->dy)), fabs(float_decimal(nim->dz))};
        if (nim->nifti_type == NIFTI_FTYPE_ANALYZE) {
            /* Analyze as SPM and nibabel read it (radiological: x = -i), origin at the SPM
             * originator, else at the centre of the image; a left-right mirror against the
             * tools users check us with would be the worst error a head model can have. */
            double org[3];
            if (!analyze_originator(nim, org))
                for (int a = 0; a < 3; a++) org[a] = (fd[a] + 1) / 2.0;
            for (int a = 0; a < 3; a++) {
                if (!(d[a] > 0)) d[a] = 1;
                double sgn = a == 0 ? -1 : 1;
                m[a][a] = sgn * d[a];
                m[a][3] = -sgn * (org[a] - 1) * d[a];
            }
        } else
            for (int a = 0; a < 3; a++) { /* NIfTI method 1 (no qform, no sform): x = i * dx */
                if (!(d[a] > 0)) d[a] = 1;
                m[a][a] = d[a];
            }
    }
}

vp_status vp_nifti_grid(const nifti_image *nim, const char *path, vp_grid *g, vp_nifti_orient *o)
{
    int fd[3] = {nim->nx, nim->ny, nim->nz};
    double m[3][4];
    vp_nifti_affine(nim, m);
    return vp_affine_grid(m, fd, path, g, o);
}

vp_status vp_nifti_file_affine(const char *path, double m[3][4], int dims[3])
{
    struct stat st;
    if (stat(path, &st) != 0) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    nifti_image *nim = read_header(path);
    if (!nim) return VP_ERR_FORMAT;
    vp_nifti_affine(nim, m);
    dims[0] = nim->nx, dims[1] = nim->ny, dims[2] = nim->nz;
    nifti_image_free(nim);
    return VP_OK;
}

vp_status vp_affine_grid(const double m[3][4], const int fd[3], const char *path, vp_grid *g, vp_nifti_orient *o)
{
    int used[3] = {0, 0, 0}, oblique = 0;
    o->identity = 1;
    for (int a = 0; a < 3; a++) {
        double len = 0;
        int w = 0;
        for (int r = 0; r < 3; r++) {
            len += m[r][a] * m[r][a];
            if (fabs(m[r][a]) > fabs(m[w][a])) w = r;
        }
        len = sqrt(len);
        if (!(len > 0) || !isfinite(len) || used[w])
            return vp_error_set(VP_ERR_FORMAT, "%s: degenerate voxel-to-world affine", path);
        used[w] = 1;
        if (fabs(m[w][a]) < len * (1 - 1e-6)) oblique = 1;
        o->axis[a] = w;
        o->sign[a] = m[w][a] > 0 ? 1 : -1;
        if (w != a || o->sign[a] < 0) o->identity = 0;
        g->spacing_mm[w] = len;
    }
    if (oblique)
        vp_log_warn("%s: oblique voxel axes; using the nearest axis-aligned RAS grid (voxel centres may move)", path);
    int d[3];
    for (int a = 0; a < 3; a++) d[o->axis[a]] = fd[a];
    g->nx = d[0], g->ny = d[1], g->nz = d[2];
    /* The new voxel 0 is the file voxel at the low end of every RAS axis. */
    double f[3];
    for (int a = 0; a < 3; a++) f[a] = o->sign[a] > 0 ? 0 : fd[a] - 1;
    for (int r = 0; r < 3; r++) g->origin_mm[r] = m[r][0] * f[0] + m[r][1] * f[1] + m[r][2] * f[2] + m[r][3];
    if (!vp_grid_valid(g)) return vp_error_set(VP_ERR_FORMAT, "%s: invalid dimensions or spacing", path);
    return VP_OK;
}

int vp_nifti_split_name(const char *path, char *base, size_t base_size, const char **ext)
{
    static const char *const exts[] = {".nii.gz", ".nii", ".img.gz", ".hdr", ".img", ".hdr.gz"};
    size_t n = strlen(path);
    for (size_t i = 0; i < sizeof exts / sizeof exts[0]; i++) {
        size_t e = strlen(exts[i]);
        if (n > e && strcmp(path + n - e, exts[i]) == 0) {
            snprintf(base, base_size, "%.*s", (int)(n - e), path);
            *ext = path + n - e;
            return 1;
        }
    }
    return 0;
}
