/* Tissue tables as TSV: write/read round trip (including an unknown conductivity), the shipped
 * Colin27 table, and errors that name file:line. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "io_test_volume.h"
#include "vp_labels_io.h"

static void write_text(const char *path, const char *text)
{
    FILE *fp = fopen(path, "w");
    fputs(text, fp);
    fclose(fp);
}

static void expect_error(const char *text, const char *must_say)
{
    write_text("bad.tsv", text);
    vp_tissue_table t;
    VP_CHECK(vp_tissue_table_read_tsv("bad.tsv", &t) == VP_ERR_FORMAT);
    if (!strstr(vp_error_message(), must_say)) {
        fprintf(stderr, "error '%s' should say '%s'\n", vp_error_message(), must_say);
        vp_test_failures++;
    }
}

int main(void)
{
    vp_tissue_table t, r;
    vp_tissue_table_init(&t);
    for (int i = 0; i < 4; i++) VP_CHECK_OK(vp_tissue_table_add(&t, &io_test_tissues[i]));
    vp_tissue unknown = {9, "mystery tissue", {1, 2, 3}, NAN, "", -2};
    VP_CHECK_OK(vp_tissue_table_add(&t, &unknown));
    VP_CHECK_OK(vp_tissue_table_write_tsv("t.tsv", &t));
    VP_CHECK_OK(vp_tissue_table_read_tsv("t.tsv", &r));
    VP_CHECK(r.n == t.n);
    for (int i = 0; i < t.n && i < r.n; i++) {
        const vp_tissue *a = &t.rows[i], *b = &r.rows[i];
        VP_CHECK(a->id == b->id && strcmp(a->name, b->name) == 0 && strcmp(a->gabriel, b->gabriel) == 0);
        VP_CHECK(memcmp(a->rgb, b->rgb, 3) == 0 && a->priority == b->priority);
        if (isnan(a->sigma)) VP_CHECK(isnan(b->sigma));
        else VP_CHECK(a->sigma == b->sigma);
    }
    vp_tissue_table_free(&r);

    /* The shipped Colin27 table: ids 1..9, names as in the atlas README. */
    VP_CHECK_OK(vp_tissue_table_read_shipped("tissues_colin27.tsv", &r));
    VP_CHECK(r.n == 9);
    const char *names[9] = {"CSF", "grey matter", "white matter", "fat", "muscle/skin", "skin", "skull",
                            "glial matter", "connective tissue"};
    for (int id = 1; id <= 9; id++) {
        const vp_tissue *row = vp_tissue_table_find_id(&r, (uint16_t)id);
        VP_CHECK(row && strcmp(row->name, names[id - 1]) == 0 && row->sigma > 0 && row->gabriel[0]);
    }
    const vp_tissue *csf = vp_tissue_table_find_name(&r, "csf"), *wm = vp_tissue_table_find_name(&r, "white matter");
    VP_CHECK(csf && wm && csf->sigma > wm->sigma);
    vp_tissue_table_free(&r);

    const char *hdr = "id\tname\tr\tg\tb\tconductivity\tgabriel\tpriority\n";
    char buf[512];
    expect_error("id name r g b conductivity gabriel priority\n", "bad.tsv:1: expected the tab-separated header");
    snprintf(buf, sizeof buf, "# comment\n%s1\tskin\t1\t2\t3\t0.4\tSkinWet\t1\n2\tfat\t1\t2\t3\tlow\tFat\t1\n", hdr);
    expect_error(buf, "bad.tsv:4: conductivity 'low'");
    snprintf(buf, sizeof buf, "%s1\tskin\t1\t2\t300\t0.4\tSkinWet\t1\n", hdr);
    expect_error(buf, "bad.tsv:2: b '300'");
    snprintf(buf, sizeof buf, "%s1\tskin\t1\t2\t3\t0.4\tSkinWet\n", hdr);
    expect_error(buf, "bad.tsv:2: expected 8 tab-separated columns, found 7");
    snprintf(buf, sizeof buf, "%s1\tskin\t1\t2\t3\t0.4\tSkinWet\t1\n1\tfat\t1\t2\t3\t0.4\tFat\t1\n", hdr);
    expect_error(buf, "bad.tsv:3: tissue table: duplicate id 1");
    snprintf(buf, sizeof buf, "%s1\tskin\t1\t2\t3\t-0.4\tSkinWet\t1\n", hdr);
    expect_error(buf, "bad.tsv:2: conductivity '-0.4'");
    vp_tissue_table ignored;
    VP_CHECK(vp_tissue_table_read_tsv("missing.tsv", &ignored) == VP_ERR_IO);
    VP_CHECK(strstr(vp_error_message(), "missing.tsv") != NULL);
    vp_tissue_table_free(&t);
    VP_TEST_END();
}
