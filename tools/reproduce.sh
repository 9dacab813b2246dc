#!/usr/bin/env bash
# Sets up (tools/setup.sh) and reproduces the paper's results into OUT_DIR
# (default results/) with `safeqp reproduce`: Examples 1-3, Sec. VI-A (models
# identified from the flight log), Sec. VI-B and VI-C, HDF5 files, model files,
# PNG figures, GIF animations, OUT_DIR/summary.md and OUT_DIR/claims.json.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results}
bash tools/setup.sh
"${SAFEQP_BUILD_DIR:-build}/apps/safeqp" reproduce -o "$out"
