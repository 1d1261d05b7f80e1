#!/usr/bin/env bash
# Wall time of a local batch (scripts/batch_localize.sh) against running its
# videos one after another, on this machine's cores.
#
#   1. REF_DIR from DATA_DIR (scripts/make_reference_dir.sh), unless WORK_DIR
#      has one.
#   2. --num_videos H.264 videos of DATA_DIR's query pass, all from its first
#      frame (an inspection starts at the insert point), of different lengths:
#      half the pass, then longer by equal steps.
#   3. The batch with --jobs 1 (one video at a time, each with every core),
#      then with each of --jobs_list (each video with the cores over the
#      jobs, at least one), each into its own folder.
# Prints a table: jobs, threads a video, wall s, speed-up over --jobs 1, and
# the frames registered (from summary.csv), which must not change with jobs.
#
# Usage: scripts/benchmark_batch.sh DATA_DIR WORK_DIR [--num_videos 4]
#          [--jobs_list "2 4"] [-- BATCH_OPTIONS...]
# DATA_DIR: a synthesize_inspection dataset built by scripts/build_reference.sh.
# BATCH_OPTIONS go to every batch (default --SiftMatching.max_num_trials 200,
# as build_reference.sh matches).
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
fail() { echo "benchmark_batch.sh: $*" >&2; exit 1; }
if [[ $# -lt 2 || "$1" == "-h" || "$1" == "--help" ]]; then usage; exit 0; fi
data_dir="$(cd "$1" && pwd)"
mkdir -p "$2"
work="$(cd "$2" && pwd)"
shift 2
num_videos=4
jobs_list="2 4"
batch_options=(--SiftMatching.max_num_trials 200)
while [[ $# -gt 0 ]]; do
  case "$1" in
    --num_videos) num_videos="$2"; shift 2 ;;
    --jobs_list) jobs_list="$2"; shift 2 ;;
    --) shift; batch_options=("$@"); break ;;
    *) fail "unknown option $1 (see -h)" ;;
  esac
done
[[ "$num_videos" =~ ^[1-9][0-9]*$ ]] || fail "--num_videos '$num_videos': a positive integer"
scripts="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
[[ -d "$work/REF" ]] || bash "$scripts/make_reference_dir.sh" "$data_dir" "$work/REF"

num_query=$(find "$data_dir/images/query" -name '*.png' | wc -l)
(( num_query >= 2 )) || fail "$data_dir/images/query holds $num_query frames"
mkdir -p "$work/videos"
printf 'id\tpath\n' > "$work/manifest.tsv"
for (( k = 0; k < num_videos; ++k )); do
  length=$(( num_query / 2 + k * num_query / (2 * num_videos) ))
  video="$work/videos/video_$k.mp4"
  [[ -f "$video" ]] || ffmpeg -nostdin -v error -framerate 10 -i "$data_dir/images/query/%06d.png" \
    -frames:v "$length" -c:v libx264 -crf 18 -pix_fmt yuv420p "$video"
  printf 'video_%d\t%s\n' "$k" "$video" >> "$work/manifest.tsv"
done

cores=$(nproc)
results=()
for jobs in 1 $jobs_list; do
  threads=$(( cores / jobs )); (( threads >= 1 )) || threads=1
  out="$work/batch_jobs$jobs"
  rm -rf "$out"
  start=$(date +%s.%N)
  bash "$scripts/batch_localize.sh" --manifest "$work/manifest.tsv" --reference_dir "$work/REF" \
    --output_path "$out" --jobs "$jobs" --num_threads "$threads" "${batch_options[@]}" \
    2> "$work/batch_jobs$jobs.log" || fail "the batch with --jobs $jobs failed (see $work/batch_jobs$jobs.log)"
  wall=$(echo "$(date +%s.%N) - $start" | bc)
  registered=$(awk -F, 'NR > 1 { r += $5; f += $4 } END { printf "%d/%d", r, f }' "$out/summary.csv")
  results+=("$jobs $threads $wall $registered")
done

echo "| jobs | threads a video | wall s | speed-up over one at a time | frames registered |"
echo "|---:|---:|---:|---:|---:|"
base=""
for line in "${results[@]}"; do
  read -r jobs threads wall registered <<< "$line"
  [[ -n "$base" ]] || base="$wall"
  awk -v j="$jobs" -v t="$threads" -v w="$wall" -v b="$base" -v r="$registered" \
    'BEGIN { printf "| %d | %d | %.1f | %.2fx | %s |\n", j, t, w, b / w, r }'
done
echo "($num_videos videos of $num_query frames' pass, $cores cores; outputs in $work)"
