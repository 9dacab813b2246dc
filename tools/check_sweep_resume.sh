#!/usr/bin/env bash
# Sweep resume and merge check: tests/fixtures/sweep/resume.yaml (16 runs) is
# interrupted with SIGINT once its journal holds at least K finished runs
# (default 2), and the check fails loudly unless that left an unfinished run
# behind: exit 1, no table, a journal holding K..15 runs. The same command then
# resumes from the journal; the sweep is run again in two shards and merged,
# and the two tables must agree exactly.
#   bash tools/check_sweep_resume.sh BIN [K]
# tools/test_sanitize.sh runs it on the sanitized build.
set -euo pipefail
cd "$(dirname "$0")/.."
bin="$1"
k="${2:-2}"
sweep=tests/fixtures/sweep/resume.yaml
total=16 # 8 points x 2 filters
tmp="$(mktemp -d)"
pid=""
cleanup() {
  [[ -z "$pid" ]] || kill "$pid" 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "check_sweep_resume: FAILED: $*" >&2
  exit 1
}
journal="$tmp/full.h5.journal"
# Finished runs in the journal: every line after the header.
runs_in_journal() {
  if [[ -f "$journal" ]]; then
    local lines
    lines=$(wc -l <"$journal")
    echo $((lines > 0 ? lines - 1 : 0))
  else
    echo 0
  fi
}

"$bin" sweep "$sweep" -o "$tmp/full.h5" -j 2 >/dev/null 2>"$tmp/interrupted.err" &
pid=$!
# Poll the journal (10 ms steps, 10 min at most) until K runs are in it.
polls=0
while kill -0 "$pid" 2>/dev/null && (($(runs_in_journal) < k)); do
  sleep 0.01
  polls=$((polls + 1))
  ((polls < 60000)) || fail "no $k runs in $journal after 10 min"
done
kill -INT "$pid" 2>/dev/null || true
status=0
wait "$pid" || status=$?
pid=""
done_runs=$(runs_in_journal)
if [[ -f "$tmp/full.h5" ]]; then
  fail "the sweep finished before it was interrupted (status $status): the resume is not" \
    "tested; make $sweep longer"
fi
[[ $status -eq 1 ]] || fail "the interrupted sweep exited $status, not 1: $(cat "$tmp/interrupted.err")"
grep -q "interrupted: $done_runs of $total runs" "$tmp/interrupted.err" ||
  fail "no 'interrupted: $done_runs of $total runs' message: $(cat "$tmp/interrupted.err")"
((done_runs >= k && done_runs < total)) ||
  fail "the journal holds $done_runs runs after the interruption (wanted $k to $((total - 1)))"
echo "interrupted with $done_runs of $total runs in the journal"

"$bin" sweep "$sweep" -o "$tmp/full.h5" -j 2 >/dev/null
[[ -f "$tmp/full.h5" && ! -e "$journal" ]] || fail "the resumed sweep left no table or kept its journal"
"$bin" sweep "$sweep" -o "$tmp/s1.h5" --shard 1/2 >/dev/null
"$bin" sweep "$sweep" -o "$tmp/s2.h5" --shard 2/2 >/dev/null
"$bin" merge "$tmp/s1.h5" "$tmp/s2.h5" -o "$tmp/merged.h5" >/dev/null
"$bin" compare "$tmp/full.h5" "$tmp/merged.h5" --abs 0 --rel 0
