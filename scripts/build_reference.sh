#!/usr/bin/env bash
# Builds the reference model of a synthesize_inspection dataset with stock
# colmap 3.8 (CPU only) and aligns it to the ground-truth millimetre frame.
#
#   1. feature_extractor: SIFT for db1, db2, then query (one SIMPLE_RADIAL
#      camera per pass folder, starting from the calibrated intrinsics of
#      ground_truth/cameras.txt) into DATA_DIR/database.db.
#   2. vocab_tree_builder: a vocabulary tree on the reference images only
#      (built on a copy of the database taken before the query is extracted).
#   3. sequential_matcher: overlap 25 in name order, which runs over each pass
#      (plus the seams db1 end -> db2 start -> query start). No quadratic
#      overlap and no loop detection: both would pair frames of different
#      swirler sectors, which the repeated parts make look alike.
#   4. Query against reference: vocab_tree_retriever ranks the reference
#      images for each query frame (the reference alone is indexed; colmap's
#      vocab_tree_matcher would index the query frames too and spend retrieval
#      slots on them), then matches_importer matches and verifies each query
#      frame against its 20 best reference images.
#   5. mapper on the reference images only (--image_list_path), intrinsics
#      kept at the calibration.
#   6. model_merger: the other models the mapper built are joined to the
#      largest where they share images (then bundle_adjuster, intrinsics
#      fixed), unless --merge_models 0.
#   7. model_aligner: a similarity from that model to the true camera
#      centres of the reference images (never the query's), robust (RANSAC).
# Result: DATA_DIR/reference/ (COLMAP binary model, mm), DATA_DIR/database.db,
# DATA_DIR/build_reference_timings.txt ("step wall_s cpu_s" lines),
# DATA_DIR/feature_extractor_options.txt (the camera and SIFT options of
# step 1, a "--key value" a line: what new videos are extracted with, see
# scripts/make_reference_dir.sh).
#
# Usage: scripts/build_reference.sh DATA_DIR [--num_threads N]
#          [--max_num_features N] [--num_visual_words N] [--overlap N]
#          [--num_images N] [--max_num_trials N] [--max_alignment_error_mm E]
#          [--merge_models 0] [--keep_work 1]
# Defaults depend on DATA_DIR/scene.txt's preset (test: 1024 features from
# the upsampled image, 256 words, overlap 10, 10 images per query; otherwise
# 320 features from the full-size image, 4096 words, overlap 25, 20 images
# per query); 2 threads. The vocabulary is
# trained on the descriptors of at most 300 reference images.
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
if [[ $# -lt 1 || "$1" == "-h" || "$1" == "--help" ]]; then usage; exit 0; fi
data_dir="$(cd "$1" && pwd)"
shift
preset="$(sed -n 's/^preset = //p' "$data_dir/scene.txt" 2>/dev/null || true)"
num_threads=2
overlap=25
num_images=20
vocab_max_num_images=300
max_num_trials=200
merge=1
keep_work=0
if [[ "$preset" == "test" ]]; then
  # Sized for CI (under 3 minutes with rendering on 2 cores): fewer pairs.
  max_num_features=1024
  num_visual_words=256
  overlap=10
  num_images=10
  max_alignment_error_mm=5
  first_octave=-1
else
  # Sized for 30 minutes on 2 cores: colmap's CPU matcher costs ~40 ms a pair
  # at ~350 features (FLANN trees built for every pair), and overlap 25 over
  # 3 x 600 frames is 45000 pairs. SIFT from the full-size image (first
  # octave 0, not upsampled) keeps 350 of the strongest features in a third
  # of the extraction time.
  max_num_features=320
  num_visual_words=4096
  first_octave=0
  max_alignment_error_mm=3
fi
while [[ $# -gt 0 ]]; do
  case "$1" in
    --num_threads) num_threads="$2"; shift 2 ;;
    --max_num_features) max_num_features="$2"; shift 2 ;;
    --num_visual_words) num_visual_words="$2"; shift 2 ;;
    --overlap) overlap="$2"; shift 2 ;;
    --num_images) num_images="$2"; shift 2 ;;
    --max_num_trials) max_num_trials="$2"; shift 2 ;;
    --max_alignment_error_mm) max_alignment_error_mm="$2"; shift 2 ;;
    --merge_models) merge="$2"; shift 2 ;;
    --keep_work) keep_work="$2"; shift 2 ;;
    *) echo "build_reference.sh: unknown option $1 (see -h)" >&2; exit 2 ;;
  esac
