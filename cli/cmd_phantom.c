/* `voxphantom phantom sphere|head`: the built-in phantoms (voxelize/vp_phantom.h) written in any
 * label format, with a short summary of what was written. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp_cli.h"
#include "vp_labels_io.h"
#include "vp_phantom.h"
#include "vp_vdb.h"

static const vp_opt_def opts[] = {
    {"output", 'o', "OUT", "label file to write (.vdb .nii .nii.gz .mha .vti)", NULL, VP_OPT_REQUIRED},
    {"res", 'r', "MM", "voxel size in mm, 0.05 to 50", "1"},
    {"radii", 0, "R1,R2,..", "sphere: outer radii of the shells in mm, innermost first", "85,90,95"},
    {"sigma", 0, "S1,S2,..", "sphere: conductivity of each shell in S/m", "0.33,0.0042,0.33"},
    {"names", 0, "N1,N2,..", "sphere: tissue names of the shells (default brain,skull,scalp for 3 shells, "
                             "brain,csf,skull,scalp for 4, else shell1..N)"},
    VP_OPT_END};

/* Splits "a,b,c" into at most max names inside buf. */
static int split_names(char *buf, char **names, int max)
{
    int n = 0;
    for (char *tok = strtok(buf, ","); tok && n < max + 1; tok = strtok(NULL, ",")) {
        if (n < max) names[n] = tok;
        n++;
    }
    return n;
}

static vp_status make_sphere(const vp_cmd *cmd, vp_opts *o, double res, vp_labels *v, int *usage)
{
    double radii[VP_PHANTOM_MAX_SHELLS], sigma[VP_PHANTOM_MAX_SHELLS];
    int nr = 0, ns = 0;
    vp_status s; /* the defaults come from the option table */
    if ((s = vp_opts_doubles(o, "radii", radii, VP_PHANTOM_MAX_SHELLS, &nr))) return s;
    if ((s = vp_opts_doubles(o, "sigma", sigma, VP_PHANTOM_MAX_SHELLS, &ns))) return s;
    if (nr != ns) {
        *usage = vp_cli_usage_error(cmd, "--radii has %d values but --sigma has %d", nr, ns);
        return VP_ERR_ARG;
    }
    char buf[4096], *names[VP_PHANTOM_MAX_SHELLS];
    const char *names_opt = vp_opts_get(o, "names");
    if (names_opt) {
        snprintf(buf, sizeof buf, "%s", names_opt);
        int nn = split_names(buf, names, VP_PHANTOM_MAX_SHELLS);
        if (nn != nr) {
            *usage = vp_cli_usage_error(cmd, "--names has %d names but there are %d shells", nn, nr);
            return VP_ERR_ARG;
        }
    }
    return vp_phantom_sphere(radii, sigma, names_opt ? (const char *const *)names : NULL, nr, res, v);
}

/* counts[id]: voxels of each label (65536 entries). */
static void print_summary(const char *kind, const char *path, const vp_labels *v, const uint64_t *counts)
{
    const vp_grid *g = &v->grid;
    size_t n = vp_grid_count(g);
    double ml = vp_grid_voxel_mm3(g) / 1000.0;
    printf("%s phantom: %d x %d x %d voxels of %g mm (%zu voxels, %.0f mL of tissue) -> %s\n", kind, g->nx, g->ny,
           g->nz, g->spacing_mm[0], n, (double)(n - counts[0]) * ml, path);
    printf("%-14s %4s %12s %10s\n", "tissue", "id", "volume_mL", "sigma_S/m");
    for (int i = 0; i < v->tissues.n; i++) {
        const vp_tissue *t = &v->tissues.rows[i];
        if (!counts[t->id]) continue;
        printf("%-14s %4u %12.1f %10.4g\n", t->name, (unsigned)t->id, (double)counts[t->id] * ml, t->sigma);
    }
}

/* The head phantom into a .vdb slab by slab as it is made, never the whole dense volume. Its grid
 * and tables are known only inside vp_phantom_head_stream, before its first slice: the first
 * slice opens the writer. */
typedef struct {
    vp_vdb_writer *w;
    const char *out;
    const vp_labels *meta;
    uint64_t *counts;
} stream_ctx;

