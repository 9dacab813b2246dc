#!/usr/bin/env bash
# Installs the Debian 12 packages safeqp needs (only those missing) and builds
# it in Release into build/. Run as root on a fresh machine. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(g++ make cmake libeigen3-dev libceres-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
          libhdf5-dev catch2 libbenchmark-dev python3-matplotlib python3-h5py
          python3-numpy python3-scipy python3-pil python3-yaml python3-pytest
          clang-format pybind11-dev python3-dev
          hdf5-tools python3-pandas help2man  # h5dump and pandas in tests, the man page
          clang)  # clang: libFuzzer harnesses (tools/fuzz.sh)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q "${missing[@]}"
fi

build_dir=${SAFEQP_BUILD_DIR:-build}
# Explicit options: a build directory configured earlier keeps its cached values otherwise.
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DSAFEQP_BUILD_IDENT=ON >/dev/null
cmake --build "$build_dir" -j "$(nproc)"
