#!/usr/bin/env bash
# Sets up (tools/setup.sh) and runs the whole test suite: the fast unit tests
# and the slow ones (brute-force QP oracle on 10^6 instances, ...).
# `ctest --test-dir build -L fast` runs only the fast part.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
ctest --test-dir "${SAFEQP_BUILD_DIR:-build}" --output-on-failure -j "$(nproc)"
