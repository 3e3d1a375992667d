/* Float fields written as NIfTI-1 slab by slab, so that no writer holds a whole field: a .nii file
 * takes each component's slab at its offset; a .nii.gz file is a sequence of gzip members (the
 * header, then one per slab and component), which gzip readers (zlib's gzread in libniftiio,
 * Python's gzip in nibabel) read as one stream (RFC 1952, section 2.2). The NIfTI vector layout
 * puts the component slowest, so components 1 and 2 go to side files appended at the end. The
 * members come from libdeflate, whose level 1 compressed the 1 mm head's |E| and phi slabs 2-3
 * times faster than zlib's level 1 and 1-2% smaller (one-shot buffers: a slab is in memory). A
 * slab's members are one per slice and component, compressed on all threads (one compressor
 * each) when the caller is not in a parallel region, then written in order. */
#include <errno.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <libdeflate.h>

#include "vp_atomic.h"
#include "vp_fields_io.h"
#include "vp_nifti_common.h"

struct vp_nifti_stream {
    vp_atomic main;
    FILE *side[3];        /* .nii.gz: components 1, 2 (side[1], side[2]) */
    char side_path[3][4200];
    int gz, level, ncomp;
    size_t nxy, nvox;
    int nz, k;            /* slices in all, slices written */
    float *buf;           /* .nii: one component of one slab; .nii.gz: one slice per thread */
    unsigned char *zbuf;  /* .nii.gz: the members of one slab, zstride bytes apart */
    size_t *zlen;         /* their sizes */
    size_t cap, zcap, zstride;
    int nthr;             /* compressors */
    struct libdeflate_compressor **dc;
};

static vp_status write_bytes(vp_nifti_stream *s, FILE *fp, const void *data, size_t n)
{
    if (fwrite(data, 1, n, fp) != n)
        return vp_error_set(VP_ERR_IO, "%s: cannot write: %s", s->main.target, strerror(errno));
    return VP_OK;
}

/* The header's member (the slabs' come from vp_nifti_stream_slab). */
static vp_status put_member(vp_nifti_stream *s, FILE *fp, const void *data, size_t n)
{
    unsigned char z[2 * VP_NIFTI_HEADER_BYTES + 64];
    if (libdeflate_gzip_compress_bound(s->dc[0], n) > sizeof z)
        return vp_error_set(VP_ERR_INTERNAL, "%s: header member too large", s->main.target);
    size_t out = libdeflate_gzip_compress(s->dc[0], data, n, z, sizeof z);
    if (!out) return vp_error_set(VP_ERR_IO, "%s: compression failed", s->main.target);
    return write_bytes(s, fp, z, out);
}

static void free_stream(vp_nifti_stream *s)
{
    for (int t = 0; s->dc && t < s->nthr; t++)
        if (s->dc[t]) libdeflate_free_compressor(s->dc[t]);
    free(s->dc), free(s->buf), free(s->zbuf), free(s->zlen), free(s);
}

