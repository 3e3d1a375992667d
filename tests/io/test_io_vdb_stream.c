/* The streaming .vdb writer: slices in any order give the same file content as the one-shot
 * writer; nothing is left at the path before close or after abort; an id missing from the
 * tissue table, a slice given twice or one never given fail with a message. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "io_test_volume.h"
#include "vp_labels_io.h"
#include "vp_vdb.h"

int main(void)
{
    unlink("stream.vdb"), unlink("bad.vdb"), unlink("short.vdb"); /* from an earlier run */
    vp_labels v;
    io_test_volume(&v, 19, 14, 12);
    const vp_grid *g = &v.grid;
    size_t slice = (size_t)g->nx * (size_t)g->ny;

    vp_vdb_writer *w;
    VP_CHECK_OK(vp_vdb_writer_open(&w, "stream.vdb", g, &v.tissues));
    for (int k = g->nz - 1; k >= 0; k -= 2) VP_CHECK_OK(vp_vdb_writer_slice(w, k, v.labels + slice * k, v.regions + slice * k));
    for (int k = g->nz - 2; k >= 0; k -= 2) VP_CHECK_OK(vp_vdb_writer_slice(w, k, v.labels + slice * k, v.regions + slice * k));
    VP_CHECK(vp_vdb_writer_slice(w, 3, v.labels + slice * 3, NULL) != VP_OK); /* twice */
    VP_CHECK(strstr(vp_error_message(), "twice") != NULL);
    VP_CHECK(access("stream.vdb", F_OK) != 0);
    VP_CHECK_OK(vp_vdb_writer_close(w, &v));
    vp_labels r;
    VP_CHECK_OK(vp_labels_read("stream.vdb", NULL, &r));
    io_test_same(&v, &r, 1);
    vp_labels_free(&r);

    /* An unknown id fails naming the file and the id; abort leaves nothing. */
    VP_CHECK_OK(vp_vdb_writer_open(&w, "bad.vdb", g, &v.tissues));
    uint16_t *bad = calloc(slice, sizeof(uint16_t));
    bad[5] = 42;
    VP_CHECK(vp_vdb_writer_slice(w, 0, bad, NULL) != VP_OK);
    VP_CHECK(strstr(vp_error_message(), "bad.vdb") && strstr(vp_error_message(), "42"));
    vp_vdb_writer_abort(w);
    VP_CHECK(access("bad.vdb", F_OK) != 0);

    /* A missing slice makes close fail, with no file left. */
    VP_CHECK_OK(vp_vdb_writer_open(&w, "short.vdb", g, &v.tissues));
    for (int k = 0; k < g->nz - 1; k++) VP_CHECK_OK(vp_vdb_writer_slice(w, k, v.labels + slice * k, NULL));
    VP_CHECK(vp_vdb_writer_close(w, &v) != VP_OK);
    VP_CHECK(access("short.vdb", F_OK) != 0);
    free(bad);
    vp_labels_free(&v);
    VP_TEST_END();
}
