#!/usr/bin/env bash
# Sets up (tools/setup.sh) and reproduces the paper's results into OUT_DIR
# (default results/): Example 1 (infeasible conventional QP), the maps of
# Examples 2 and 3 with their Lipschitz figures at three grid spacings, the
# feasible-set figure, PNG plots and OUT_DIR/summary.md.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results}
bash tools/setup.sh
bin=${SAFEQP_BUILD_DIR:-build}/apps/safeqp
mkdir -p "$out"
py=/usr/bin/python3

echo "== Example 1"
"$bin" qp scenarios/paper/example1.yaml | tee "$out/example1.txt"
"$bin" qp scenarios/paper/example1.yaml --json > "$out/example1.json"

for ex in example2 example3; do
  echo "== ${ex}"
  for n in 151 301 601; do
    "$bin" map "scenarios/paper/${ex}.yaml" --grid "$n" -o "$out/${ex}_grid${n}.h5" --json \
      > "$out/${ex}_grid${n}.json"
  done
  "$bin" map "scenarios/paper/${ex}.yaml" -o "$out/${ex}.h5"
  "$py" tools/plot_map.py "$out/${ex}.h5"
done

"$py" tools/summarize_maps.py "$out" > "$out/summary.md"
cat "$out/summary.md"
