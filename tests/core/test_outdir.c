/* All-or-nothing output: core/vp_outdir.h in its three modes (a new folder, files joining an
 * existing one, an earlier output replaced), failures leaving nothing behind and naming the file in
 * the target, and io/vp_outset.h with more files than it once held (40). The file system is the
 * judge: stat and readdir. */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "vp_outdir.h"
#include "vp_outset.h"
#include "vp_test.h"

/* Entries of dir but . and .. (-1: no such folder). */
static int entries(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return -1;
    int n = 0;
    for (struct dirent *e; (e = readdir(d));) n += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
    closedir(d);
    return n;
}

static int write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    fputs(text, f);
    return fclose(f);
}

static int file_is(const char *path, const char *text)
{
    char buf[256] = "";
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    return !strcmp(buf, text);
}

static int put(vp_outdir *d, const char *name, const char *text)
{
    char p[8300];
    return vp_outdir_path(d, name, p, sizeof p) || write_file(p, text);
}

int main(void)
{
    system("rm -rf od && mkdir od");
    vp_outdir d;
    /* a new folder: nothing in place until the commit, then exactly the files written */
    VP_CHECK_OK(vp_outdir_begin(&d, "od/new/", VP_OUTDIR_NEW, NULL));
    VP_CHECK(!strcmp(d.target, "od/new"));
    VP_CHECK(put(&d, "a.txt", "A") == 0 && put(&d, "b.txt", "B") == 0);
    VP_CHECK(entries("od/new") == -1);
    VP_CHECK(entries("od") == 1); /* the temporary folder beside it */
    VP_CHECK_OK(vp_outdir_commit(&d));
    VP_CHECK(entries("od/new") == 2 && entries("od") == 1 && file_is("od/new/b.txt", "B"));
    /* NEW refuses a folder with files in it and leaves it alone, takes an empty one */
    VP_CHECK(vp_outdir_begin(&d, "od/new", VP_OUTDIR_NEW, NULL) == VP_ERR_IO);
    VP_CHECK(strstr(vp_error_message(), "od/new: exists and is not an empty folder") != NULL);
    VP_CHECK(entries("od/new") == 2);
    mkdir("od/empty", 0777);
    VP_CHECK_OK(vp_outdir_begin(&d, "od/empty", VP_OUTDIR_NEW, NULL));
    VP_CHECK(put(&d, "c.txt", "C") == 0);
    VP_CHECK(entries("od/empty") == 1); /* only the temporary folder, inside */
    VP_CHECK_OK(vp_outdir_commit(&d));
    VP_CHECK(entries("od/empty") == 1 && file_is("od/empty/c.txt", "C"));
    /* an abort removes everything and names the file in the target */
    VP_CHECK_OK(vp_outdir_begin(&d, "od/gone", VP_OUTDIR_NEW, NULL));
    VP_CHECK(put(&d, "x.txt", "X") == 0);
    vp_error_set(VP_ERR_IO, "%s/x.txt: disk full", d.tmp);
    vp_outdir_abort(&d);
    VP_CHECK(!strcmp(vp_error_message(), "od/gone/x.txt: disk full"));
    VP_CHECK(entries("od/gone") == -1 && entries("od") == 2);
    /* a parent that does not exist, a target that is a file */
    VP_CHECK(vp_outdir_begin(&d, "od/none/sub", VP_OUTDIR_MERGE, NULL) == VP_ERR_IO);
    VP_CHECK(strstr(vp_error_message(), "does not exist") != NULL);
    VP_CHECK(write_file("od/file", "F") == 0);
    VP_CHECK(vp_outdir_begin(&d, "od/file", VP_OUTDIR_MERGE, NULL) == VP_ERR_IO);
    VP_CHECK(entries("od") == 3);

    /* merge: other files stay, ours replace theirs of the same name, the commit one rename each */
    VP_CHECK_OK(vp_outdir_begin(&d, "od/new", VP_OUTDIR_MERGE, NULL));
    VP_CHECK(put(&d, "b.txt", "B2") == 0 && put(&d, "d.txt", "D") == 0);
    VP_CHECK(file_is("od/new/b.txt", "B") && entries("od/new") == 3);
    VP_CHECK_OK(vp_outdir_commit(&d));
    VP_CHECK(entries("od/new") == 3 && file_is("od/new/a.txt", "A") && file_is("od/new/b.txt", "B2") &&
             file_is("od/new/d.txt", "D"));
    /* a merge that fails at the commit (a file's name taken by a folder with files in it) puts back
     * nothing of its own and leaves the others */
    mkdir("od/new/e", 0777);
    VP_CHECK(write_file("od/new/e/inner", "I") == 0);
    VP_CHECK_OK(vp_outdir_begin(&d, "od/new", VP_OUTDIR_MERGE, NULL));
    char p[8300];
    VP_CHECK_OK(vp_outdir_path(&d, "e", p, sizeof p));
    mkdir(p, 0777);
    VP_CHECK(write_file(strcat(p, "/other"), "O") == 0);
    VP_CHECK(vp_outdir_commit(&d) == VP_ERR_IO);
    VP_CHECK(entries("od/new") == 4 && file_is("od/new/e/inner", "I") && entries("od/new/e") == 1);

    /* replace: an earlier output (holding the marker) goes as a whole, anything else is refused */
    VP_CHECK(write_file("od/new/results.json", "{}") == 0);
    VP_CHECK(vp_outdir_begin(&d, "od/empty", VP_OUTDIR_REPLACE, "results.json") == VP_ERR_IO);
    VP_CHECK(strstr(vp_error_message(), "is not an earlier output") != NULL && entries("od/empty") == 1);
    VP_CHECK_OK(vp_outdir_begin(&d, "od/new", VP_OUTDIR_REPLACE, "results.json"));
    VP_CHECK(put(&d, "results.json", "{\"n\": 2}") == 0);
    VP_CHECK_OK(vp_outdir_commit(&d));
    VP_CHECK(entries("od/new") == 1 && file_is("od/new/results.json", "{\"n\": 2}"));
    VP_CHECK(entries("od") == 3); /* no temporary or old folder left */

    /* an outset of 40 files: none in place before the commit, all after; an abort leaves none */
    vp_outset os;
    vp_outset_init(&os);
    vp_atomic *a[40];
    for (int i = 0; i < 40; i++) {
        snprintf(p, sizeof p, "od/empty/f%02d.txt", i);
        VP_CHECK_OK(vp_outset_add(&os, p, 1, &a[i]));
    }
    for (int i = 0; i < 40; i++) fprintf(a[i]->fp, "%d", i); /* the early entries still valid */
    VP_CHECK(entries("od/empty") == 41); /* c.txt and 40 temporary files */
    VP_CHECK(access("od/empty/f00.txt", F_OK) != 0);
    VP_CHECK_OK(vp_outset_commit(&os));
    VP_CHECK(file_is("od/empty/f00.txt", "0") && file_is("od/empty/f39.txt", "39") && entries("od/empty") == 41);
    vp_outset_init(&os);
    for (int i = 0; i < 20; i++) {
        snprintf(p, sizeof p, "od/empty/g%02d.txt", i);
        VP_CHECK_OK(vp_outset_add(&os, p, 1, &a[i]));
    }
    vp_outset_abort(&os);
    VP_CHECK(entries("od/empty") == 41);
    system("rm -rf od");
    VP_TEST_END();
}
