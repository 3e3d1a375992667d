/* The libFuzzer entry of every target in targets.def: the binary fuzz_NAME is this file built
 * with VP_FUZZ_ENTRY=fuzz_NAME. Targets feed the input to our public readers only; a reader must
 * return (any status) without a crash, leak, hang or huge allocation, and leave nothing to free
 * when it fails. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <zlib.h>

#include "fuzz_file.h"
#include "vp_all_headers.h" /* generated: every public header of the library */

#define VP_FUZZ_FILE(name, file, type, read, free_)                                                    \
    __attribute__((unused)) static int fuzz_##name(const uint8_t *d, size_t n)                         \
    {                                                                                                 \
        type x;                                                                                       \
        memset(&x, 0, sizeof x);                                                                      \
        if (read(vp_fuzz_file(file, d, n), &x) == VP_OK) free_(&x);                                   \
        return 0;                                                                                     \
    }
#define VP_FUZZ_CUSTOM(name)
#include "targets.def"
#undef VP_FUZZ_FILE
#undef VP_FUZZ_CUSTOM

static void read_labels(const char *path)
{
    vp_labels v;
    if (vp_labels_read(path, NULL, &v) == VP_OK) vp_labels_free(&v);
}

__attribute__((unused)) static int fuzz_nifti(const uint8_t *d, size_t n)
{
    read_labels(vp_fuzz_file("in.nii", d, n));
    return 0;
}

/* The input is the uncompressed file (mutations then reach the header and the extension); one
 * that already starts with the gzip magic is passed as it is, so corrupt streams are tried too. */
