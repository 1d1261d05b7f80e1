#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs every test.
# Usage: scripts/test.sh [BUILD_DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${1:-$root/build}"
start=$(date +%s)
"$root/scripts/build.sh" "$build_dir"
built=$(date +%s)
cd "$build_dir"
QT_QPA_PLATFORM=offscreen ctest --output-on-failure --timeout 1200 -j "$(nproc)"
end=$(date +%s)
echo "scripts/test.sh: passed in $(( end - start )) s (install and build $(( built - start )) s," \
     "tests $(( end - built )) s)" >&2
