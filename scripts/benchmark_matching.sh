#!/usr/bin/env bash
# Times our brute-force descriptor matcher against colmap 3.8's CPU matcher on
# the same image pair and prints the speed ratio and how many of colmap's raw
# matches are among ours.
#
# colmap: `colmap matches_importer --match_type pairs` on a one-pair list, its
# own "Matching block" time (SIFT matching plus geometric verification, the
# latter cut to 100 RANSAC trials). Ours: features_match_database_pair on the
# same database (MatchDescriptors only, median of the repetitions).
# Runs alternate, so both see the same machine load.
#
# Usage: scripts/benchmark_matching.sh [--build_dir DIR] [--image_path DIR]
#          [--image1 NAME --image2 NAME] [--work_dir DIR] [--repetitions N]
#          [--max_num_features N] [--peak_threshold T]
# Without --image_path, renders two 1280 x 960 frames of the synthetic test
# scene (needs the features_render_test_scene tool of the build). SIFT runs with
# peak_threshold 0.004 (colmap: 0.0067; max_num_features 8192), which gives
# about 4500 features per rendered frame.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="$root/build"
image_path=""
image1=""
image2=""
work_dir=""
repetitions=5
max_num_features=8192
peak_threshold=0.004
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build_dir) build_dir="$2"; shift 2 ;;
    --image_path) image_path="$2"; shift 2 ;;
    --image1) image1="$2"; shift 2 ;;
    --image2) image2="$2"; shift 2 ;;
    --work_dir) work_dir="$2"; shift 2 ;;
    --repetitions) repetitions="$2"; shift 2 ;;
    --max_num_features) max_num_features="$2"; shift 2 ;;
    --peak_threshold) peak_threshold="$2"; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "benchmark_matching.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done

match_tool="$build_dir/test/features/features_match_database_pair"
render_tool="$build_dir/test/features/features_render_test_scene"
if [[ ! -x "$match_tool" ]]; then
  echo "benchmark_matching.sh: $match_tool missing; build target features_match_database_pair" >&2
  exit 1
fi
command -v colmap > /dev/null || { echo "benchmark_matching.sh: colmap not on PATH" >&2; exit 1; }
export QT_QPA_PLATFORM=offscreen

if [[ -z "$work_dir" ]]; then
  work_dir="$(mktemp -d)"
  trap 'rm -rf "$work_dir"' EXIT
fi
mkdir -p "$work_dir"

if [[ -z "$image_path" ]]; then
  if [[ ! -x "$render_tool" ]]; then
    echo "benchmark_matching.sh: no --image_path and $render_tool missing" >&2
    exit 1
  fi
  "$render_tool" "$work_dir/scene" 2 1280 960 > /dev/null
  image_path="$work_dir/scene/images"
fi
if [[ -z "$image1" || -z "$image2" ]]; then
  mapfile -t names < <(cd "$image_path" && ls | sort | head -n 2)
  [[ ${#names[@]} -eq 2 ]] || { echo "benchmark_matching.sh: need 2 images in $image_path" >&2; exit 1; }
  image1="${names[0]}"
  image2="${names[1]}"
fi

database="$work_dir/features.db"
rm -f "$database"
colmap feature_extractor --database_path "$database" --image_path "$image_path" \
  --ImageReader.single_camera 1 --SiftExtraction.use_gpu 0 \
  --SiftExtraction.max_num_features "$max_num_features" \
  --SiftExtraction.peak_threshold "$peak_threshold" > "$work_dir/extraction.log" 2>&1 ||
  { cat "$work_dir/extraction.log" >&2; exit 1; }
printf '%s %s\n' "$image1" "$image2" > "$work_dir/pair.txt"

colmap_times=()
ours1_times=()
ours2_times=()
for ((r = 0; r < repetitions; ++r)); do
  cp "$database" "$work_dir/pair.db"
  colmap matches_importer --database_path "$work_dir/pair.db" \
    --match_list_path "$work_dir/pair.txt" --match_type pairs \
    --SiftMatching.use_gpu 0 --SiftMatching.num_threads 1 \
    --SiftMatching.max_num_trials 100 > "$work_dir/matching.log" 2>&1 ||
    { cat "$work_dir/matching.log" >&2; exit 1; }
  seconds="$(sed -n 's/.*Matching block \[1\/1\] in \([0-9.]*\)s.*/\1/p' "$work_dir/matching.log")"
  [[ -n "$seconds" ]] || { cat "$work_dir/matching.log" >&2; exit 1; }
  colmap_times+=("$(awk -v s="$seconds" 'BEGIN { print 1000 * s }')")
  "$match_tool" "$work_dir/pair.db" "$image1" "$image2" 1 1 > "$work_dir/ours1.txt"
  ours1_times+=("$(awk '$1 == "ours_ms" { print $2 }' "$work_dir/ours1.txt")")
  "$match_tool" "$work_dir/pair.db" "$image1" "$image2" 2 1 > "$work_dir/ours2.txt"
  ours2_times+=("$(awk '$1 == "ours_ms" { print $2 }' "$work_dir/ours2.txt")")
done

median() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
colmap_ms="$(median "${colmap_times[@]}")"
ours1_ms="$(median "${ours1_times[@]}")"
ours2_ms="$(median "${ours2_times[@]}")"
value() { awk -v k="$1" '$1 == k { $1 = ""; print substr($0, 2) }' "$work_dir/ours1.txt"; }

echo "pair: $image1 $image2 ($(value descriptors) descriptors), our kernels: $(value kernels_isa)"
echo "colmap CPU matcher (matching + verification): ${colmap_ms} ms (median of $repetitions)"
echo "ours, 1 thread:  ${ours1_ms} ms"
echo "ours, 2 threads: ${ours2_ms} ms"
awk -v c="$colmap_ms" -v a="$ours1_ms" -v b="$ours2_ms" \
  'BEGIN { printf "speedup (colmap / ours): %.2fx with 1 thread, %.2fx with 2 threads\n", c / a, c / b }'
echo "matches: ours $(value ours_matches), colmap $(value colmap_matches)," \
     "colmap's among ours $(value colmap_in_ours) ($(value colmap_in_ours_ratio))"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
