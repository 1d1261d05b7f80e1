#!/usr/bin/env bash
# The repeated-parts stress of issue #16 (synthesize_inspection --preset
# test_dash, test_faint_dash or test_blurred_dash): the test preset's chamber with a dash in the
# query (from 2 s the probe moves three times as fast with a 0.08 s shutter,
# and colmap finds no feature in most of those frames), then
# scripts/benchmark.sh on it with one anchor (query frame 0) and the
# reference frames labelled as seeing the insert point as place images: every
# method, one table, wrong = more than 5 mm off.
#   dash        1.2 s; the preset's deposits, soot and streaks tell the 20
#               swirler copies apart
#   faint_dash  1.5 s; no deposits or streaks, soot 0.03, texture contrast
#               0.08: the copies differ only by faint noise
#   blurred_dash  as dash at twice the speed with a 0.04 s shutter: the
#               frames keep a few features, matched with each other but
#               hardly with the reference (bridging's stress)
# Usage: scripts/benchmark_stress.sh [--variant dash|faint_dash|blurred_dash] [--output_path OUT]
#          [--build_dir DIR] [benchmark.sh options ...]
#   OUT defaults to ./stress_<variant>; OUT/data (the rendered dataset and its
#   reference) is kept between runs, the rest replaced.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
variant=faint_dash
output=""
build_dir="$root/build"
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --variant) variant="$2"; shift 2 ;;
    --output_path) output="$2"; shift 2 ;;
    --build_dir) build_dir="$2"; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) extra+=("$1"); shift ;;
  esac
done
case "$variant" in dash|faint_dash|blurred_dash) ;; *) echo "benchmark_stress.sh: --variant dash|faint_dash|blurred_dash" >&2; exit 2 ;; esac
[[ -n "$output" ]] || output="$PWD/stress_$variant"
mkdir -p "$output"
output="$(cd "$output" && pwd)"
if [[ ! -e "$output/data/scene.txt" ]]; then
  rm -rf "$output/data"
  echo "== rendering the $variant stress into $output/data" >&2
  "$build_dir/commands/synthesize_inspection" --preset "test_$variant" --output_path "$output/data" \
    > "$output/render.log" 2>&1 || { tail -20 "$output/render.log" >&2; exit 1; }
  mv "$output/render.log" "$output/data/render.log"  # benchmark.sh replaces all but data/
fi
exec "$root/scripts/benchmark.sh" --preset test --data_dir "$output/data" --output_path "$output" \
  --anchors labels --max_label_anchors 1 --build_dir "$build_dir" "${extra[@]}"
