/* The OpenMP wait policy every voxphantom executable starts with (header only: called first thing
 * in main by cli/main.c and by the benchmarks that run OpenMP in their own process). */
#ifndef VP_OPENMP_H
#define VP_OPENMP_H

#include <limits.h>
#include <stdlib.h>
#include <unistd.h>

/* Idle OpenMP threads must sleep, not spin: on a shared machine a spinning thread takes the core
 * its partner needs, and every barrier then waits for a scheduler slice (a 2 mm solve 3-6 times
 * slower while one other process is busy; bench/shared_core/run.sh). libgomp reads
 * OMP_WAIT_POLICY once, in its constructor, before main, so a setenv in main alone changes
 * nothing (checked: a worker spinning after setenv("OMP_WAIT_POLICY", "active") in main burns no
 * CPU, one started with it in the environment does). Hence one re-exec of ourselves with the
 * variable set, only when the user has set neither it nor GOMP_SPINCOUNT; their choice is kept.
 * If the exec fails the run goes on with the library's default. Call it before anything else.
 * The executable's own path, not /proc/self/exe, is exec'd, so that ps and top keep its name. */
static inline void vp_openmp_passive_default(char **argv)
{
    if (getenv("OMP_WAIT_POLICY") || getenv("GOMP_SPINCOUNT")) return;
    if (setenv("OMP_WAIT_POLICY", "passive", 1)) return;
    char self[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n > 0) {
        self[n] = 0;
        execv(self, argv);
    }
    execv("/proc/self/exe", argv);
}

#endif
