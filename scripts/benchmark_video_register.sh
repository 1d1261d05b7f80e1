#!/usr/bin/env bash
# video_register against the stock per-video chain, on a synthesize_inspection
# dataset whose reference scripts/build_reference.sh built (DATA_DIR holds
# images/, database.db, reference/, anchor_labels.txt, ground_truth/,
# feature_extractor_options.txt and build_reference_work/vocab_tree.bin).
#
#   1. REF_DB: database.db without the query's rows (sqlite3), what a user
#      keeps of the reference; the place images and the anchors from
#      anchor_labels.txt (the first --num_anchors labelled query frames, or
#      --anchor_list_path), the same for both chains.
#   2. The query encoded as an H.264 mp4 (ffmpeg, CRF 18, 30 frames/s; timed
#      apart: the inspector's video exists already).
#   3. video_register on the mp4, timed; then again live (--live 1), its
#      frames arriving at --live_fps, for its latency figures.
#   4. The stock chain on a copy of REF_DB, each step timed: colmap
#      feature_extractor (the query PNGs, the reference's extraction options),
#      sequential_matcher (--overlap, the query's pairs: the reference's are in
#      the database already), vocab_tree_retriever + matches_importer (each
#      frame with its --num_images best reference images), anchor_register,
#      sequential_register.
#   5. evaluate_trajectory of both on the query frames (video_register's
#      frame_NNNNNN named back to query/NNNNNN.png).
# Prints the table, the times, frames/s and the ratio, and writes them to
# OUTPUT/benchmark_video_register.md.
#
# Usage: scripts/benchmark_video_register.sh DATA_DIR [--output_path DIR]
#          [--num_anchors N] [--anchor_list_path LIST] [--overlap N]
#          [--num_images N] [--max_num_trials N] [--num_threads N]
#          [--live_fps F] [--build_dir DIR]
# Defaults: --output_path ./benchmark_video_register, 5 anchors, overlap 25 and
# 20 images (10 and 10 for the test preset, as build_reference.sh), 200
# verification trials, 2 threads, live at 10 frames/s (0: no live run),
# build/. DATA_DIR is only read.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
if [[ $# -lt 1 || "$1" == "-h" || "$1" == "--help" ]]; then usage; exit 0; fi
[[ -d "$1" ]] || { echo "benchmark_video_register.sh: DATA_DIR '$1' is not a folder (see -h)" >&2; exit 1; }
data="$(cd "$1" && pwd)"
shift
output="$PWD/benchmark_video_register"
num_anchors=5
anchor_list=""
preset="$(sed -n 's/^preset = //p' "$data/scene.txt" 2>/dev/null || true)"
overlap=25
num_images=20
if [[ "$preset" == "test" ]]; then overlap=10; num_images=10; fi
max_num_trials=200
num_threads=2
live_fps=10
build_dir="$root/build"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --output_path) output="$2"; shift 2 ;;
    --num_anchors) num_anchors="$2"; shift 2 ;;
    --anchor_list_path) anchor_list="$(cd "$(dirname "$2")" && pwd)/$(basename "$2")"; shift 2 ;;
    --overlap) overlap="$2"; shift 2 ;;
    --num_images) num_images="$2"; shift 2 ;;
    --max_num_trials) max_num_trials="$2"; shift 2 ;;
    --num_threads) num_threads="$2"; shift 2 ;;
    --live_fps) live_fps="$2"; shift 2 ;;
    --build_dir) build_dir="$(cd "$2" && pwd)"; shift 2 ;;
    *) echo "benchmark_video_register.sh: unknown option $1 (see -h)" >&2; exit 2 ;;
  esac
done
for needed in images database.db reference anchor_labels.txt ground_truth \
              feature_extractor_options.txt build_reference_work/vocab_tree.bin; do
  [[ -e "$data/$needed" ]] || { echo "benchmark_video_register.sh: $data/$needed is missing (run scripts/build_reference.sh)" >&2; exit 1; }
