/* Round trips of a label volume through every readable format: .nii, .nii.gz and .vdb keep labels
 * and regions bit-exact, geometry to 1e-6 mm, tissue and region tables, landmarks and provenance;
 * .mha keeps labels, geometry and (through BASE.tissues.tsv) the tissue table; .vti also the
 * regions. The head phantom's level sets come back from .vdb (stored as half floats) within
 * half-float rounding at every voxel of every field. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "io_test_volume.h"
#include "vp_labels_io.h"
#include "vp_phantom.h"

static void roundtrip(const vp_labels *v, const char *path)
{
    fprintf(stderr, "round trip %s\n", path);
    VP_CHECK_OK(vp_labels_write(path, v));
    vp_labels r;
    VP_CHECK_OK(vp_labels_read(path, NULL, &r));
    io_test_same(v, &r, 1);
    vp_labels_free(&r);
}

/* every field's value at every voxel, written and read back (tiles, leaves and the outside value) */
static void geometry_roundtrip(void)
{
    vp_labels v, r;
    VP_CHECK_OK(vp_phantom_head(4.0, &v));
    if (vp_test_failures || !v.geometry) {
        VP_CHECK(v.geometry != NULL);
        return;
    }
    VP_CHECK_OK(vp_labels_write("rt_head.vdb", &v));
    VP_CHECK_OK(vp_labels_read("rt_head.vdb", NULL, &r));
    if (vp_test_failures) return;
    const vp_geometry *a = v.geometry, *b = r.geometry;
    VP_CHECK(b && b->n_field == a->n_field && b->n_rule == a->n_rule);
    if (!b || b->n_field != a->n_field) return;
    for (int f = 0; f < a->n_field; f++) VP_CHECK(strcmp(a->field[f].name, b->field[f].name) == 0);
    float va[VP_GEOM_MAX_FIELDS], vb[VP_GEOM_MAX_FIELDS];
    size_t bad = 0, n = 0;
    for (int k = 0; k < v.grid.nz; k++)
        for (int j = 0; j < v.grid.ny; j++)
            for (int i = 0; i < v.grid.nx; i++, n++) {
                vp_geometry_values(a, i, j, k, va);
                vp_geometry_values(b, i, j, k, vb);
                for (int f = 0; f < a->n_field; f++) /* half precision: 11 bits of mantissa */
                    bad += !(fabsf(va[f] - vb[f]) <= 1e-3f * fmaxf(1.0f, fabsf(va[f])));
            }
    fprintf(stderr, "head geometry: %d fields at %zu voxels, %zu values differ\n", a->n_field, n, bad);
    VP_CHECK(bad == 0);
    vp_labels_free(&r);
    vp_labels_free(&v);
}

int main(void)
{
    geometry_roundtrip();
    const char *old[] = {"rt_regions.nii.gz", "rt.label.txt", "rt.ctbl", "rt_regions.label.txt", "rt_regions.ctbl",
                         "rt.tissues.tsv", "noreg_regions.nii.gz"};
    for (int i = 0; i < 7; i++) unlink(old[i]); /* from an earlier run in this work dir */
    vp_labels v;
    io_test_volume(&v, 23, 31, 17);
    roundtrip(&v, "rt.nii");
    roundtrip(&v, "rt.nii.gz");
    roundtrip(&v, "rt.vdb");
    /* The NIfTI writer puts the regions layer and the viewer sidecars beside the label map. */
    const char *beside[] = {"rt_regions.nii.gz", "rt.label.txt", "rt.ctbl", "rt_regions.label.txt",
                            "rt_regions.ctbl"};
    for (int i = 0; i < 5; i++) VP_CHECK(access(beside[i], F_OK) == 0);

    VP_CHECK_OK(vp_labels_write("rt.mha", &v));
    VP_CHECK(access("rt.tissues.tsv", F_OK) == 0);
    vp_labels m;
    VP_CHECK_OK(vp_labels_read("rt.mha", NULL, &m));
    VP_CHECK(m.regions == NULL && m.n_landmarks == 0);
    {
        vp_labels plain;
        VP_CHECK_OK(vp_labels_copy(&plain, &v));
        free(plain.regions), plain.regions = NULL;
        plain.n_landmarks = 0;
        VP_CHECK_OK(vp_labels_set_provenance(&m, plain.provenance));
        io_test_same(&plain, &m, 0);
        vp_labels_free(&plain);
    }
    vp_labels_free(&m);

    VP_CHECK_OK(vp_labels_write("rtv.vti", &v));
    VP_CHECK_OK(vp_labels_read("rtv.vti", NULL, &m));
    VP_CHECK(m.regions && memcmp(m.regions, v.regions, vp_grid_count(&v.grid) * sizeof(uint16_t)) == 0);
    {
        vp_labels plain;
        VP_CHECK_OK(vp_labels_copy(&plain, &v));
        plain.n_landmarks = 0;
        VP_CHECK_OK(vp_labels_set_provenance(&m, plain.provenance));
        io_test_same(&plain, &m, 0);
        vp_labels_free(&plain);
    }
    vp_labels_free(&m);

    /* A volume without regions round-trips without them. */
    free(v.regions);
    v.regions = NULL;
    VP_CHECK_OK(vp_labels_write("noreg.nii.gz", &v));
    VP_CHECK(access("noreg_regions.nii.gz", F_OK) != 0);
    vp_labels r;
    VP_CHECK_OK(vp_labels_read("noreg.nii.gz", NULL, &r));
    VP_CHECK(r.regions == NULL);
    io_test_same(&v, &r, 0);
    vp_labels_free(&r);
    vp_labels_free(&v);
    VP_TEST_END();
}
