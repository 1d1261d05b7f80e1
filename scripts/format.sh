#!/usr/bin/env bash
# Formats every C++ file git tracks with .clang-format (clang-format-14, as
# scripts/install_dependencies.sh installs it).
# Usage: scripts/format.sh            rewrite the files in place
#        scripts/format.sh --check    list the files that differ; exit 1 if any
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
clang_format=${CLANG_FORMAT:-clang-format-14}
mapfile -t files < <(git ls-files '*.h' '*.cc')
if [ "${1:-}" = "--check" ]; then
  unformatted=()
  for file in "${files[@]}"; do
    if ! "$clang_format" --dry-run --Werror "$file" > /dev/null 2>&1; then
      unformatted+=("$file")
    fi
  done
  if [ ${#unformatted[@]} -gt 0 ]; then
    echo "format.sh: not formatted (run scripts/format.sh): ${unformatted[*]}" >&2
    exit 1
  fi
  exit 0
fi
"$clang_format" -i "${files[@]}"
