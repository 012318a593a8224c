#!/usr/bin/env bash
# Build OpenModelica's OMSimulator from a source tree already on this machine (nothing is
# downloaded), for the cross-tool table and the interop tests:
#
#   bash benchmarks/build_omsimulator.sh SOURCE PREFIX [JOBS]
#   export ROVER_COSIM_OMSIMULATOR=PREFIX     # tests/third_party/masters.py looks there
#
# SOURCE: an OMSimulator checkout with its 3rdParty submodule filled in (e.g. a clone with
# --recurse-submodules; checked here: OMSimulator b3cd4589, 3rdParty 1168b8e, Nov 2025).
# PyPI's OMSimulator package downloads its binaries at install time, which a closed network
# refuses. Needs cmake >= 3.20 and a C++17 compiler; about 15 min on 2 cores.
set -euo pipefail
if [[ $# -lt 2 ]]; then
    echo "usage: $0 SOURCE PREFIX [JOBS]" >&2
    exit 2
fi
source=$(realpath "$1")
prefix=$(realpath -m "$2")
jobs=${3:-$(nproc)}
for need in CMakeLists.txt src/OMSimulatorLib 3rdParty/CMakeLists.txt; do
    if [[ ! -e "$source/$need" ]]; then
        echo "$0: $source/$need missing: expected an OMSimulator source tree with its 3rdParty submodule" >&2
        exit 2
    fi
done
build="$source/build-rover-cosim"
cmake -S "$source" -B "$build" -DCMAKE_INSTALL_PREFIX="$prefix" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" --target install -j "$jobs"
"$prefix/bin/OMSimulator" --version
echo "export ROVER_COSIM_OMSIMULATOR=$prefix"
