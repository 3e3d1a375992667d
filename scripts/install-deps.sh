#!/usr/bin/env bash
# Installs, with apt and only where missing, every package voxphantom needs to build and test.
# Idempotent: a second run installs nothing. Debian 12 (bookworm) package names.
set -euo pipefail

build_pkgs=(
  build-essential cmake pkg-config
  libopenvdb-dev libboost-iostreams-dev libtbb-dev libblosc-dev   # OpenVDB label/field grids
  libopenimageio-dev openimageio-tools  # image stacks, PNG figures (its CMake config needs the tools)
  libopencv-dev                                                    # segmentation methods
  libnifti2-dev libniftiio-dev libznz-dev  # NIfTI-1 / Analyze 7.5 (nifti1_io)
  libhdf5-dev                                                      # openEMS/gprMax/MEEP exports
  libcjson-dev                                                     # JSON results and configs
  zlib1g-dev
  libpng-dev                                                       # PNG writing without the OIIO module
  libdeflate-dev                                                   # gzip members of the .nii.gz fields
  libhypre-dev                                                     # benchmark peer (bench/solver)
  mpi-default-dev                 # hypre is built with MPI: mpi.h and libmpi for bench/solver
  petsc-dev openmpi-bin           # solve --backend petsc: PETSc 3.18 (KSP, GAMG, hypre) over Open MPI, and mpirun
)
test_pkgs=(
  python3 python3-numpy python3-nibabel python3-h5py python3-vtk9 # real readers in tests
  libopenvdb-tools python3-openvdb                                 # vdb_print, pyopenvdb
  gmsh admesh                                                      # mesh readers/meshers
  openems                            # export tests: the real openEMS reads our DiscMaterial phantom
  python3-meep python3-matplotlib    # export tests: MEEP loads our eps/sigma grids (meep imports matplotlib)
  xvfb xdotool                       # annotate test: the real HighGUI window in a virtual X server, clicked by xdotool
  chromium                           # report test: the page opened in headless Chromium, every image decoded
  clang libclang-rt-14-dev libomp-dev llvm  # make fuzz: libFuzzer + ASan/UBSan, OpenMP for clang, llvm-cov
)

missing=()
for p in "${build_pkgs[@]}" "${test_pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#build_pkgs[@]} build and ${#test_pkgs[@]} test packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
