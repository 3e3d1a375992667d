/* Writing a set of tissue surfaces into a folder, all or nothing (core/vp_outdir.h): one file per
 * surface and format, optionally one file of them all per format, and NASTRAN files as they will be
 * read back: rounded to their decimals, checked again, and healed when the rounding broke them. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "vp_log.h"
#include "vp_outdir.h"
#include "vp_surface.h"

vp_surfaces_write_opts vp_surfaces_write_defaults(void)
{
    vp_surfaces_write_opts o = {{VP_MESH_FMT_STL}, 1, vp_mesh_write_defaults(), 0};
    return o;
}

/* A copy of m rounded to the NASTRAN decimals and checked again; healed and rounded again when the
 * rounding broke it. defects_left: what the last check still finds. */
static vp_status nastran_ready(const vp_mesh *m, int decimals, vp_mesh *out, int64_t *defects_left)
{
    vp_status s = vp_mesh_copy(out, m);
    if (s) return s;
    vp_mesh_round(out, decimals);
    vp_mesh_report r;
    if ((s = vp_mesh_check(out, &r))) return s;
    *defects_left = vp_mesh_report_defects(&r);
    if (*defects_left) {
        vp_log_warn("surface %s: %lld defect(s) after rounding to %d decimals; healing", m->name,
                    (long long)*defects_left, decimals);
        vp_heal_opts ho = vp_heal_defaults();
        ho.merge_tol_mm = 0.5 * pow(10.0, -decimals);
        ho.min_component_frac = 0;
        if ((s = vp_mesh_heal(out, &ho, NULL))) return s;
        vp_mesh_round(out, decimals);
        if ((s = vp_mesh_check(out, &r))) return s;
        *defects_left = vp_mesh_report_defects(&r);
    }
    return VP_OK;
}

/* One file of the set: ms[0..n) (one surface, or all of them into one file) as dir/name.EXT in
 * the temporary folder d; a NASTRAN file's remaining defects are added to *nas_left when counted. */
static vp_status write_one(const vp_outdir *d, const char *name, vp_mesh_format f, const vp_mesh *ms, int n,
                           const vp_mesh_write_opts *wo, int64_t *nas_left)
{
    char file[4096], path[8200];
    snprintf(file, sizeof file, "%s.%s", name, vp_mesh_format_ext(f));
    vp_status s = vp_outdir_path(d, file, path, sizeof path);
    if (s) return s;
    if (f != VP_MESH_FMT_NASTRAN) return vp_mesh_write_many(path, ms, n, wo);
    vp_mesh *r = calloc((size_t)n, sizeof(vp_mesh));
    int64_t left = 0, sum = 0;
    s = r ? VP_OK : vp_error_set(VP_ERR_MEM, "out of memory");
    for (int i = 0; i < n && !s; i++) s = nastran_ready(&ms[i], wo->nas_decimals, &r[i], &left), sum += left;
    if (!s) s = vp_mesh_write_many(path, r, n, wo);
    if (!s && nas_left) {
        *nas_left += sum;
        if (sum)
            vp_log_warn("surface: %s/%s keeps %lld defect(s) at %d decimals", d->target, file, (long long)sum,
                        wo->nas_decimals);
    }
    for (int i = 0; r && i < n; i++) vp_mesh_free(&r[i]);
    free(r);
    return s;
}

vp_status vp_surfaces_write(const vp_mesh *ms, int n, const char *dir, const vp_surfaces_write_opts *opts,
                            int64_t *nas_defects)
{
    vp_surfaces_write_opts o = opts ? *opts : vp_surfaces_write_defaults();
    int64_t left = 0;
    vp_outdir d;
    vp_status s = vp_outdir_begin(&d, dir, VP_OUTDIR_MERGE, NULL);
    if (s) return s;
    for (int i = 0; i < n && !s; i++)
        for (int k = 0; k < o.n_formats && !s; k++) s = write_one(&d, ms[i].name, o.formats[k], &ms[i], 1, &o.write, &left);
    /* (the combined NASTRAN file's defects are those of the surfaces' own files, counted above) */
    for (int k = 0; o.combined && k < o.n_formats && !s; k++) s = write_one(&d, "tissues", o.formats[k], ms, n, &o.write, NULL);
    if (!s) s = vp_outdir_commit(&d);
    if (s) vp_outdir_abort(&d);
    if (!s && nas_defects) *nas_defects = left;
    return s;
}