done
bin="$build_dir/commands"
colmap_bin="${COLMAP:-colmap}"
export QT_QPA_PLATFORM=offscreen
source "$root/scripts/colmap_functions.sh"
mkdir -p "$output"
output="$(cd "$output" && pwd)"
log="$output/log.txt"
: > "$log"
timings="$output/timings.txt"
: > "$timings"
# step NAME COMMAND...: runs it (output to the log) and appends "NAME wall_s".
step() {
  local name="$1"
  shift
  echo "== $name" >> "$log"
  local start end
  start=$(date +%s.%N)
  "$@" >> "$log" 2>&1 || { echo "benchmark_video_register.sh: $name failed; see $log" >&2; exit 1; }
  end=$(date +%s.%N)
  echo "$name $(echo "$end - $start" | bc)" >> "$timings"
}
seconds() { awk -v n="$1" '$1 == n { print $2 }' "$timings"; }

# 1. REF_DB, lists, anchors.
reference_db="$output/reference.db"
rm -f "$reference_db"
cp "$data/database.db" "$reference_db"
query="(select image_id from images where name like 'query/%')"
sqlite3 "$reference_db" "delete from keypoints where image_id in $query;
  delete from descriptors where image_id in $query;
  delete from matches where pair_id / 2147483647 in $query or pair_id % 2147483647 in $query;
  delete from two_view_geometries where pair_id / 2147483647 in $query
    or pair_id % 2147483647 in $query;
  delete from images where image_id in $query;
  delete from cameras where camera_id not in (select camera_id from images);"
