/* The export material table: indices follow increasing tissue id with 0 for outside, properties
 * are the Gabriel values of each row's mapping, and bad requests fail before anything is written:
 * too many tissues for uint8, an unmapped tissue, a frequency out of range or missing. */
#include <string.h>
#include <unistd.h>

#include "vp_dielectric.h"
#include "vp_error.h"
#include "vp_export.h"
#include "vp_test.h"

static void add(vp_labels *v, int id, const char *name, const char *gabriel)
{
    vp_tissue r = {.id = (uint16_t)id};
    snprintf(r.name, sizeof r.name, "%s", name);
    snprintf(r.gabriel, sizeof r.gabriel, "%s", gabriel);
    VP_CHECK_OK(vp_tissue_table_add(&v->tissues, &r));
}

int main(void)
{
    vp_grid g = {.nx = 3, .ny = 2, .nz = 2, .spacing_mm = {1, 1, 1}, .origin_mm = {0, 0, 0}};
    vp_labels v;
    vp_labels_init(&v);
    VP_CHECK_OK(vp_labels_alloc(&v, &g, 0));
    /* Rows added out of id order, with a gap: indices must follow the ids. */
    add(&v, 7, "blood", "Blood");
    add(&v, 2, "muscle", "muscle");
    v.labels[0] = 7, v.labels[1] = 2, v.labels[5] = 7;

    vp_export_materials m;
    VP_CHECK_OK(vp_export_materials_build(&v, 900e6, 255, &m));
    VP_CHECK(m.n == 3);
    VP_CHECK(m.row[0] == NULL && m.row[1]->id == 2 && m.row[2]->id == 7);
    VP_CHECK(m.index_of_id[0] == 0 && m.index_of_id[2] == 1 && m.index_of_id[7] == 2);
    VP_CHECK_NEAR(m.eps_r[0], 1.0, 0);
    VP_CHECK_NEAR(m.sigma[0], 0.0, 0);
    VP_CHECK_REL(m.eps_r[1], 55.0, 0.005);
    VP_CHECK_REL(m.sigma[1], 0.943, 0.005);
    VP_CHECK_REL(m.eps_r[2], 61.4, 0.005);
    VP_CHECK_REL(m.sigma[2], 1.54, 0.005);
    vp_export_materials_free(&m);

    /* No frequency: indices only. */
    VP_CHECK_OK(vp_export_materials_build(&v, 0, 255, &m));
    VP_CHECK(m.eps_r == NULL && m.sigma == NULL && m.n == 3);
    vp_export_materials_free(&m);

    /* Too many tissues for the index type. */
    VP_CHECK(vp_export_materials_build(&v, 900e6, 1, &m) == VP_ERR_ARG);
    VP_CHECK(strstr(vp_error_message(), "2 tissues") != NULL);

    /* Formats that need properties refuse without a frequency; out-of-range frequencies fail. */
    vp_export_options o = {0};
    VP_CHECK(vp_export_write(&v, VP_EXPORT_OPENEMS, &o, "never.xml") == VP_ERR_ARG);
    VP_CHECK(strstr(vp_error_message(), "--freq") != NULL);
    o.freq_hz = 1.0;
    VP_CHECK(vp_export_write(&v, VP_EXPORT_GPRMAX, &o, "never.h5") == VP_ERR_ARG);
    VP_CHECK(strstr(vp_error_message(), "10 Hz to 100 GHz") != NULL);

    /* An unmapped tissue: exported as air while no voxel has it, an error once one does. */
    add(&v, 9, "mystery", "");
    VP_CHECK_OK(vp_export_materials_build(&v, 900e6, 255, &m));
    VP_CHECK(m.n == 4 && m.row[3]->id == 9 && m.eps_r[3] == 1.0 && m.sigma[3] == 0.0);
    VP_CHECK_REL(m.eps_r[2], 61.4, 0.005);
    vp_export_materials_free(&m);
    v.labels[2] = 9;
    o.freq_hz = 1e6;
    VP_CHECK(vp_export_write(&v, VP_EXPORT_MEEP, &o, "never.h5") == VP_ERR_ARG);
    VP_CHECK(strstr(vp_error_message(), "mystery") != NULL);
    VP_CHECK(access("never.h5", F_OK) != 0 && access("never.xml", F_OK) != 0);

    vp_export_format f;
    VP_CHECK_OK(vp_export_format_parse("gprmax", &f));
    VP_CHECK(f == VP_EXPORT_GPRMAX);
    VP_CHECK(vp_export_format_parse("hfss", &f) == VP_ERR_ARG);
    vp_labels_free(&v);
    VP_TEST_END();
}
