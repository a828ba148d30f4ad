#!/usr/bin/env bash
# clang-format over the project's C++ files. --check: fail (and list files) if any would change.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files -co --exclude-standard -- '*.cpp' '*.hpp' '*.h' '*.c' | grep -v '^build')
[ ${#files[@]} -eq 0 ] && exit 0
if [ "${1:-}" = "--check" ]; then
  bad=0
  for f in "${files[@]}"; do
    [ -f "$f" ] || continue
    if ! clang-format --style=file "$f" | cmp -s - "$f"; then echo "needs clang-format: $f" >&2; bad=1; fi
  done
  exit $bad
fi
clang-format --style=file -i "${files[@]}"