(cd "$data/images" && ls query/*.png) > "$output/frames.txt"
(cd "$data/images" && ls db1/*.png db2/*.png) > "$output/reference_images.txt"
awk '$1 ~ /^db[12]\// && $2 == 1 {print $1}' "$data/anchor_labels.txt" > "$output/place_images.txt"
if [[ -n "$anchor_list" ]]; then
  awk '!/^#/ && NF {print $1}' "$anchor_list" > "$output/anchors.txt"
else
  awk '$1 ~ /^query\// && $2 == 1 {print $1}' "$data/anchor_labels.txt" | head -n "$num_anchors" \
    > "$output/anchors.txt"
fi
[[ -s "$output/anchors.txt" ]] || { echo "benchmark_video_register.sh: no anchors" >&2; exit 1; }
sed -E 's#^query/([0-9]+)\.png$#frame_\1#' "$output/anchors.txt" > "$output/video_anchors.txt"
mapfile -t extraction < "$data/feature_extractor_options.txt"
# shellcheck disable=SC2206
extraction_options=(${extraction[@]})
sift_options=()
for ((k = 0; k < ${#extraction_options[@]}; k += 2)); do
  case "${extraction_options[k]}" in
    --SiftExtraction.*) sift_options+=("${extraction_options[k]}" "${extraction_options[k + 1]}") ;;
  esac
done

# 2. The video.
rm -f "$output/query.mp4"
step encode_video ffmpeg -nostdin -v error -framerate 30 -i "$data/images/query/%06d.png" \
  -c:v libx264 -crf 18 -pix_fmt yuv420p "$output/query.mp4"

# 3. video_register.
rm -rf "$output/video_register"
step video_register "$bin/video_register" --reference_path "$data/reference" \
  --database_path "$reference_db" --place_image_list_path "$output/place_images.txt" \
  --video_path "$output/query.mp4" --anchor_list_path "$output/video_anchors.txt" \
  --output_path "$output/video_register" --VideoRegistration.num_threads "$num_threads" \
  "${sift_options[@]}"
sed -E 's#^frame_([0-9]+)#query/\1.png#' "$output/video_register/trajectory.txt" \
  > "$output/video_register_trajectory.txt"
# 3b. Live: the video's frames arriving at --live_fps (a camera), each pose
# given as the frames come; its latency figures are the log's last line.
if [[ "$live_fps" != 0 ]]; then
  rm -rf "$output/video_register_live"
  step video_register_live "$bin/video_register" --reference_path "$data/reference" \
    --database_path "$reference_db" --place_image_list_path "$output/place_images.txt" \
    --video_path "$output/query.mp4" --anchor_list_path "$output/video_anchors.txt" \
    --output_path "$output/video_register_live" --VideoRegistration.num_threads "$num_threads" \
    --live 1 --VideoRegistration.live_fps "$live_fps" "${sift_options[@]}"
  sed -E 's#^frame_([0-9]+)#query/\1.png#' "$output/video_register_live/live_trajectory.txt" \
    > "$output/video_register_live_trajectory.txt"
fi

# 4. The stock chain.
stock_db="$output/stock.db"
rm -f "$stock_db"
cp "$reference_db" "$stock_db"
matching=(--SiftMatching.use_gpu 0 --SiftMatching.num_threads "$num_threads"
          --SiftMatching.max_num_trials "$max_num_trials")
step feature_extractor "$colmap_bin" feature_extractor --database_path "$stock_db" \
  --image_path "$data/images" --image_list_path "$output/frames.txt" \
  --ImageReader.single_camera_per_folder 1 "${extraction_options[@]}" \
  --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads "$num_threads"
step sequential_matcher "$colmap_bin" sequential_matcher --database_path "$stock_db" \
  "${matching[@]}" --SequentialMatching.overlap "$overlap" \
  --SequentialMatching.quadratic_overlap 0 --SequentialMatching.loop_detection 0
step vocab_tree_retriever retrieve_pairs "$stock_db" "$data/build_reference_work/vocab_tree.bin" \
  "$output/reference_images.txt" "$output/frames.txt" "$num_images" "$output/retrieval.txt" \
  "$output/query_pairs.txt"
step matches_importer "$colmap_bin" matches_importer --database_path "$stock_db" \
  --match_list_path "$output/query_pairs.txt" --match_type pairs "${matching[@]}"
rm -rf "$output/augmented" "$output/stock_chain"
step anchor_register "$bin/anchor_register" --database_path "$stock_db" \
  --reference_path "$data/reference" --anchor_list_path "$output/anchors.txt" \
  --place_image_list_path "$output/place_images.txt" --output_path "$output/augmented"
step sequential_register "$bin/sequential_register" --database_path "$stock_db" \
  --input_path "$output/augmented" --image_list_path "$output/frames.txt" \
  --retrieval_list_path "$output/retrieval.txt" --output_path "$output/stock_chain"

# 5. Evaluation and report.
live_estimate=()
if [[ "$live_fps" != 0 ]]; then
  live_estimate=(--estimate_path "$output/video_register_live_trajectory.txt"
                 --label "video_register live (poses as given)")
fi
"$bin/evaluate_trajectory" --ground_truth_path "$data/ground_truth" \
  --estimate_path "$output/video_register_trajectory.txt" --estimate_path "$output/stock_chain" \
  --label video_register --label stock_chain "${live_estimate[@]}" \
  --image_list_path "$output/frames.txt" --output_path "$output/evaluation" >> "$log" 2>&1
num_frames=$(wc -l < "$output/frames.txt")
stock_s=0
for name in feature_extractor sequential_matcher vocab_tree_retriever matches_importer \
            anchor_register sequential_register; do
  stock_s=$(echo "$stock_s + $(seconds "$name")" | bc)
done
ours_s="$(seconds video_register)"
{
  echo "# video_register against the stock chain: $data"
  echo
  echo "$num_frames query frames, $(wc -l < "$output/anchors.txt") anchors, $num_threads threads."
  echo
  cat "$output/evaluation/report.md" | sed -n '/^| Method/,/^$/p'
  echo
  echo "| step | wall s |"
  echo "| --- | ---: |"
  while read -r name wall; do printf '| %s | %.1f |\n' "$name" "$wall"; done < "$timings"
  printf '| stock chain, total | %.1f |\n' "$stock_s"
  echo
  printf 'video_register: %.1f s, %.1f frames/s end to end (decode, features, matching, registration);\n' \
    "$ours_s" "$(echo "$num_frames / $ours_s" | bc -l)"
  printf 'stock chain: %.1f s, %.1f frames/s; video_register is %.1fx faster.\n' \
    "$stock_s" "$(echo "$num_frames / $stock_s" | bc -l)" "$(echo "$stock_s / $ours_s" | bc -l)"
  if [[ "$live_fps" != 0 ]]; then
    echo
    echo "Live at $live_fps frames/s:$(grep -o ' latency p50.*(every [0-9.]* ms)' "$log" | tail -1)."
  fi
} > "$output/benchmark_video_register.md"
cat "$output/benchmark_video_register.md"