done
for required in images/db1 images/db2 images/query ground_truth/images.txt; do
  if [[ ! -e "$data_dir/$required" ]]; then
    echo "build_reference.sh: $data_dir/$required is missing (not a synthesize_inspection dataset?)" >&2
    exit 1
  fi
done

export QT_QPA_PLATFORM=offscreen
colmap_bin="${COLMAP:-colmap}"
source "$(dirname "${BASH_SOURCE[0]}")/colmap_functions.sh"
work="$data_dir/build_reference_work"
rm -rf "$work" "$data_dir/reference" "$data_dir/database.db"
mkdir -p "$work"
timings="$data_dir/build_reference_timings.txt"
: > "$timings"
log="$work/colmap.log"

# Runs one named step, appending "name wall_s cpu_s" (cpu = user + system
# of the step's processes) to the timings file; on failure prints the tail
# of colmap's log.
step() {
  local name="$1"
  shift
  local times
  if ! times=$( { TIMEFORMAT='%R %U %S'; time "$@" >> "$log" 2>&1; } 2>&1 ); then
    echo "build_reference.sh: step '$name' failed; end of $log:" >&2
    tail -n 30 "$log" >&2
    exit 1
  fi
  read -r wall user system <<< "$times"
  printf '%s %.1f %.1f\n' "$name" "$wall" "$(echo "$user + $system" | bc)" >> "$timings"
  echo "build_reference.sh: $name done ($wall s)" >&2
}

