#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs every test.
# Usage: scripts/test.sh [BUILD_DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${1:-$root/build}"
start=$(date +%s)
"$root/scripts/build.sh" "$build_dir"
cd "$build_dir"
QT_QPA_PLATFORM=offscreen ctest --output-on-failure --timeout 1200 -j "$(nproc)"
echo "scripts/test.sh: passed in $(( $(date +%s) - start )) s" >&2
