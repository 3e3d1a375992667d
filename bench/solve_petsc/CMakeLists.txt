# The PETSc backend against the native solver (run.sh): it runs the `voxphantom` command under
# mpirun; nothing to build here.