__attribute__((unused)) static int fuzz_nifti_gz(const uint8_t *d, size_t n)
{
    if (n >= 2 && d[0] == 0x1f && d[1] == 0x8b) {
        read_labels(vp_fuzz_file("in.nii.gz", d, n));
        return 0;
    }
    z_stream z;
    memset(&z, 0, sizeof z);
    if (deflateInit2(&z, 1, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) abort();
    uLong cap = deflateBound(&z, (uLong)n) + 32;
    uint8_t *gz = malloc(cap);
    if (!gz) abort();
    z.next_in = (Bytef *)d, z.avail_in = (uInt)n, z.next_out = gz, z.avail_out = (uInt)cap;
    if (deflate(&z, Z_FINISH) != Z_STREAM_END) abort();
    read_labels(vp_fuzz_file("in.nii.gz", gz, z.total_out));
    deflateEnd(&z);
    free(gz);
    return 0;
}

/* The voxphantom JSON document of a NIfTI extension or a .vdb's metadata, parsed directly. */
__attribute__((unused)) static int fuzz_nifti_json(const uint8_t *d, size_t n)
{
    char *text = malloc(n + 1);
    if (!text) abort();
    memcpy(text, d, n);
    text[n] = '\0';
    vp_labels v;
    vp_labels_init(&v);
    vp_meta_info info;
    vp_meta_from_json(text, "in.json", &v, &info);
    vp_labels_free(&v);
    vp_tissue_table t;
    vp_tissue_table_init(&t);
    vp_table_from_json(text, "in.json", &t);
    vp_tissue_table_free(&t);
    free(text);
    return 0;
}

/* Analyze 7.5: the first 348 bytes are the .hdr, the rest the .img. */
__attribute__((unused)) static int fuzz_analyze(const uint8_t *d, size_t n)
{
    size_t h = n < 348 ? n : 348;
    vp_fuzz_file("in.img", d + h, n - h);
    read_labels(vp_fuzz_file("in.hdr", d, h));
    return 0;
}

__attribute__((unused)) static int fuzz_mha(const uint8_t *d, size_t n)
{
    read_labels(vp_fuzz_file("in.mha", d, n));
    return 0;
}

/* MetaImage header + data file: the header up to the first NUL byte, the rest is in.raw (the
 * seeds say ElementDataFile = in.raw). */
__attribute__((unused)) static int fuzz_mhd(const uint8_t *d, size_t n)
{
    const uint8_t *nul = memchr(d, 0, n);
    size_t h = nul ? (size_t)(nul - d) : n;
    vp_fuzz_file("in.raw", nul ? nul + 1 : d + n, nul ? n - h - 1 : 0);
    read_labels(vp_fuzz_file("in.mhd", d, h));
    return 0;
}

__attribute__((unused)) static int fuzz_vti(const uint8_t *d, size_t n)
{
    read_labels(vp_fuzz_file("in.vti", d, n));
    return 0;
}

__attribute__((unused)) static int fuzz_vdb(const uint8_t *d, size_t n)
{
    read_labels(vp_fuzz_file("in.vdb", d, n));
    return 0;
}

__attribute__((unused)) static int fuzz_montage(const uint8_t *d, size_t n)
{
    vp_solve_config c;
    vp_solve_config_default(&c);
    vp_electrode_spec e;
    vp_electrode_spec_default(&e);
    if (vp_montage_read(vp_fuzz_file("in.json", d, n), &e.pad, &c) == VP_OK) vp_montage_check(&c);
    vp_solve_config_free(&c);
    return 0;
}

__attribute__((unused)) static int fuzz_seg_config(const uint8_t *d, size_t n)
{
    vp_seg_config c;
    vp_seg_config_init(&c);
    vp_seg_config_read(vp_fuzz_file("in.json", d, n), &c);
    vp_seg_config_free(&c);
    return 0;
}

/* Polygons name tissues of a table: the study's Table 5.1 as shipped. */
__attribute__((unused)) static int fuzz_polygons(const uint8_t *d, size_t n)
{
    static vp_tissue_table t;
    static int loaded;
    if (!loaded) {
        if (vp_tissue_table_read_shipped("tissues_table51.tsv", &t)) abort();
        loaded = 1;
    }
    vp_polyset ps;
    if (vp_polyset_read(vp_fuzz_file("in.json", d, n), &t, &ps) == VP_OK) vp_polyset_free(&ps);
    return 0;
}

/* A sweep spec names tissues of the volume it runs on: the study's Table 5.1 as shipped. */
__attribute__((unused)) static int fuzz_sweep(const uint8_t *d, size_t n)
{
    static vp_tissue_table t;
    static int loaded;
    if (!loaded) {
        if (vp_tissue_table_read_shipped("tissues_table51.tsv", &t)) abort();
        loaded = 1;
    }
    vp_sweep_spec s;
    memset(&s, 0, sizeof s);
    if (vp_sweep_spec_read(vp_fuzz_file("in.json", d, n), &t, &s) == VP_OK) vp_sweep_spec_free(&s);
    return 0;
}

/* A VHP frame has one valid size (2048 x 1216 x 3 bytes): an input whose first byte is odd is
 * tiled to exactly that size, so the decoding path runs too; the others test the size checks. */
__attribute__((unused)) static int fuzz_vhp_raw(const uint8_t *d, size_t n)
{
    const size_t full = (size_t)3 * VP_VHP_RAW_W * VP_VHP_RAW_H;
    static uint8_t *frame;
    const char *path;
    if (n > 1 && (d[0] & 1)) {
        if (!frame && !(frame = malloc(full))) abort();
        for (size_t q = 0; q < full; q += n - 1) memcpy(frame + q, d + 1, full - q < n - 1 ? full - q : n - 1);
        path = vp_fuzz_file("in.raw", frame, full);
    } else path = vp_fuzz_file("in.raw", d, n);
    vp_image img;
    if (vp_image_read(path, &img) == VP_OK) vp_image_free(&img);
    return 0;
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc, (void)argv;
    vp_log_set_level(VP_LOG_ERROR);
    /* Dense label volumes are as large as their header says (a tiny .vdb can describe a huge
     * sparse grid of air). Inputs are a few KB: a million voxels exercises every path of a reader
     * and keeps each input fast and far under libFuzzer's memory limit. */
    setenv("VP_MAX_VOXELS", "1000000", 0);
    /* One empty input before the clock starts: libraries that initialise on first use
     * (OpenImageIO's plugins, DCMTK's dictionary under its DICOM reader: seconds) do it here,
     * not inside the first input's 5 s. */
    VP_FUZZ_ENTRY((const uint8_t *)"", 0);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n)
{
    return VP_FUZZ_ENTRY(d, n);
}
