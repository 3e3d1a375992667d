/* The leadfield file (io/vp_leadfield_io.h) in HDF5, inside the HDF5 module (io/vp_h5_module.h;
 * io/h5_load.c does the rest: the temporary file, freeing on failure): groups /electrodes,
 * /voxels, /tissues, /regions, /metrics, the dataset /E, attributes on the root and on /voxels
 * for the grid. Names
 * are fixed-length strings (h5py reads them as bytes); E is float32 or IEEE half precision, which
 * HDF5 converts to float on reading and h5py reads as float16. */
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "vp_h5_module.h"
#include "vp_h5_write.h"

/* IEEE 754 binary16, as h5py defines it */
static hid_t half_type(void)
{
    hid_t t = H5Tcopy(H5T_IEEE_F32LE);
    H5Tset_fields(t, 15, 10, 5, 0, 10);
    H5Tset_size(t, 2);
    H5Tset_ebias(t, 15);
    return t;
}

/* float -> binary16, round to nearest even (HDF5 1.10's own conversion to a user-defined 16-bit
 * float loses the carry when rounding reaches the next power of two: 1.99993 becomes 1.0) */
static uint16_t to_half(float f)
{
    uint32_t x;
    memcpy(&x, &f, 4);
    const uint32_t sign = (x >> 16) & 0x8000u, ax = x & 0x7fffffffu;
    if (ax >= 0x7f800000u) return (uint16_t)(sign | 0x7c00u | (ax > 0x7f800000u ? 0x200u : 0)); /* inf, nan */
    if (ax >= 0x477ff000u) return (uint16_t)(sign | 0x7c00u);                                  /* overflow */
    if (ax < 0x38800000u) {                                                                     /* subnormal */
        if (ax < 0x33000000u) return (uint16_t)sign;
        const int e = (int)(ax >> 23), shift = 126 - e; /* 14..24 */
        uint32_t m = (ax & 0x7fffffu) | 0x800000u;
        uint32_t h = m >> shift, rem = m & ((1u << shift) - 1), half = 1u << (shift - 1);
        if (rem > half || (rem == half && (h & 1))) h++;
        return (uint16_t)(sign | h);
    }
    uint32_t h = ((ax - 0x38000000u) >> 13), rem = ax & 0x1fffu;
    if (rem > 0x1000u || (rem == 0x1000u && (h & 1))) h++; /* a carry into the exponent is right */
    return (uint16_t)(sign | h);
}

static float from_half(uint16_t h)
{
    const uint32_t sign = (uint32_t)(h & 0x8000u) << 16, e = (h >> 10) & 0x1fu, m = h & 0x3ffu;
    uint32_t x;
    if (e == 0) {
        float v = (float)m * 5.9604644775390625e-8f; /* 2^-24 */
        return sign ? -v : v;
    }
    if (e == 31) x = sign | 0x7f800000u | (m << 13);
    else x = sign | ((e + 112) << 23) | (m << 13);
    float f;
    memcpy(&f, &x, 4);
    return f;
}

static hid_t name_type(void)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, VP_NAME_MAX);
    H5Tset_strpad(t, H5T_STR_NULLTERM);
    return t;
}

