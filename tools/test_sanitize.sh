#!/usr/bin/env bash
# The fast suite under AddressSanitizer and UndefinedBehaviorSanitizer
# (-fsanitize=address,undefined plus float-cast-overflow, which GCC's
# 'undefined' leaves out: a double too large for the integer it is cast to;
# -fno-sanitize-recover=all; any report fails
# the test that triggers it), built in its own directory (build-asan/,
# benchmarks and the Python module off: an ASan module cannot load into an
# uninstrumented interpreter), then one short sweep interrupted part-way
# (with finished runs in its journal: tools/check_sweep_resume.sh), resumed,
# run again in two shards and merged: the tables must agree. .ci/run calls it
# after tools/test.sh; it expects tools/setup.sh to have run.
#
# Cases that only repeat sanitized code at a larger size are left out
# (SAFEQP_SANITIZE_EXCLUDE, a ctest -E regex): the figure tools (Python
# driving the same binary), reproduce and the 1e5-instance solver sweeps,
# which the QP fuzz harness (tools/fuzz.sh) covers, and the three slowest
# identification fits (20-40 s each unsanitized: the real log, irregular
# sampling, velocities), whose fitting code the kept identify cases run.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${SAFEQP_ASAN_BUILD_DIR:-build-asan}"
jobs="$(nproc)"
exclude="${SAFEQP_SANITIZE_EXCLUDE:-^figures$|reproduce|1e5 random|1e6 random|15 to 24 rows|real log: the identified model beats|irregularly sampled positions|noiseless synthetic velocities}"
flags="-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer"
start=$(date +%s)
# -O1: the sanitizers' checks need no more, and it compiles in about half the
# time of -O3; only the targets the fast suite runs (the executable, the
# test binary and, with help2man, the man page cli_conventions reads) are built.
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DSAFEQP_BUILD_BENCH=OFF -DSAFEQP_BUILD_PYTHON=OFF \
  -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" -DCMAKE_C_FLAGS_RELEASE="-O1 -DNDEBUG" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined,float-cast-overflow" >/dev/null
targets=(safeqp safeqp_tests)
command -v help2man >/dev/null && targets+=(safeqp_man)
cmake --build "$build" -j "$jobs" --target "${targets[@]}"
built=$(date +%s)
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --test-dir "$build" -L fast -E "$exclude" --output-on-failure -j "$jobs"
tested=$(date +%s)

# Sweep: interrupted once its journal holds finished runs (the check fails
# unless an unfinished run was left), resumed, and sharded + merged; the two
# tables agree.
bin="$build/apps/safeqp"
[[ -x "$bin" ]] || bin="$(find "$build" -name safeqp -type f -perm -u+x | head -n 1)"
bash tools/check_sweep_resume.sh "$bin"
done_t=$(date +%s)
echo "sanitized: build $((built - start)) s, fast suite $((tested - built)) s," \
  "sweep resume/merge $((done_t - tested)) s, load $(cut -d' ' -f1-3 /proc/loadavg)"
