#!/usr/bin/env bash
# Fails when a tracked C++ file differs from what clang-format makes of it with the repo's .clang-format.
set -euo pipefail
cd "$1"
if ! command -v clang-format >/dev/null; then
  echo "check_format: clang-format is not installed (scripts/install-deps.sh installs it)" >&2
  exit 1
fi
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h')
bad=0
for f in "${files[@]}"; do
  if ! clang-format --dry-run --Werror "$f" >/dev/null 2>&1; then
    echo "not clang-format clean: $f (clang-format -i $f)" >&2
    bad=$((bad + 1))
  fi
done
echo "check_format: ${#files[@]} files, $bad not clean"
[ "$bad" -eq 0 ]
