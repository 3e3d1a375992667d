/* Small collective copies for the solve's box read (fd_solver/solve_part.c): what rank 0 placed
 * (the domain's grid, the pads' cells, the conducting planes) to every rank, and a few numbers
 * of every rank to rank 0 for its log (vp_petsc.h). */
#include <limits.h>
#include <string.h>
#include <petscsys.h>

#include "vp_petsc.h"

vp_status vp_petsc_bcast(void *buf, size_t bytes)
{
    if (vp_petsc_size() == 1 || bytes == 0) return VP_OK;
    /* MPI counts are ints: a long buffer goes in pieces of at most 1 GiB */
    for (size_t off = 0; off < bytes;) {
        const size_t n = bytes - off < ((size_t)1 << 30) ? bytes - off : ((size_t)1 << 30);
        if (MPI_Bcast((char *)buf + off, (int)n, MPI_BYTE, 0, PETSC_COMM_WORLD) != MPI_SUCCESS)
            return vp_error_set(VP_ERR_INTERNAL, "MPI: broadcast of %zu bytes failed", bytes);
        off += n;
    }
    return VP_OK;
}

vp_status vp_petsc_gather_bytes(const void *mine, size_t bytes, void *all)
{
    if (vp_petsc_size() == 1) {
        memcpy(all, mine, bytes);
        return VP_OK;
    }
    if (bytes > INT_MAX ||
        MPI_Gather(mine, (int)bytes, MPI_BYTE, all, (int)bytes, MPI_BYTE, 0, PETSC_COMM_WORLD) != MPI_SUCCESS)
        return vp_error_set(VP_ERR_INTERNAL, "MPI: gather of %zu bytes per rank failed", bytes);
    return VP_OK;
}
