/* The OpenMP wait policy every voxphantom executable starts with (header only: expanded once, at
 * file scope, by cli/main.c and by the benchmarks that run OpenMP in their own process). */
#ifndef VP_OPENMP_H
#define VP_OPENMP_H

#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Idle OpenMP threads must sleep, not spin: on a shared machine a spinning thread takes the core
 * its partner needs, and every barrier then waits for a scheduler slice (a 2 mm solve 3-6 times
 * slower while one other process is busy; bench/shared_core/run.sh). libgomp reads
 * OMP_WAIT_POLICY once, in its constructor, before main, so a setenv in main changes nothing,
 * and neither does one in a .preinit_array function: that runs before libc's own initialisation,
 * which then sets the environment back to the one the kernel passed (checked: main and libgomp
 * both see the variable unset). What does reach libgomp's constructor is the executable's own
 * getenv: the dynamic linker binds the libraries' calls to the first definition in the global
 * scope, the executable's. VP_OPENMP_PASSIVE_DEFAULT defines it: the environment's value, and for
 * OMP_WAIT_POLICY "passive" when the user has set neither it nor GOMP_SPINCOUNT (their choice is
 * kept). libgomp then runs with spin count 0, as with the variable in the environment
 * (OMP_DISPLAY_ENV=verbose prints it; test_cli_wait_policy checks that and that no thread spins).
 * One process, no re-exec: the start-up (hundreds of shared libraries) is paid once. */
extern char **environ;

static inline char *vp_openmp_getenv(const char *name)
{
    const size_t n = strlen(name);
    for (char **e = environ; e && *e; e++)
        if (strncmp(*e, name, n) == 0 && (*e)[n] == '=') return *e + n + 1;
    if (strcmp(name, "OMP_WAIT_POLICY") == 0 && !vp_openmp_getenv("GOMP_SPINCOUNT")) return (char *)"passive";
    return NULL;
}

#define VP_OPENMP_PASSIVE_DEFAULT                                                                                      \
    char *getenv(const char *name) { return vp_openmp_getenv(name); }

#endif
