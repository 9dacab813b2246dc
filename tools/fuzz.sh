#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz (clang, -DSAFEQP_FUZZ=ON, in
# build-fuzz/) and runs each for SECONDS seconds (default 60), seeded with
# the repository's YAML files and fixtures. Run before a release:
#   bash tools/fuzz.sh            # every harness, 60 s each
#   bash tools/fuzz.sh 600 qp     # one harness, 10 min
# Corpora grow in build-fuzz/corpus/<harness>/; a finding is written to
# build-fuzz/findings/<harness>/ and the script exits 1. Turn each finding
# into a regression fixture of the normal suite (tests/fixtures/qp/*.txt for
# the QP harness: SAFEQP_FUZZ_PRINT=1 build-fuzz/tests/fuzz/fuzz_qp FILE
# prints it in that format; YAML findings go to tests/fixtures/...).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
harnesses=("$@")
[[ ${#harnesses[@]} -gt 0 ]] || harnesses=(scenario sweep ident_config ident_log qp)
build="${SAFEQP_FUZZ_BUILD_DIR:-build-fuzz}"
jobs="${SAFEQP_FUZZ_JOBS:-2}"

cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_COMPILER=clang++ -DSAFEQP_FUZZ=ON -DSAFEQP_BUILD_TESTS=OFF \
  -DSAFEQP_BUILD_BENCH=OFF >/dev/null
targets=()
for h in "${harnesses[@]}"; do targets+=("fuzz_$h"); done
cmake --build "$build" -j "$jobs" --target "${targets[@]}"

seed() {  # seed HARNESS FILES...: copy the files into the corpus once
  local dir="$build/corpus/$1"
  shift
  mkdir -p "$dir"
  for f in "$@"; do
    [[ -f "$f" ]] || continue
    local name
    name="seed_$(echo "$f" | tr '/' '_')"
    [[ -e "$dir/$name" ]] || head -c 8192 "$f" >"$dir/$name"
  done
}
shopt -s nullglob
seed scenario scenarios/*/*.yaml tests/fixtures/*/*.yaml
seed sweep scenarios/sweeps/*.yaml tests/fixtures/sweep/*.yaml
seed ident_config identification/data/*.yaml identification/data/bad/*.yaml scenarios/models/*.yaml \
  scenarios/replay/*.yaml
mkdir -p "$build/corpus/ident_log"
for f in identification/data/*.txt identification/data/bad/*.txt; do
  out="$build/corpus/ident_log/seed_$(basename "$f")"
  [[ -e "$out" ]] || { printf '\0'; head -n 40 "$f"; } >"$out"
done
seed qp
status=0
for h in "${harnesses[@]}"; do
  mkdir -p "$build/findings/$h"
  echo "== fuzz_$h: ${seconds} s"
  if ! "$build/tests/fuzz/fuzz_$h" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len=8192 -artifact_prefix="$build/findings/$h/" -print_final_stats=1 \
    "$build/corpus/$h" 2>"$build/findings/$h.log"; then
    echo "fuzz_$h: FINDING (see $build/findings/$h/ and $build/findings/$h.log)"
    status=1
  fi
  grep -E "^stat::(number_of_executed_units|peak_rss_mb)|cov: " "$build/findings/$h.log" | tail -3 || true
done
exit "$status"
