#!/usr/bin/env bash
# Checks that every tracked C++ file is formatted with the project's .clang-format
# (clang-format 14, Debian's clang-format package). Exit 1 lists the files that
# differ; `clang-format -i FILE` fixes one.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang-format >/dev/null; then
  echo "check_format: clang-format not found (apt-get install clang-format)" >&2
  exit 2
fi
bad=()
while IFS= read -r f; do
  if ! clang-format --style=file "$f" | cmp -s - "$f"; then bad+=("$f"); fi
done < <(git ls-files '*.cc' '*.h' '*.cpp' '*.hpp')
if ((${#bad[@]})); then
  echo "check_format: ${#bad[@]} file(s) differ from .clang-format:" >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
echo "check_format: all C++ files formatted"