static vp_status stream_slice(void *ctx, int k, const uint16_t *labels, const uint16_t *regions)
{
    stream_ctx *c = ctx;
    vp_status st;
    if (!c->w && (st = vp_vdb_writer_open(&c->w, c->out, &c->meta->grid, &c->meta->tissues))) return st;
    const size_t plane = (size_t)c->meta->grid.nx * c->meta->grid.ny;
    for (size_t i = 0; i < plane; i++) c->counts[labels[i]]++;
    return vp_vdb_writer_slice(c->w, k, labels, regions);
}

static vp_status write_head_vdb(const char *out, double res, vp_labels *meta, uint64_t *counts)
{
    stream_ctx c = {NULL, out, meta, counts};
    vp_status s = vp_phantom_head_stream(res, meta, stream_slice, &c);
    if (s) {
        vp_vdb_writer_abort(c.w);
        return s;
    }
    return vp_vdb_writer_close(c.w, meta);
}

static int run(const vp_cmd *cmd, vp_opts *o)
{
    if (o->n_pos != 1 || (strcmp(o->pos[0], "sphere") != 0 && strcmp(o->pos[0], "head") != 0))
        return vp_cli_usage_error(cmd, "expected the phantom kind: sphere or head");
    const char *out = vp_opts_get(o, "output");
    if (!out) return vp_cli_usage_error(cmd, "missing -o OUT");
    vp_format fmt = vp_format_from_path(out);
    if (fmt == VP_FMT_UNKNOWN || fmt == VP_FMT_ANALYZE)
        return vp_cli_usage_error(cmd, "%s: unknown output format (use .vdb .nii .nii.gz .mha .vti)", out);
    double res = 1.0;
    if (vp_opts_double(o, "res", &res)) return vp_cli_fail(cmd);
    uint64_t *counts = calloc(65536, sizeof *counts);
    if (!counts) {
        vp_error_set(VP_ERR_MEM, "out of memory");
        return vp_cli_fail(cmd);
    }
    vp_labels v;
    vp_labels_init(&v);
    int usage = 0;
    vp_status s;
    if (strcmp(o->pos[0], "head") == 0 && fmt == VP_FMT_VDB) {
        s = write_head_vdb(out, res, &v, counts);
    } else {
        s = strcmp(o->pos[0], "sphere") == 0 ? make_sphere(cmd, o, res, &v, &usage) : vp_phantom_head(res, &v);
        if (!s && !usage) {
            vp_labels_histogram(v.labels, vp_grid_count(&v.grid), counts);
            s = vp_labels_write(out, &v);
        }
    }
    if (!s && !usage) print_summary(o->pos[0], out, &v, counts);
    vp_labels_free(&v);
    free(counts);
    if (usage) return usage;
    return s ? vp_cli_fail(cmd) : 0;
}

const vp_cmd vp_cmd_phantom = {
    "phantom", "phantom sphere|head [--res MM] [--radii ..] [--sigma ..] [--names ..] -o OUT",
    "built-in phantoms: concentric spheres, procedural head-neck-shoulders",
    "sphere: concentric shells centred at the origin; a voxel takes the shell its centre falls in.\n"
    "  Landmarks nasion, inion, preauricular_left/right and vertex lie on the outer sphere.\n"
    "head: adult head, neck and shoulders with the tissues of the study's tDCS model (Table 5.1:\n"
    "  skin, fat, muscle, skull, jaw, spine, scapula, humerus, csf, grey and white matter,\n"
    "  cerebellum, ventricles, eye, tongue, sinus, lung, trachea, aorta, vena cava), cortex regions\n"
    "  (frontal, parietal, occipital, temporal, motor, somatosensory) and landmarks (nasion, inion,\n"
    "  preauricular_left/right, vertex, shoulder_left/right). The same anatomy at every --res.\n"
    "  Into a .vdb the head is written slab by slab as it is made, never whole, so resolutions whose\n"
    "  dense volume exceeds memory work (0.25 mm: 3.6e9 voxels in about 128 MB of slabs plus the\n"
    "  sparse grid and the level sets).\n"
    "Both grids have voxel centres at (k + 1/2) * res mm, symmetric about the origin (RAS+ mm).\n"
    "See docs/phantoms.md.",
    opts, run};
