#!/usr/bin/env bash
# Installs exactly the Debian 12 packages cedar's build, tests and benchmarks
# need. Idempotent: asks apt only for what is missing. Run as root (or with sudo).
set -euo pipefail

packages=(
  cmake ninja-build g++            # the platform
  libtbb-dev                       # threads: oneTBB work stealing (what OpenVDB uses)
  libzstd-dev libxxhash-dev        # the native file format: compression and its checksum
  nlohmann-json3-dev               # scene files, JSON reports
  libcli11-dev                     # the command line
  libgtest-dev libgmock-dev        # tests
  libmpfi-dev libmpfr-dev libgmp-dev  # the interval-arithmetic oracle (tests only)
  libbenchmark-dev                 # bench/
  libboost-dev                     # bench/: Boost.Interval, the peer the interval kernel is measured against
  libopenvdb-dev                   # .vdb files, OpenVDB rows of the study, bench/peers (optional for the library)
  libpng-dev                       # cedar render: PNG
  zlib1g-dev                       # gzip-encoded NRRD and compressed MetaImage
  python3-matplotlib python3-numpy # experiments/plot.py (run with /usr/bin/python3)
  python3-vtk9 python3-openvdb     # tests: real clients read our NRRD, MetaImage and .vdb files
  libinsighttoolkit5-dev           # tests/validators: ITK's NRRD and MetaImage readers load our exports
  admesh                           # tests/validators: the slicers' STL checker judges our STLs
  python3-stl                      # tests/validators: numpy-stl reads our STLs
  librsvg2-bin                     # tests/validators: rsvg-convert renders our SVGs
  f3d xvfb xauth                   # examples/mesh_pictures.sh: headless mesh pictures (docs/figures)
  clang libclang-rt-14-dev         # fuzz/: libFuzzer, run by .ci/run
  lib3mf-dev                       # 3MF meshes in and out (lib3mf 1.8, v1 API)
  pybind11-dev python3-dev python3-pytest  # python/: `import cedar`, tested with pytest
  libopenmpi-dev openmpi-bin       # mpirun across processes (optional for the library)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
