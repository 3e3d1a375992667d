/* vp_surface_seal_labels: a one-voxel box shell (tissue 1 between the outside and tissue 2) whose top
 * wall steps down by one voxel halfway along x, so that the two halves of the wall meet only along
 * an edge (the (1,0,-1) diagonal, which the Kuhn split does not join) and the inside voxel under the
 * upper half touches the outside voxel over the lower half across the split's (1,0,1) diagonal. The
 * shell is closed as voxel cubes. Extracted as it is, the shell's surface is not two genus-0 spheres
 * (the inside leaks out along the step); sealed, it is, every sealed voxel came from the outside or
 * the inside (never from the shell), and a second sealing moves nothing. */
#include <stdint.h>
#include <stdlib.h>

#include "vp_surface.h"
#include "vp_test.h"

enum { N = 20, LO = 2, HI = 17, STEP = 10 };

static size_t at(int i, int j, int k)
{
    return (size_t)i + (size_t)N * ((size_t)j + (size_t)N * (size_t)k);
}

/* The shell's surface: components and genus from vp_mesh_check. */
static void shell_topology(const uint16_t *ids, const vp_grid *g, int *components, long *genus)
{
    vp_mmesh mm;
    vp_mmesh_init(&mm);
    vp_mesh m;
    vp_mesh_init(&m);
    vp_mesh_report r;
    VP_CHECK_OK(vp_mmesh_extract(ids, g, &mm));
    VP_CHECK_OK(vp_mmesh_tissue(&mm, 1, &m));
    VP_CHECK_OK(vp_mesh_check(&m, &r));
    VP_CHECK(vp_mesh_report_defects(&r) == 0);
    *components = r.components, *genus = r.genus;
    vp_mesh_free(&m);
    vp_mmesh_free(&mm);
}

int main(void)
{
    vp_grid g = {N, N, N, {1, 1, 1}, {0, 0, 0}};
    uint16_t *ids = calloc((size_t)N * N * N, sizeof(uint16_t));
    VP_CHECK(ids != NULL);
    if (!ids) VP_TEST_END();
    for (int k = LO; k <= HI; k++)
        for (int j = LO; j <= HI; j++)
            for (int i = LO; i <= HI; i++) {
                int top = i < STEP ? HI : HI - 1; /* the top wall's height */
                if (k > top) continue;
                int wall = i == LO || i == HI || j == LO || j == HI || k == LO || k == top;
                ids[at(i, j, k)] = wall ? 1 : 2;
            }
    /* the two halves of the top wall meet only along an edge: (STEP-1, j, HI) and (STEP, j, HI-1);
     * inside (STEP-1, j, HI-1) and outside (STEP, j, HI) meet only along the other edge */
    VP_CHECK(ids[at(STEP - 1, 8, HI)] == 1 && ids[at(STEP, 8, HI - 1)] == 1);
    VP_CHECK(ids[at(STEP - 1, 8, HI - 1)] == 2 && ids[at(STEP, 8, HI)] == 0);
    int comp;
    long genus;
    shell_topology(ids, &g, &comp, &genus);
    printf("unsealed shell: %d components, genus %ld\n", comp, genus);
    VP_CHECK(!(comp == 2 && genus == 0));

    uint16_t *before = malloc(sizeof(uint16_t) * (size_t)N * N * N);
    VP_CHECK(before != NULL);
    if (!before) VP_TEST_END();
    for (size_t v = 0; v < (size_t)N * N * N; v++) before[v] = ids[v];
    int64_t moved = -1;
    VP_CHECK_OK(vp_surface_seal_labels(ids, &g, &moved));
    printf("sealed: %lld voxels\n", (long long)moved);
    VP_CHECK(moved > 0);
    int64_t changed = 0, from_shell = 0;
    for (size_t v = 0; v < (size_t)N * N * N; v++)
        if (ids[v] != before[v]) changed++, from_shell += before[v] == 1;
    VP_CHECK(changed == moved);
    VP_CHECK(from_shell == 0);
    shell_topology(ids, &g, &comp, &genus);
    printf("sealed shell: %d components, genus %ld\n", comp, genus);
    VP_CHECK(comp == 2 && genus == 0);
    VP_CHECK_OK(vp_surface_seal_labels(ids, &g, &moved));
    VP_CHECK(moved == 0);
    free(before), free(ids);
    VP_TEST_END();
}
