#!/usr/bin/env bash
# Runs sequential_register under `valgrind --leak-check=full` on the test
# preset, end to end: synthesize_inspection --preset test, build_reference.sh
# (stock colmap), anchor_register on the first labelled query anchors, then
# sequential_register (under valgrind) on the first NUM_FRAMES query frames.
# Fails if valgrind reports a memory error or a definite leak. Not part of CI
# (valgrind is ~50x slower); repeat it after changes to memory handling.
# Usage: scripts/valgrind_check.sh [WORK_DIR] [--num_frames N] [--build_dir DIR]
#          [--anchor_register 1]
#   WORK_DIR defaults to ./valgrind_check; its data/ folder (the rendered scene
#   and reference) is reused if present. --num_frames 0 takes every query
#   frame (default 24). --anchor_register 1 runs that command under valgrind
#   too. BUILD_DIR (default build-valgrind/) is configured Release with
#   ANCHORLOC_MATCHING_ISA=AVX2 (valgrind 3.19 has no AVX-512: the default
#   AVX-512 kernels stop it with SIGILL) and gets the three commands built.
#   Reports: WORK_DIR/valgrind_*.log.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="$root/valgrind_check"
num_frames=24
build_dir="$root/build-valgrind"
anchor_under_valgrind=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --num_frames) num_frames="$2"; shift 2 ;;
    --build_dir) build_dir="$2"; shift 2 ;;
    --anchor_register) anchor_under_valgrind="$2"; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) work="$1"; shift ;;
  esac
done
command -v valgrind > /dev/null || { echo "valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
export QT_QPA_PLATFORM=offscreen
start=$(date +%s)
step() { echo "== [$(( $(date +%s) - start )) s] $*" >&2; }

step "build"
"$root/scripts/install_dependencies.sh"
{ cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DANCHORLOC_MATCHING_ISA=AVX2
  cmake --build "$build_dir" --parallel "$(nproc)" \
    --target synthesize_inspection anchor_register sequential_register
} > "$work.build.log" 2>&1 || { tail -40 "$work.build.log" >&2; exit 1; }
bin="$build_dir/commands"
mkdir -p "$work"
data="$work/data"
if [[ ! -f "$data/reference/images.bin" ]]; then
  step "render the test scene and build the reference with stock colmap"
  rm -rf "$data"
  "$bin/synthesize_inspection" --preset test --output_path "$data" > "$work/synthesize.log" 2>&1
  "$root/scripts/build_reference.sh" "$data" > "$work/build_reference.log" 2>&1 || {
    tail -40 "$work/build_reference.log" >&2; exit 1; }
fi

# The first three labelled anchors of the query pass, matched with the
# reference frames labelled so (as test/e2e/registration_test.cc).
awk '$1 ~ /^query\// && $2 == 1 {print $1}' "$data/anchor_labels.txt" | head -3 > "$work/anchors.txt"
awk '$1 ~ /^db[12]\// && $2 == 1 {print $1}' "$data/anchor_labels.txt" > "$work/place_images.txt"
ls "$data/images/query" | sed 's|^|query/|' > "$work/all_frames.txt"
if [[ "$num_frames" -gt 0 ]]; then
  head -n "$num_frames" "$work/all_frames.txt" > "$work/frames.txt"
else
  cp "$work/all_frames.txt" "$work/frames.txt"
fi

# --errors-for-leak-kinds=definite: only definite leaks fail; "possibly lost"
# blocks of libraries' static state (glog, libgomp, OpenBLAS) are reported
# but not ours to fix.
valgrind_cmd=(valgrind --leak-check=full --show-leak-kinds=definite,possible
              --errors-for-leak-kinds=definite --error-exitcode=99 --num-callers=30)

# libtorch -> OpenCV -> libjxl loads libhwy, whose static initializer times
# itself with RDTSCP, an instruction valgrind 3.19 cannot run (SIGILL before
# main). Preload a stub of that one function (libjxl is never used here).
if ldd "$bin/sequential_register" | grep libhwy > /dev/null; then
  printf 'namespace hwy { namespace platform { double TimerResolution() { return 1e-9; } } }\n' \
    > "$work/hwy_timer_stub.cc"
  echo 'HWY_0 { global: *; };' > "$work/hwy_timer_stub.map"
  c++ -shared -fPIC -O1 -Wl,--version-script="$work/hwy_timer_stub.map" \
    "$work/hwy_timer_stub.cc" -o "$work/libhwy_timer_stub.so"
  valgrind_cmd=(env LD_PRELOAD="$work/libhwy_timer_stub.so" "${valgrind_cmd[@]}")
fi

rm -rf "$work/augmented" "$work/registered"
if [[ "$anchor_under_valgrind" == 1 ]]; then
  step "anchor_register under valgrind"
  "${valgrind_cmd[@]}" --log-file="$work/valgrind_anchor_register.log" \
    "$bin/anchor_register" --database_path "$data/database.db" --reference_path "$data/reference" \
    --anchor_list_path "$work/anchors.txt" --place_image_list_path "$work/place_images.txt" \
    --output_path "$work/augmented"
else
  step "anchor_register"
  "$bin/anchor_register" --database_path "$data/database.db" --reference_path "$data/reference" \
    --anchor_list_path "$work/anchors.txt" --place_image_list_path "$work/place_images.txt" \
    --output_path "$work/augmented" 2> "$work/anchor_register.log"
fi

step "sequential_register under valgrind ($(wc -l < "$work/frames.txt") frames)"
status=0
"${valgrind_cmd[@]}" --log-file="$work/valgrind_sequential_register.log" \
  "$bin/sequential_register" --database_path "$data/database.db" --input_path "$work/augmented" \
  --image_list_path "$work/frames.txt" --output_path "$work/registered" \
  2> "$work/sequential_register.log" || status=$?

for log in "$work"/valgrind_*.log; do
  echo "-- $(basename "$log"):" >&2
  grep -E "ERROR SUMMARY|(definitely|indirectly|possibly) lost:|still reachable:" "$log" |
    sed 's/^==[0-9]*== *//' >&2
done
if [[ $status -ne 0 ]]; then
  echo "scripts/valgrind_check.sh: FAILED (exit $status; see $work/valgrind_sequential_register.log)" >&2
  exit 1
fi
step "done: no memory error, no definite leak"