vp_status vp_nifti_stream_open(vp_nifti_stream **out, const char *path, const vp_grid *grid, int ncomp,
                               const char *description, int level)
{
    *out = NULL;
    size_t len = strlen(path);
    int gz = len > 7 && strcmp(path + len - 7, ".nii.gz") == 0;
    if (!gz && !(len > 4 && strcmp(path + len - 4, ".nii") == 0))
        return vp_error_set(VP_ERR_ARG, "%s: NIfTI output needs the extension .nii or .nii.gz", path);
    if (!vp_grid_valid(grid) || (ncomp != 1 && ncomp != 3))
        return vp_error_set(VP_ERR_ARG, "%s: invalid grid or %d components", path, ncomp);
    vp_nifti_stream *s = calloc(1, sizeof *s);
    if (!s) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    s->gz = gz, s->ncomp = ncomp, s->level = level < 1 ? 1 : (level > 9 ? 9 : level);
    s->nxy = (size_t)grid->nx * (size_t)grid->ny, s->nvox = s->nxy * (size_t)grid->nz, s->nz = grid->nz;
    vp_status st = vp_atomic_fopen(&s->main, path);
    if (st) {
        free(s);
        return st;
    }
    nifti_image *nim = vp_nifti_new_header(grid, DT_FLOAT32, ncomp, description);
    if (!nim) {
        vp_nifti_stream_abort(s);
        return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    }
    if (ncomp == 3) nim->intent_code = NIFTI_INTENT_VECTOR;
    if (description) snprintf(nim->intent_name, sizeof nim->intent_name, "%s", description);
    unsigned char hdr[VP_NIFTI_HEADER_BYTES];
    vp_nifti_header_bytes(nim, hdr);
    nifti_image_free(nim);
    if (gz) {
        s->nthr = omp_in_parallel() ? 1 : omp_get_max_threads();
        if ((s->dc = calloc((size_t)s->nthr, sizeof *s->dc)))
            for (int t = 0; t < s->nthr && s->dc; t++)
                if (!(s->dc[t] = libdeflate_alloc_compressor(s->level))) s->nthr = t; /* (fewer threads then) */
        if (s->dc && s->nthr) {
            s->zstride = libdeflate_gzip_compress_bound(s->dc[0], s->nxy * sizeof(float));
            s->buf = malloc((size_t)s->nthr * s->nxy * sizeof *s->buf);
        }
        if (!s->buf) st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
        if (!st) st = put_member(s, s->main.fp, hdr, sizeof hdr);
        for (int c = 1; c < ncomp && !st; c++) {
            snprintf(s->side_path[c], sizeof s->side_path[c], "%s.c%d", s->main.tmp, c);
            if (!(s->side[c] = fopen(s->side_path[c], "wb")))
                st = vp_error_set(VP_ERR_IO, "%s: cannot create: %s", s->side_path[c], strerror(errno));
        }
    } else if (fwrite(hdr, 1, sizeof hdr, s->main.fp) != sizeof hdr) {
        st = vp_error_set(VP_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
    }
    if (st) {
        vp_nifti_stream_abort(s);
        return st;
    }
    *out = s;
    return VP_OK;
}

/* The slab's members, one per slice and component, on up to s->nthr threads; then in order to
 * the main and side files. */
static vp_status slab_gz(vp_nifti_stream *s, const float *data, int nk)
{
    const size_t nm = (size_t)s->ncomp * (size_t)nk;
    if (nm * s->zstride > s->zcap) {
        unsigned char *z = realloc(s->zbuf, nm * s->zstride);
        size_t *l = realloc(s->zlen, nm * sizeof *l);
        if (z) s->zbuf = z;
        if (l) s->zlen = l;
        if (!z || !l) return vp_error_set(VP_ERR_MEM, "%s: out of memory", s->main.target);
        s->zcap = nm * s->zstride;
    }
    const int nthr = omp_in_parallel() ? 1 : s->nthr;
#pragma omp parallel for schedule(dynamic, 1) num_threads(nthr)
    for (size_t m = 0; m < nm; m++) {
        const int t = omp_get_thread_num();
        const size_t c = m / (size_t)nk, z = m % (size_t)nk;
        const float *slice = data + (size_t)s->ncomp * s->nxy * z;
        if (s->ncomp > 1) { /* the component's slice, contiguous */
            float *b = s->buf + (size_t)t * s->nxy;
            for (size_t q = 0; q < s->nxy; q++) b[q] = slice[(size_t)s->ncomp * q + c];
            slice = b;
        }
        s->zlen[m] = libdeflate_gzip_compress(s->dc[t], slice, s->nxy * sizeof(float), s->zbuf + m * s->zstride,
                                              s->zstride);
    }
    for (size_t m = 0; m < nm; m++) {
        if (!s->zlen[m]) return vp_error_set(VP_ERR_IO, "%s: compression failed", s->main.target);
        vp_status st = write_bytes(s, m < (size_t)nk ? s->main.fp : s->side[m / (size_t)nk], s->zbuf + m * s->zstride,
                                   s->zlen[m]);
        if (st) return st;
    }
    return VP_OK;
}

vp_status vp_nifti_stream_slab(vp_nifti_stream *s, const float *data, int nk)
{
    if (nk <= 0 || s->k + nk > s->nz)
        return vp_error_set(VP_ERR_ARG, "%s: slab of %d slices after %d of %d", s->main.target, nk, s->k, s->nz);
    if (s->gz) {
        vp_status st = slab_gz(s, data, nk);
        if (!st) s->k += nk;
        return st;
    }
    const size_t nv = s->nxy * (size_t)nk;
    if (s->ncomp > 1 && nv > s->cap) {
        float *b = realloc(s->buf, nv * sizeof *b);
        if (!b) return vp_error_set(VP_ERR_MEM, "%s: out of memory", s->main.target);
        s->buf = b, s->cap = nv;
    }
    for (int c = 0; c < s->ncomp; c++) {
        const float *comp = data;
        if (s->ncomp > 1) {
            for (size_t q = 0; q < nv; q++) s->buf[q] = data[(size_t)s->ncomp * q + (size_t)c];
            comp = s->buf;
        }
        long off = (long)(VP_NIFTI_HEADER_BYTES + ((size_t)c * s->nvox + s->nxy * (size_t)s->k) * sizeof(float));
        vp_status st = fseek(s->main.fp, off, SEEK_SET) == 0 && fwrite(comp, sizeof(float), nv, s->main.fp) == nv
                           ? VP_OK
                           : vp_error_set(VP_ERR_IO, "%s: cannot write: %s", s->main.target, strerror(errno));
        if (st) return st;
    }
    s->k += nk;
    return VP_OK;
}

vp_status vp_nifti_stream_close(vp_nifti_stream *s)
{
    vp_status st = s->k == s->nz ? VP_OK
                                 : vp_error_set(VP_ERR_ARG, "%s: %d of %d slices written", s->main.target, s->k, s->nz);
    for (int c = 1; c < s->ncomp && s->gz && !st; c++) { /* append the side members */
        if (fclose(s->side[c]) != 0 || !(s->side[c] = fopen(s->side_path[c], "rb"))) {
            st = vp_error_set(VP_ERR_IO, "%s: cannot reread: %s", s->side_path[c], strerror(errno));
            break;
        }
        char chunk[1 << 16];
        size_t got;
        while (!st && (got = fread(chunk, 1, sizeof chunk, s->side[c])) > 0)
            if (fwrite(chunk, 1, got, s->main.fp) != got)
                st = vp_error_set(VP_ERR_IO, "%s: cannot write: %s", s->main.target, strerror(errno));
    }
    if (st) {
        vp_nifti_stream_abort(s);
        return st;
    }
    for (int c = 1; c < 3; c++)
        if (s->side[c]) fclose(s->side[c]), remove(s->side_path[c]);
    st = vp_atomic_commit(&s->main);
    free_stream(s);
    return st;
}

void vp_nifti_stream_abort(vp_nifti_stream *s)
{
    if (!s) return;
    for (int c = 1; c < 3; c++)
        if (s->side[c]) fclose(s->side[c]), remove(s->side_path[c]);
    vp_atomic_abort(&s->main);
    free_stream(s);
}
