#!/usr/bin/env bash
# Pinocchio's benchmark plus two cases that do the same work as phorce's calls
# (forwardKinematics + updateFramePlacements; crba in the WORLD convention): the anchor's
# bench.cpp patched with extra_cases.patch, compiled with run.sh's flags against the venv that
# ../shared/anchors/pinocchio-bench/run.sh creates (run that first).
#
#   benches/pinocchio/run_extended.sh [WORKDIR]    (default /tmp/pinocchio-bench-extended)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
anchor=$(cd "$here/../../../shared/anchors/pinocchio-bench" && pwd)
work=${1:-/tmp/pinocchio-bench-extended}
venv=${PIN_VENV:-/tmp/pinocchio-bench/.venv}
[[ -x $venv/bin/python ]] || { echo "run $anchor/run.sh first (it creates $venv)" >&2; exit 1; }
mkdir -p "$work"
if [[ ! -x $work/bench_native ]]; then
  cp "$anchor/bench.cpp" "$work/bench.cpp"
  chmod u+w "$work/bench.cpp"
  patch -s -d "$work" -p0 < "$here/extra_cases.patch"
  sp=$("$venv/bin/python" -c "import site; print(site.getsitepackages()[0])")
  P=$sp/cmeel.prefix
  # The flags of run.sh, unchanged.
  g++ -O3 -march=native -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1 -std=c++17 -DNDEBUG \
    -I"$P/include" -I"$P/include/eigen3" -I"$P/include/urdfdom_headers" -I"$P/include/urdfdom" \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
    -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_WITH_URDFDOM \
    -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 \
    -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 -Wno-deprecated-declarations \
    "$work/bench.cpp" -o "$work/bench_native" -L"$P/lib" -Wl,-rpath,"$P/lib" \
    -lpinocchio_parsers -lpinocchio_default 2>/dev/null
fi
pin=""; command -v taskset >/dev/null && pin="taskset -c 1"
$pin "$work/bench_native" "$anchor/panda.urdf" "${REPS:-20}" "${CALLS:-100000}"
