/* Every input the fuzz targets found a bug with (tests/fuzz/corpus/TARGET/crash-*, hang-*,
 * oom-*, timeout-*), read by the library as a user's file would be, in the ordinary build and
 * the sanitizer build: the reader returns, and when it refuses the file its message is one line
 * naming the file. (make fuzz replays the whole corpus under libFuzzer as well.) */
#include <dirent.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "vp_image_io.h"
#include "vp_labels_io.h"
#include "vp_labels_meta.h"
#include "vp_mesh_io.h"
#include "vp_segment.h"
#include "vp_stack.h"
#include "vp_test.h"

/* AddressSanitizer reports a request of terabytes and aborts, where a real allocator (and the
 * fuzz targets' one, tests/fuzz/alloc_limit_bridge.cpp) throws std::bad_alloc, which
 * vdb_labels_read_bridge.cpp turns into an error. OpenVDB 10.0 asks for what a corrupt blosc size says (docs/reliability.md,
 * known gaps): that input is replayed in the ordinary build only. */
#if defined(__SANITIZE_ADDRESS__)
#define VP_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VP_ASAN 1
#endif
#endif
#ifndef VP_ASAN
#define VP_ASAN 0
#endif

static char *slurp(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return NULL;
    fseek(fp, 0, SEEK_END);
    long len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    char *b = malloc((size_t)len + 1);
    *n = b ? fread(b, 1, (size_t)len, fp) : 0;
    if (b) b[*n] = '\0';
    fclose(fp);
    return b;
}

static void put(const char *path, const char *data, size_t n)
{
    FILE *fp = fopen(path, "wb");
    VP_CHECK(fp != NULL);
    if (!fp) return;
    fwrite(data, 1, n, fp);
    fclose(fp);
}

/* A refusal must be one line that names the file. */
static void check_message(vp_status s, const char *file, const char *input)
{
    if (!s) return;
    const char *m = vp_error_message();
    int ok = m[0] && !strchr(m, '\n') && strstr(m, file);
    if (!ok) fprintf(stderr, "%s: message %s\n", input, m);
    VP_CHECK(ok);
}

static int n_inputs;

static void replay(const char *target, const char *input)
{
    size_t n;
    char *d = slurp(input, &n);
    VP_CHECK(d != NULL);
    if (!d) return;
    n_inputs++;
    static const struct {
        const char *target, *file;
    } mesh[] = {{"stl", "in.stl"}, {"nastran", "in.nas"}, {"obj", "in.obj"}, {"ply", "in.ply"}, {"off", "in.off"},
                {"asc", "in.asc"}};
    static const struct {
        const char *target, *file;
    } labels[] = {{"nifti", "in.nii"}, {"mha", "in.mha"}, {"vti", "in.vti"}, {"vdb", "in.vdb"}};
    vp_status s = VP_OK;
    const char *file = NULL;
    for (size_t i = 0; i < sizeof mesh / sizeof mesh[0]; i++)
        if (!strcmp(target, mesh[i].target)) {
            vp_mesh m;
            put(file = mesh[i].file, d, n);
            if (!(s = vp_mesh_read(file, &m))) vp_mesh_free(&m);
        }
    for (size_t i = 0; i < sizeof labels / sizeof labels[0]; i++)
        if (!strcmp(target, labels[i].target)) {
            vp_labels v;
            put(file = labels[i].file, d, n);
            if (!(s = vp_labels_read(file, NULL, &v))) vp_labels_free(&v);
        }
    if (!strcmp(target, "mhd")) { /* header up to the first NUL, then the data file in.raw */
        const char *nul = memchr(d, 0, n);
        size_t h = nul ? (size_t)(nul - d) : n;
        put("in.raw", nul ? nul + 1 : d + n, nul ? n - h - 1 : 0);
        put(file = "in.mhd", d, h);
        vp_labels v;
        if (!(s = vp_labels_read(file, NULL, &v))) vp_labels_free(&v);
    }
    if (!strcmp(target, "nifti_json")) {
        vp_labels v;
        vp_labels_init(&v);
        vp_meta_info info;
        s = vp_meta_from_json(d, file = "in.json", &v, &info);
        vp_labels_free(&v);
    }
    if (!strcmp(target, "seg_config")) {
        vp_seg_config c;
        vp_seg_config_init(&c);
        put(file = "in.json", d, n);
        s = vp_seg_config_read(file, &c);
        vp_seg_config_free(&c);
    }
    if (!strcmp(target, "png") || !strcmp(target, "tiff")) {
        vp_image img;
        put(file = target[0] == 'p' ? "in.png" : "in.tif", d, n);
        if (!(s = vp_image_read(file, &img))) vp_image_free(&img);
    }
    if (!strcmp(target, "stack_list")) {
        vp_stack st;
        put(file = "in.txt", d, n);
        if (!(s = vp_stack_list(file, &st))) vp_stack_free(&st);
    }
    if (!file) {
        fprintf(stderr, "%s: no replay for target %s (add it here)\n", input, target);
        VP_CHECK(0);
    } else check_message(s, file, input);
    free(d);
}

int main(void)
{
    setenv("VP_MAX_VOXELS", "1000000", 0); /* as in the fuzz targets */
    const char *src = getenv("VP_SRC");
    if (!src) VP_SKIP("VP_SRC unset");
    char root[4096];
    snprintf(root, sizeof root, "%s/tests/fuzz/corpus", src);
    DIR *top = opendir(root);
    VP_CHECK(top != NULL);
    if (!top) VP_TEST_END();
    struct dirent *t;
    while ((t = readdir(top))) {
        if (t->d_name[0] == '.') continue;
        char dir[4600];
        snprintf(dir, sizeof dir, "%s/%s", root, t->d_name);
        DIR *sub = opendir(dir);
        if (!sub) continue;
        struct dirent *e;
        while ((e = readdir(sub))) {
            const char *nm = e->d_name;
            if (strncmp(nm, "crash-", 6) && strncmp(nm, "hang-", 5) && strncmp(nm, "oom-", 4) && strncmp(nm, "timeout-", 8))
                continue;
            if (VP_ASAN && !strcmp(t->d_name, "vdb") && !strcmp(nm, "crash-blosc-size")) {
                printf("vdb/%s: not under AddressSanitizer (OpenVDB asks for 94 TB)\n", nm);
                continue;
            }
            char input[5000];
            snprintf(input, sizeof input, "%s/%s", dir, nm);
            replay(t->d_name, input);
        }
        closedir(sub);
    }
    closedir(top);
    printf("%d found inputs replayed\n", n_inputs);
    VP_CHECK(n_inputs >= 10);
    VP_TEST_END();
}
