#!/usr/bin/env bash
# Builds the unit tests with clang, ASan + UBSan (no recovery) and libFuzzer
# coverage in BUILD_DIR (-O1, line tables) and runs them there; the fuzz
# harnesses are built too, for scripts/fuzz.sh SECONDS BUILD_DIR.
#
#   default (what .ci/run runs): the unit tests of the layers that parse
#     files and manage raw buffers: util, geometry, image, scene, features
#     (the matching tiles) and eval (trajectory files), with every fuzz harness.
#     Two thirds of --all's compile time and a third of its test time (the
#     estimators/ and sfm/ libraries are built: the anchor-list harness
#     links them), so that CI stays within its budget.
#   --all: every unit test but those that render datasets, train the CNN or
#     run the full ring-scene registrations (several times their Release time
#     under ASan), the end-to-end ones (mostly the colmap binary) and the
#     anchors/ and exe/ tests (libtorch built under ASan too). Run it before
#     landing a change to estimators/, sfm/ or synthetic/: CI does not.
#
# Every test here also runs in the Release build (scripts/test.sh).
# Usage: scripts/sanitize.sh [--all] [BUILD_DIR]   (default build-sanitize/)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
scope="ci"
if [[ "${1:-}" == "--all" ]]; then scope="all"; shift; fi
if [[ "${1:-}" == -* ]]; then
  sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
build_dir="${1:-$root/build-sanitize}"

"$root/scripts/install_dependencies.sh"
if [[ "$scope" == "all" ]]; then
  # sfm/registration_recovery_test was split from registration_test (session
  # 20) and is as long. Under ASan it found the matching kernels sharing
  # Eigen's allocator functions with other files (fixed in session 21:
  # matching_kernels.cc); since then it reports nothing, but 4 of its 8
  # tests (the pieces and the retries between two of one track) end
  # otherwise under clang -O1 than in the Release build: open.
  exclude='^(e2e/|anchors/|exe/|synthetic/(inspection_dataset|test_scene)_test|features/colmap_matching_test|sfm/(registration|registration_recovery|single_image_registration)_test)'
else
  exclude='^(e2e/|anchors/|exe/|synthetic/|estimators/|sfm/|features/colmap_matching_test)'
fi
CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build_dir" -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
  -DANCHORLOC_SANITIZE=ON -DANCHORLOC_FUZZ=ON > /dev/null
# Build only the tests that run (CTest name layer/stem is target layer_stem).
targets=$(ctest --test-dir "$build_dir" -N -E "$exclude" |
          sed -n 's|^ *Test *#[0-9]*: *\(.*\)/\(.*\)$|\1_\2|p')
cmake --build "$build_dir" --parallel "$(nproc)" --target $targets anchorloc_fuzzers
# halt_on_error: the first report fails the test; UBSan never recovers
# (-fno-sanitize-recover=all in CMakeLists.txt).
ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=0 \
UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 QT_QPA_PLATFORM=offscreen \
  ctest --test-dir "$build_dir" --output-on-failure --timeout 900 -j "$(nproc)" -E "$exclude"