/* a dataset stored as file type ft from memory type mt */
static vp_status put(hid_t loc, const char *name, hid_t ft, hid_t mt, int rank, const hsize_t *dims, const void *data,
                     const char *shown)
{
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t space = H5Screate_simple(rank, dims, NULL);
    hid_t d = space < 0 ? -1 : H5Dcreate2(loc, name, ft, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    herr_t w = d < 0 ? -1 : H5Dwrite(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    if (d >= 0) H5Dclose(d);
    if (space >= 0) H5Sclose(space);
    H5Pclose(lcpl);
    return d < 0 || w < 0 ? vp_error_set(VP_ERR_IO, "%s: cannot write dataset %s", shown, name) : VP_OK;
}

static vp_status put_names(hid_t loc, const char *name, const char (*names)[VP_NAME_MAX], hsize_t n, const char *shown)
{
    hid_t t = name_type();
    vp_status st = put(loc, name, t, t, 1, &n, names, shown);
    H5Tclose(t);
    return st;
}

static vp_status put_table(hid_t f, const char *group, const vp_tissue_table *t, int sigma, const char *shown)
{
    hsize_t n = (hsize_t)t->n;
    char path[64];
    if (n == 0) return VP_OK;
    char (*names)[VP_NAME_MAX] = calloc(n, VP_NAME_MAX);
    uint16_t *id = calloc(n, sizeof *id);
    double *s = calloc(n, sizeof *s);
    vp_status st = names && id && s ? VP_OK : vp_error_set(VP_ERR_MEM, "%s: out of memory", shown);
    for (hsize_t i = 0; !st && i < n; i++) {
        memcpy(names[i], t->rows[i].name, VP_NAME_MAX);
        id[i] = t->rows[i].id, s[i] = t->rows[i].sigma;
    }
    snprintf(path, sizeof path, "%s/name", group);
    if (!st) st = put_names(f, path, (const char (*)[VP_NAME_MAX])names, n, shown);
    snprintf(path, sizeof path, "%s/id", group);
    if (!st) st = put(f, path, H5T_STD_U16LE, H5T_NATIVE_UINT16, 1, &n, id, shown);
    snprintf(path, sizeof path, "%s/sigma_S_per_m", group);
    if (!st && sigma) st = put(f, path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, &n, s, shown);
    free(names), free(id), free(s);
    return st;
}

static vp_status write_all(hid_t f, const vp_leadfield *lf, const char *shown)
{
    const hsize_t ne = (hsize_t)lf->n_el, nb = ne - 1, nv = lf->nv;
    vp_status st = vp_h5_attr_string(f, "format", VP_LEADFIELD_FORMAT, shown);
    int version = VP_LEADFIELD_VERSION;
    if (!st) st = vp_h5_attr(f, "version", H5T_NATIVE_INT, 0, &version, shown);
    if (!st) st = vp_h5_attr_string(f, "reference", lf->name[lf->n_el - 1], shown);
    if (!st) st = vp_h5_attr(f, "basis_current_A", H5T_NATIVE_DOUBLE, 0, &lf->I0_A, shown);
    if (!st) st = vp_h5_attr_string(f, "source", lf->source, shown);
    if (!st) st = vp_h5_attr_string(f, "pads", lf->pad, shown);
    if (!st) st = vp_h5_attr_string(f, "E_units", "V/m", shown);
    if (!st) st = vp_h5_attr(f, "source_dims", H5T_NATIVE_INT, 3, lf->src_dims, shown);
    if (!st) st = vp_h5_attr(f, "source_spacing_mm", H5T_NATIVE_DOUBLE, 3, lf->src_spacing_mm, shown);
    if (!st) st = vp_h5_attr(f, "source_origin_mm", H5T_NATIVE_DOUBLE, 3, lf->src_origin_mm, shown);
    if (!st) st = put_names(f, "electrodes/name", (const char (*)[VP_NAME_MAX])lf->name, ne, shown);
    hsize_t d2[2] = {ne, 3};
    if (!st) st = put(f, "electrodes/position_mm", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, d2, lf->pos_mm, shown);
    if (!st) st = put(f, "electrodes/area_m2", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, &ne, lf->area_m2, shown);
    hsize_t dv[2] = {nb, ne};
    if (!st) st = put(f, "electrodes/voltage_V", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, dv, lf->V, shown);
    hsize_t di[2] = {nv, 3};
    if (!st) st = put(f, "voxels/ijk", H5T_STD_I32LE, H5T_NATIVE_INT32, 2, di, lf->ijk, shown);
    if (!st) st = put(f, "voxels/tissue", H5T_STD_U16LE, H5T_NATIVE_UINT16, 1, &nv, lf->tissue, shown);
    if (!st && lf->region) st = put(f, "voxels/region", H5T_STD_U16LE, H5T_NATIVE_UINT16, 1, &nv, lf->region, shown);
    if (!st) {
        hid_t g = H5Gopen2(f, "voxels", H5P_DEFAULT);
        int dims[3] = {lf->grid.nx, lf->grid.ny, lf->grid.nz};
        /* the voxel-to-RAS affine of the box, as NIfTI's sform writes it */
        double aff[16] = {0};
        for (int a = 0; a < 3; a++) aff[4 * a + a] = lf->grid.spacing_mm[a], aff[4 * a + 3] = lf->grid.origin_mm[a];
        aff[15] = 1;
        st = g < 0 ? vp_error_set(VP_ERR_IO, "%s: cannot open group voxels", shown) : VP_OK;
        if (!st) st = vp_h5_attr(g, "grid_dims", H5T_NATIVE_INT, 3, dims, shown);
        if (!st) st = vp_h5_attr(g, "spacing_mm", H5T_NATIVE_DOUBLE, 3, lf->grid.spacing_mm, shown);
        if (!st) st = vp_h5_attr(g, "origin_mm", H5T_NATIVE_DOUBLE, 3, lf->grid.origin_mm, shown);
        if (!st) st = vp_h5_attr(g, "affine", H5T_NATIVE_DOUBLE, 16, aff, shown);
        if (g >= 0) H5Gclose(g);
    }
    if (!st) st = put_table(f, "tissues", &lf->tissues, 1, shown);
    if (!st && lf->regions.n) st = put_table(f, "regions", &lf->regions, 0, shown);
    if (!st && lf->n_mrow) {
        static const char *const what[4] = {"Jz_avg_A_per_m2", "Jxy_avg_A_per_m2", "E_mean_V_per_m", "J_mean_A_per_m2"};
        st = put_names(f, "metrics/region", (const char (*)[VP_NAME_MAX])lf->mrow, (hsize_t)lf->n_mrow, shown);
        double *col = malloc((size_t)nb * (size_t)lf->n_mrow * sizeof *col);
        if (!col && !st) st = vp_error_set(VP_ERR_MEM, "%s: out of memory", shown);
        for (int m = 0; m < 4 && !st; m++) {
            for (size_t q = 0; q < (size_t)nb * (size_t)lf->n_mrow; q++) col[q] = lf->metric[4 * q + (size_t)m];
            char path[64];
            snprintf(path, sizeof path, "metrics/%s", what[m]);
            hsize_t dm[2] = {nb, (hsize_t)lf->n_mrow};
            st = put(f, path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, dm, col, shown);
        }
        free(col);
    }
    hsize_t de[3] = {nb, nv, 3};
    if (!st) {
        if (lf->half) {
            const size_t n = (size_t)nb * nv * 3;
            uint16_t *h = malloc(n * sizeof *h);
            if (!h) return vp_error_set(VP_ERR_MEM, "%s: out of memory", shown);
            for (size_t i = 0; i < n; i++) h[i] = to_half(lf->E[i]);
            hid_t ft = half_type(); /* little-endian binary16 in memory too: no conversion by HDF5 */
            st = put(f, "E", ft, ft, 3, de, h, shown);
            H5Tclose(ft);
            free(h);
        } else {
            st = put(f, "E", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, 3, de, lf->E, shown);
        }
    }
    return st;
}

vp_status vp_leadfield_h5_write(const char *tmp, const char *shown, const vp_leadfield *lf)
{
    hid_t f;
    vp_status st = vp_h5_create(tmp, shown, &f);
    if (st) return st;
    st = write_all(f, lf, shown);
    vp_status c = vp_h5_close(f, shown);
    return st ? st : c;
}

/* ---- reading ---------------------------------------------------------------------------- */

/* Reads dataset name of `rank` dimensions into a new array of memory type mt (elem bytes each);
 * dims receives its size. Missing or of another rank: an error naming the file. */
static vp_status get(hid_t f, const char *name, hid_t mt, size_t elem, int rank, hsize_t *dims, void **out,
                     const char *shown)
{
    *out = NULL;
    if (H5Lexists(f, name, H5P_DEFAULT) <= 0)
        return vp_error_set(VP_ERR_FORMAT, "%s: not a voxphantom leadfield (no dataset %s)", shown, name);
    hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    hid_t s = d < 0 ? -1 : H5Dget_space(d);
    vp_status st = s < 0 ? vp_error_set(VP_ERR_FORMAT, "%s: cannot open dataset %s", shown, name) : VP_OK;
    if (!st && H5Sget_simple_extent_ndims(s) != rank)
        st = vp_error_set(VP_ERR_FORMAT, "%s: dataset %s has %d dimensions, not %d", shown, name, H5Sget_simple_extent_ndims(s),
                          rank);
    size_t n = 1;
    if (!st) {
        H5Sget_simple_extent_dims(s, dims, NULL);
        for (int a = 0; a < rank; a++) n *= (size_t)dims[a];
        if (n > ((size_t)1 << 36) / elem) st = vp_error_set(VP_ERR_FORMAT, "%s: dataset %s is too large", shown, name);
    }
    if (!st && !(*out = malloc(n ? n * elem : 1))) st = vp_error_set(VP_ERR_MEM, "%s: out of memory for %s", shown, name);
    if (!st && n && H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, *out) < 0)
        st = vp_error_set(VP_ERR_FORMAT, "%s: cannot read dataset %s", shown, name);
    if (s >= 0) H5Sclose(s);
    if (d >= 0) H5Dclose(d);
    if (st) free(*out), *out = NULL;
    return st;
}

static vp_status get_attr(hid_t obj, const char *name, hid_t mt, size_t n, void *out, const char *shown)
{
    hid_t a = H5Aexists(obj, name) > 0 ? H5Aopen(obj, name, H5P_DEFAULT) : -1;
    hid_t s = a < 0 ? -1 : H5Aget_space(a);
    hssize_t k = s < 0 ? -1 : H5Sget_simple_extent_npoints(s);
    herr_t r = k == (hssize_t)n ? H5Aread(a, mt, out) : -1;
    if (s >= 0) H5Sclose(s);
    if (a >= 0) H5Aclose(a);
    return r < 0 ? vp_error_set(VP_ERR_FORMAT, "%s: attribute %s missing or malformed", shown, name) : VP_OK;
}

static vp_status get_string_attr(hid_t obj, const char *name, char *out, size_t cap, const char *shown)
{
    hid_t a = H5Aexists(obj, name) > 0 ? H5Aopen(obj, name, H5P_DEFAULT) : -1;
    hid_t t = a < 0 ? -1 : H5Aget_type(a);
    vp_status st = t < 0 || H5Tget_class(t) != H5T_STRING || H5Tis_variable_str(t) > 0
                       ? vp_error_set(VP_ERR_FORMAT, "%s: attribute %s missing or not a string", shown, name)
                       : VP_OK;
    if (!st) {
        size_t n = H5Tget_size(t);
        char *buf = calloc(n + 1, 1);
        if (!buf || H5Aread(a, t, buf) < 0) st = vp_error_set(VP_ERR_FORMAT, "%s: cannot read attribute %s", shown, name);
        else snprintf(out, cap, "%s", buf);
        free(buf);
    }
    if (t >= 0) H5Tclose(t);
    if (a >= 0) H5Aclose(a);
    return st;
}

static vp_status get_names(hid_t f, const char *name, char (**out)[VP_NAME_MAX], hsize_t *n, const char *shown)
{
    hid_t t = name_type();
    void *p;
    vp_status st = get(f, name, t, VP_NAME_MAX, 1, n, &p, shown);
    H5Tclose(t);
    if (!st)
        for (hsize_t i = 0; i < *n; i++) ((char (*)[VP_NAME_MAX])p)[i][VP_NAME_MAX - 1] = '\0';
    *out = p;
    return st;
}

static vp_status get_table(hid_t f, const char *group, int sigma, vp_tissue_table *t, const char *shown)
{
    char path[64];
    snprintf(path, sizeof path, "%s/name", group);
    char (*names)[VP_NAME_MAX] = NULL;
    uint16_t *id = NULL;
    double *s = NULL;
    hsize_t n, n2 = 0, n3 = 0;
    vp_status st = get_names(f, path, &names, &n, shown);
    snprintf(path, sizeof path, "%s/id", group);
    if (!st) st = get(f, path, H5T_NATIVE_UINT16, 2, 1, &n2, (void **)&id, shown);
    snprintf(path, sizeof path, "%s/sigma_S_per_m", group);
    if (!st && sigma) st = get(f, path, H5T_NATIVE_DOUBLE, 8, 1, &n3, (void **)&s, shown);
    if (!st && (n2 != n || (sigma && n3 != n))) st = vp_error_set(VP_ERR_FORMAT, "%s: the %s datasets differ in length", shown, group);
    for (hsize_t i = 0; !st && i < n; i++) {
        vp_tissue row;
        memset(&row, 0, sizeof row);
        row.id = id[i];
        snprintf(row.name, sizeof row.name, "%s", names[i]);
        row.sigma = sigma ? s[i] : 0;
        st = vp_tissue_table_add(t, &row);
        if (st) st = vp_error_set(VP_ERR_FORMAT, "%s: %s row %llu: %s", shown, group, (unsigned long long)i, vp_error_message());
    }
    free(names), free(id), free(s);
    return st;
}

/* The stored box and the source volume's grid must agree: the same voxel size, and the box's
 * voxels on the source's lattice (the box is the solve domain's crop of it). */
static vp_status check_grids(const vp_leadfield *lf, const char *shown)
{
    for (int a = 0; a < 3; a++) {
        const double h = lf->src_spacing_mm[a], off = (lf->grid.origin_mm[a] - lf->src_origin_mm[a]) / h;
        if (lf->src_dims[a] < 1 || !(h > 0) || fabs(lf->grid.spacing_mm[a] - h) > 1e-6 * h)
            return vp_error_set(VP_ERR_FORMAT, "%s: the voxels' grid (spacing %g mm) is not the source volume's (%d voxels of %g mm "
                                "along axis %d)", shown, lf->grid.spacing_mm[a], lf->src_dims[a], h, a);
        if (!isfinite(off) || fabs(off - round(off)) > 1e-3)
            return vp_error_set(VP_ERR_FORMAT, "%s: the voxels' origin %g mm is not on the source volume's grid (origin %g mm, "
                                "spacing %g mm, axis %d)", shown, lf->grid.origin_mm[a], lf->src_origin_mm[a], h, a);
    }
    return VP_OK;
}

/* E of the bases marked in want (NULL: all) into lf->E, (n_el - 1) x nv x 3; the others are
 * left 0. Each basis is one contiguous hyperslab of /E. */
static vp_status read_E(hid_t f, vp_leadfield *lf, const uint8_t *want, const char *shown)
{
    const hsize_t nb = (hsize_t)lf->n_el - 1;
    if (H5Lexists(f, "E", H5P_DEFAULT) <= 0) return vp_error_set(VP_ERR_FORMAT, "%s: not a voxphantom leadfield (no dataset E)", shown);
    hid_t d = H5Dopen2(f, "E", H5P_DEFAULT);
    hid_t t = d < 0 ? -1 : H5Dget_type(d), s = d < 0 ? -1 : H5Dget_space(d);
    hsize_t de[3] = {0, 0, 0};
    vp_status st = t < 0 || s < 0 ? vp_error_set(VP_ERR_FORMAT, "%s: cannot open dataset E", shown) : VP_OK;
    if (!st && (H5Sget_simple_extent_ndims(s) != 3 || H5Sget_simple_extent_dims(s, de, NULL) < 0 || de[0] != nb ||
                de[1] != lf->nv || de[2] != 3))
        st = vp_error_set(VP_ERR_FORMAT, "%s: E is %llu x %llu x %llu, not %llu x %zu x 3", shown, (unsigned long long)de[0],
                          (unsigned long long)de[1], (unsigned long long)de[2], (unsigned long long)nb, lf->nv);
    if (!st) lf->half = H5Tget_class(t) == H5T_FLOAT && H5Tget_size(t) == 2;
    const size_t per = (size_t)lf->nv * 3;
    if (!st && (size_t)nb * per > ((size_t)1 << 34)) st = vp_error_set(VP_ERR_FORMAT, "%s: dataset E is too large", shown);
    uint16_t *h = NULL;
    const size_t nE = (size_t)nb * per;
    if (!st && !(lf->E = calloc(nE ? nE : 1, sizeof *lf->E)))
        st = vp_error_set(VP_ERR_MEM, "%s: out of memory for E", shown);
    if (!st && lf->half && !(h = malloc((per ? per : 1) * sizeof *h))) st = vp_error_set(VP_ERR_MEM, "%s: out of memory for E", shown);
    hid_t mt = lf->half ? half_type() : H5Tcopy(H5T_NATIVE_FLOAT);
    hsize_t cnt[3] = {1, (hsize_t)lf->nv, 3};
    hid_t ms = H5Screate_simple(3, cnt, NULL);
    for (hsize_t b = 0; !st && b < nb && per; b++) {
        if (want && !want[b]) continue;
        hsize_t start[3] = {b, 0, 0};
        float *dst = lf->E + (size_t)b * per;
        if (H5Sselect_hyperslab(s, H5S_SELECT_SET, start, NULL, cnt, NULL) < 0 ||
            H5Dread(d, mt, ms, s, H5P_DEFAULT, lf->half ? (void *)h : (void *)dst) < 0)
            st = vp_error_set(VP_ERR_FORMAT, "%s: cannot read dataset E (basis %llu)", shown, (unsigned long long)b);
        for (size_t i = 0; !st && lf->half && i < per; i++) dst[i] = from_half(h[i]);
    }
    free(h);
    H5Sclose(ms), H5Tclose(mt);
    if (s >= 0) H5Sclose(s);
    if (t >= 0) H5Tclose(t);
    if (d >= 0) H5Dclose(d);
    return st;
}

static vp_status read_all(hid_t f, vp_leadfield *lf, const char *const *only, int n_only, const char *shown)
{
    char fmt[64] = "";
    int version = 0;
    if (get_string_attr(f, "format", fmt, sizeof fmt, shown) || strcmp(fmt, VP_LEADFIELD_FORMAT) != 0)
        return vp_error_set(VP_ERR_FORMAT, "%s: not a voxphantom leadfield (no \"format\" attribute)", shown);
    vp_status st = get_attr(f, "version", H5T_NATIVE_INT, 1, &version, shown);
    if (!st && version != VP_LEADFIELD_VERSION)
        st = vp_error_set(VP_ERR_FORMAT, "%s: leadfield version %d, this voxphantom reads %d", shown, version, VP_LEADFIELD_VERSION);
    if (!st) st = get_attr(f, "basis_current_A", H5T_NATIVE_DOUBLE, 1, &lf->I0_A, shown);
    if (!st) st = get_string_attr(f, "source", lf->source, sizeof lf->source, shown);
    if (!st) st = get_string_attr(f, "pads", lf->pad, sizeof lf->pad, shown);
    if (!st) st = get_attr(f, "source_dims", H5T_NATIVE_INT, 3, lf->src_dims, shown);
    if (!st) st = get_attr(f, "source_spacing_mm", H5T_NATIVE_DOUBLE, 3, lf->src_spacing_mm, shown);
    if (!st) st = get_attr(f, "source_origin_mm", H5T_NATIVE_DOUBLE, 3, lf->src_origin_mm, shown);
    hsize_t ne = 0, d2[2], d1, dv[2], di[2], dt, dr;
    if (!st) st = get_names(f, "electrodes/name", &lf->name, &ne, shown);
    if (!st && (ne < 2 || ne > 100000)) st = vp_error_set(VP_ERR_FORMAT, "%s: %llu electrodes", shown, (unsigned long long)ne);
    lf->n_el = (int)ne;
    if (!st) st = get(f, "electrodes/position_mm", H5T_NATIVE_DOUBLE, 8, 2, d2, (void **)&lf->pos_mm, shown);
    if (!st) st = get(f, "electrodes/area_m2", H5T_NATIVE_DOUBLE, 8, 1, &d1, (void **)&lf->area_m2, shown);
    if (!st) st = get(f, "electrodes/voltage_V", H5T_NATIVE_DOUBLE, 8, 2, dv, (void **)&lf->V, shown);
    if (!st && (d2[0] != ne || d2[1] != 3 || d1 != ne || dv[0] != ne - 1 || dv[1] != ne))
        st = vp_error_set(VP_ERR_FORMAT, "%s: the electrode datasets disagree with %llu electrodes", shown, (unsigned long long)ne);
    if (!st) st = get(f, "voxels/ijk", H5T_NATIVE_INT32, 4, 2, di, (void **)&lf->ijk, shown);
    if (!st) st = get(f, "voxels/tissue", H5T_NATIVE_UINT16, 2, 1, &dt, (void **)&lf->tissue, shown);
    if (!st && H5Lexists(f, "voxels/region", H5P_DEFAULT) > 0)
        st = get(f, "voxels/region", H5T_NATIVE_UINT16, 2, 1, &dr, (void **)&lf->region, shown);
    else dr = dt;
    if (!st && (di[1] != 3 || dt != di[0] || dr != di[0])) st = vp_error_set(VP_ERR_FORMAT, "%s: the voxel datasets differ in length", shown);
    lf->nv = st ? 0 : (size_t)di[0];
    if (!st) {
        hid_t g = H5Gopen2(f, "voxels", H5P_DEFAULT);
        int dims[3];
        st = g < 0 ? vp_error_set(VP_ERR_FORMAT, "%s: no group voxels", shown) : VP_OK;
        if (!st) st = get_attr(g, "grid_dims", H5T_NATIVE_INT, 3, dims, shown);
        if (!st) st = get_attr(g, "spacing_mm", H5T_NATIVE_DOUBLE, 3, lf->grid.spacing_mm, shown);
        if (!st) st = get_attr(g, "origin_mm", H5T_NATIVE_DOUBLE, 3, lf->grid.origin_mm, shown);
        if (g >= 0) H5Gclose(g);
        if (!st) lf->grid.nx = dims[0], lf->grid.ny = dims[1], lf->grid.nz = dims[2];
        for (int a = 0; !st && a < 3; a++)
            if (dims[a] < 1 || dims[a] > 100000 || !(lf->grid.spacing_mm[a] > 0))
                st = vp_error_set(VP_ERR_FORMAT, "%s: voxels: grid %d x %d x %d, spacing %g mm", shown, dims[0], dims[1], dims[2],
                                  lf->grid.spacing_mm[a]);
    }
    for (size_t v = 0; !st && v < lf->nv; v++) {
        const int32_t *p = lf->ijk + 3 * v;
        if (p[0] < 0 || p[1] < 0 || p[2] < 0 || p[0] >= lf->grid.nx || p[1] >= lf->grid.ny || p[2] >= lf->grid.nz)
            st = vp_error_set(VP_ERR_FORMAT, "%s: voxel %zu (%d, %d, %d) lies outside the grid", shown, v, p[0], p[1], p[2]);
    }
    if (!st) st = get_table(f, "tissues", 1, &lf->tissues, shown);
    if (!st && H5Lexists(f, "regions", H5P_DEFAULT) > 0) st = get_table(f, "regions", 0, &lf->regions, shown);
    for (size_t v = 0; !st && v < lf->nv; v++)
        if (!vp_tissue_table_find_id(&lf->tissues, lf->tissue[v]))
            st = vp_error_set(VP_ERR_FORMAT, "%s: voxel %zu has tissue %u, which the tissue table lacks", shown, v, lf->tissue[v]);
    if (!st) st = check_grids(lf, shown);
    uint8_t *want = NULL;
    if (!st && only) {
        if (!(want = calloc((size_t)lf->n_el, 1))) st = vp_error_set(VP_ERR_MEM, "%s: out of memory", shown);
        for (int e = 0; !st && e < lf->n_el - 1; e++)
            for (int q = 0; q < n_only; q++) want[e] |= strcasecmp(lf->name[e], only[q]) == 0;
    }
    if (!st) st = read_E(f, lf, want, shown);
    free(want);
    return st;
}

vp_status vp_leadfield_h5_read(const char *path, const char *const *only, int n_only, vp_leadfield *lf)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* our one-line messages replace the library's stack dumps */
    if (H5Fis_hdf5(path) <= 0) {
        FILE *fp = fopen(path, "rb");
        if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open", path);
        fclose(fp);
        return vp_error_set(VP_ERR_FORMAT, "%s: not an HDF5 file", path);
    }
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) return vp_error_set(VP_ERR_FORMAT, "%s: cannot open as HDF5", path);
    vp_status st = read_all(f, lf, only, n_only, path);
    H5Fclose(f);
    return st;
}
