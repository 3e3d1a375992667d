/* Loading optional modules on first use (vp_module.h). */
#include "vp_module.h"

#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef VP_MODULE_DIR_BUILD
#define VP_MODULE_DIR_BUILD ""
#endif
#ifndef VP_INSTALL_LIBDIR
#define VP_INSTALL_LIBDIR "lib"
#endif
#ifndef VP_BUILD_ROOT
#define VP_BUILD_ROOT ""
#endif

enum { VP_MODULE_MAX = 8 };

static pthread_mutex_t module_lock = PTHREAD_MUTEX_INITIALIZER;
static struct {
    char name[64];
    void *entry;
} module_cache[VP_MODULE_MAX];
static int module_count;

/* The folder of the executable or shared library that holds this function. */
static int own_folder(char *dir, size_t n)
{
    Dl_info info;
    if (!dladdr((void *)own_folder, &info) || !info.dli_fname || !info.dli_fname[0]) return 0;
    char real[PATH_MAX];
    /* dli_fname of the main program may be a bare name: /proc/self/exe is its full path */
    const char *path = strchr(info.dli_fname, '/') ? info.dli_fname : "/proc/self/exe";
    if (!realpath(path, real)) return 0;
    char *slash = strrchr(real, '/');
    if (!slash) return 0;
    *slash = '\0';
    return snprintf(dir, n, "%s", real) < (int)n;
}

/* dlopen of dir/libvp_NAME.so; appends dir (and the loader's reason, when the file exists but
 * does not load) to `tried` for the error message. */
static void *open_in(const char *dir, const char *name, char *tried, size_t n)
{
    if (!dir || !dir[0]) return NULL;
    char path[PATH_MAX + 64];
    if (snprintf(path, sizeof path, "%s/libvp_%s.so", dir, name) >= (int)sizeof path) return NULL;
    /* RTLD_LOCAL: the module's libraries (OpenImageIO, its codecs) stay out of the global
     * namespace, so they cannot interpose on any library the rest of the program uses */
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    size_t used = strlen(tried);
    if (!h && used < n) {
        FILE *probe = fopen(path, "rb");
        if (probe) {
            fclose(probe);
            snprintf(tried + used, n - used, "%s%s (%s)", used ? ", " : "", dir, dlerror());
        } else {
            snprintf(tried + used, n - used, "%s%s", used ? ", " : "", dir);
        }
    }
    return h;
}

static void *load(const char *name)
{
    char tried[2048] = "";
    void *h = open_in(getenv("VP_MODULE_DIR"), name, tried, sizeof tried);
    char own[PATH_MAX], dir[PATH_MAX + 32];
    int have_own = own_folder(own, sizeof own);
    if (!h && have_own) {
        snprintf(dir, sizeof dir, "%s/../%s/voxphantom", own, VP_INSTALL_LIBDIR);
        h = open_in(dir, name, tried, sizeof tried);
        if (!h) {
            snprintf(dir, sizeof dir, "%s/voxphantom", own);
            h = open_in(dir, name, tried, sizeof tried);
        }
    }
    /* the build tree's modules only for programs of the build tree: an installed command must
     * not pick up a module of another version from where it was built */
    char build[PATH_MAX];
    if (!h && have_own && VP_BUILD_ROOT[0] && realpath(VP_BUILD_ROOT, build)) {
        size_t root = strlen(build);
        if (strncmp(own, build, root) == 0 && (own[root] == '/' || !own[root]))
            h = open_in(VP_MODULE_DIR_BUILD, name, tried, sizeof tried);
    }
    if (!h) {
        vp_error_set(VP_ERR_IO, "module libvp_%s.so not found or not loadable (searched %s; set VP_MODULE_DIR)",
                     name, tried[0] ? tried : "nowhere");
        return NULL;
    }
    char sym[96];
    snprintf(sym, sizeof sym, "%s_v1", name);
    void *entry = dlsym(h, sym);
    if (!entry) {
        vp_error_set(VP_ERR_IO, "module libvp_%s.so has no entry %s: another version of voxphantom?", name, sym);
        dlclose(h);
    }
    /* a loaded module stays loaded: its code may sit in stacks and caches until exit */
    return entry;
}

void *vp_module_entry(const char *name)
{
    if (!name || strlen(name) >= sizeof module_cache[0].name) {
        vp_error_set(VP_ERR_ARG, "module: invalid name");
        return NULL;
    }
    pthread_mutex_lock(&module_lock);
    void *entry = NULL;
    for (int i = 0; i < module_count && !entry; i++)
        if (strcmp(module_cache[i].name, name) == 0) entry = module_cache[i].entry;
    if (!entry) {
        entry = load(name);
        if (entry && module_count < VP_MODULE_MAX) {
            snprintf(module_cache[module_count].name, sizeof module_cache[0].name, "%s", name);
            module_cache[module_count++].entry = entry;
        }
    }
    pthread_mutex_unlock(&module_lock);
    return entry;
}