(cd "$data_dir/images" && ls db1/*.png db2/*.png) > "$work/reference_images.txt"
(cd "$data_dir/images" && ls query/*.png) > "$work/query_images.txt"
database="$data_dir/database.db"
sift_extraction=(--SiftExtraction.use_gpu 0 --SiftExtraction.num_threads "$num_threads"
                 --SiftExtraction.max_num_features "$max_num_features"
                 --SiftExtraction.first_octave "$first_octave")
# Verification RANSAC stops after max_num_trials: frames 25 apart or of the
# wrong sector share few true matches, and colmap's default (10000 trials
# for each of E, F, H) made verification 90% of the matching time.
sift_matching=(--SiftMatching.use_gpu 0 --SiftMatching.num_threads "$num_threads"
               --SiftMatching.max_num_trials "$max_num_trials")

# The borescope is calibrated: every pass's camera starts from the true
# intrinsics (cameras.txt: ID SIMPLE_RADIAL W H f cx cy k), which the mapper
# then keeps fixed.
camera_params="$(awk '!/^#/ && NF >= 8 { print $5 "," $6 "," $7 "," $8; exit }' \
  "$data_dir/ground_truth/cameras.txt")"
printf -- '%s %s\n' --ImageReader.camera_model SIMPLE_RADIAL \
  --ImageReader.camera_params "$camera_params" "${sift_extraction[@]:4}" \
  > "$data_dir/feature_extractor_options.txt"
extract() {
  "$colmap_bin" feature_extractor --database_path "$database" --image_path "$data_dir/images" \
    --image_list_path "$1" --ImageReader.single_camera_per_folder 1 \
    --ImageReader.camera_model SIMPLE_RADIAL --ImageReader.camera_params "$camera_params" \
    "${sift_extraction[@]}"
}
step extract_reference extract "$work/reference_images.txt"
cp "$database" "$work/reference_only.db"
step extract_query extract "$work/query_images.txt"

num_reference=$(wc -l < "$work/reference_images.txt")
if (( vocab_max_num_images > num_reference )); then vocab_max_num_images=$num_reference; fi
step vocab_tree_builder "$colmap_bin" vocab_tree_builder --database_path "$work/reference_only.db" \
  --vocab_tree_path "$work/vocab_tree.bin" --num_visual_words "$num_visual_words" \
  --max_num_images "$vocab_max_num_images"
rm -f "$work/reference_only.db"

step sequential_matcher "$colmap_bin" sequential_matcher --database_path "$database" \
  "${sift_matching[@]}" --SequentialMatching.overlap "$overlap" \
  --SequentialMatching.quadratic_overlap 0 --SequentialMatching.loop_detection 0

step vocab_tree_retriever retrieve_pairs "$database" "$work/vocab_tree.bin" \
  "$work/reference_images.txt" "$work/query_images.txt" "$num_images" "$work/retrieval.txt" \
  "$work/query_pairs.txt"
step query_matching "$colmap_bin" matches_importer --database_path "$database" \
  --match_list_path "$work/query_pairs.txt" --match_type pairs "${sift_matching[@]}"

mkdir -p "$work/sparse"
step mapper "$colmap_bin" mapper --database_path "$database" --image_path "$data_dir/images" \
  --image_list_path "$work/reference_images.txt" --output_path "$work/sparse" \
  --Mapper.num_threads "$num_threads" --Mapper.ba_refine_focal_length 0 \
  --Mapper.ba_refine_extra_params 0 --Mapper.ba_global_images_ratio 1.2 \
  --Mapper.ba_global_points_ratio 1.2

read -r best_count best_model <<< "$(largest_model "$work/sparse")"
if [[ -z "$best_model" ]]; then
  echo "build_reference.sh: the mapper produced no model; see $log" >&2
  exit 1
fi
echo "build_reference.sh: largest model $best_model: $best_count images" >&2
num_models=$(find "$work/sparse" -mindepth 2 -maxdepth 2 -name images.bin | wc -l)
if [[ "$merge" == "1" ]] && (( num_models > 1 )); then
  # A pass the mapper could not continue through (a texture-poor stretch)
  # becomes a second model that shares the images before the break with the
  # first; joined, and adjusted once more as a whole, they give every pass.
  step model_merger merge_models "$work/sparse" "$work/merged" "$log" "$work/merged.txt"
  read -r merged_count num_merged < "$work/merged.txt"
  if (( num_merged > 0 )); then
    mkdir -p "$work/merged_adjusted"
    step bundle_adjuster "$colmap_bin" bundle_adjuster --input_path "$work/merged" \
      --output_path "$work/merged_adjusted" --BundleAdjustment.refine_focal_length 0 \
      --BundleAdjustment.refine_principal_point 0 --BundleAdjustment.refine_extra_params 0
    echo "build_reference.sh: joined $num_merged more of the mapper's $num_models models: $merged_count images" >&2
    best_count=$merged_count
    best_model="$work/merged_adjusted"
  fi
fi

# True camera centres C = -R^T t of the reference images (COLMAP images.txt:
# IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, then a points line).
awk 'BEGIN { data = 0 }
  /^#/ { next }
  {
    if (data % 2 == 0) {
      w = $2; x = $3; y = $4; z = $5; tx = $6; ty = $7; tz = $8; name = $10
      if (name ~ /^db[12]\//) {
        # Columns of R (R^T t = (r1 . t, r2 . t, r3 . t) with r_i the columns).
        cx = -((1 - 2*(y*y + z*z)) * tx + (2*(x*y + w*z)) * ty + (2*(x*z - w*y)) * tz)
        cy = -((2*(x*y - w*z)) * tx + (1 - 2*(x*x + z*z)) * ty + (2*(y*z + w*x)) * tz)
        cz = -((2*(x*z + w*y)) * tx + (2*(y*z - w*x)) * ty + (1 - 2*(x*x + y*y)) * tz)
        printf "%s %.9f %.9f %.9f\n", name, cx, cy, cz
      }
    }
    data++
  }' "$data_dir/ground_truth/images.txt" > "$work/reference_positions.txt"

mkdir -p "$data_dir/reference"
step model_aligner "$colmap_bin" model_aligner --input_path "$best_model" \
  --output_path "$data_dir/reference" --ref_images_path "$work/reference_positions.txt" \
  --ref_is_gps 0 --alignment_type custom --robust_alignment 1 \
  --robust_alignment_max_error "$max_alignment_error_mm"

if [[ "$keep_work" == "0" ]]; then
  keep=("$work/colmap.log" "$work/reference_images.txt" "$work/query_images.txt"
        "$work/query_pairs.txt" "$work/reference_positions.txt" "$work/vocab_tree.bin")
  find "$work" -mindepth 1 -maxdepth 1 $(printf -- '! -path %s ' "${keep[@]}") -exec rm -rf {} +
fi
total=$(awk '{ s += $2; c += $3 } END { printf "%.1f %.1f", s, c }' "$timings")
echo "total $total" >> "$timings"
echo "build_reference.sh: reference model in $data_dir/reference ($best_count of $(wc -l < "$work/reference_images.txt") reference images; wall, cpu s: $total)" >&2
