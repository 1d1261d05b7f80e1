#!/usr/bin/env bash
# The whole chain of docs/usage.md in one command, for a user's own images
# (as colmap automatic_reconstructor is for a reconstruction): the reference
# images become a colmap model, and every query image (a video's frames, in
# name order) is localized against it by anchor_register and
# sequential_register.
#
#   1. feature_extractor: SIFT for the reference, then the query (one camera
#      per folder; --camera_model, --camera_params as colmap takes them).
#   2. vocab_tree_builder on the reference's features alone, its number of
#      words sized to them (at most 4096, at least 8 descriptors a word).
#   3. sequential_matcher (overlap --overlap in name order), then each query
#      image matched with its best reference images by vocab_tree_retriever
#      and matches_importer (at most 20, at most half of the reference).
#   4. mapper on the reference images. If it builds no model, once more with
#      relaxed initialisation (--Mapper.init_min_num_inliers 30,
#      --Mapper.init_max_error 8, --Mapper.abs_pose_min_num_inliers 15); of
#      several models the largest is kept, with a warning naming how many
#      reference images it drops.
#   5. Anchors: --anchor_list_path, or the first query image (--anchors
#      first, the default), registered against its verified partners; or
#      (--anchors detected) the query images anchor_detect predict scores
#      highest, with a model from --anchor_model_path or one anchor_detect
#      train fits on --anchor_label_path (reference images 'NAME 0|1', NAME
#      relative to R: 1 where the image sees the distinctive place, as in
#      the paper about a tenth of them labelled). The reference images
#      labelled 1 are the place images the anchors are matched with.
#      --AnchorDetector.* options go to train or predict, whichever has them.
#   6. anchor_register, sequential_register (with the retrieval lists).
# Result in OUTPUT_PATH: reference/ (the colmap model), database.db,
# augmented/ (anchor_register), anchor_detection/ and anchor_model.pt
# (--anchors detected), registered/ (sequential_register: model,
# trajectory.txt, registration_log.csv), logs/ (one log a step),
# timings.txt ("step wall_s" lines) and report.txt. The chain runs in
# OUTPUT_PATH.tmp-PID, renamed into place when it is complete; a failed step
# says which, why (the end of its log) and the command to run it again, and
# leaves that folder with its logs.
#
# Usage: scripts/localize_images.sh --reference_image_path R --query_image_path Q
#          --output_path OUT [--camera_model SIMPLE_RADIAL] [--camera_params P]
#          [--anchor_list_path A | --anchors first |
#           --anchors detected (--anchor_label_path L | --anchor_model_path M)
#           [--AnchorDetector.<option> V ...]] [--overlap 10]
#          [--num_threads 2] [--overwrite 1]
# Image names are relative to R and Q; they are registered as reference/NAME
# and query/NAME. Anchor lists name query images as query/NAME.
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
fail() { echo "localize_images.sh: $*" >&2; exit 1; }

reference_image_path=""
query_image_path=""
output_path=""
camera_model="SIMPLE_RADIAL"
camera_params=""
anchor_list_path=""
anchors="first"
anchor_label_path=""
anchor_model_path=""
detector_options=()
overlap=10
num_threads=2
overwrite=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --reference_image_path) reference_image_path="$2"; shift 2 ;;
    --query_image_path) query_image_path="$2"; shift 2 ;;
    --output_path) output_path="$2"; shift 2 ;;
    --camera_model) camera_model="$2"; shift 2 ;;
    --camera_params) camera_params="$2"; shift 2 ;;
    --anchor_list_path) anchor_list_path="$2"; shift 2 ;;
    --anchors) anchors="$2"; shift 2 ;;
    --anchor_label_path) anchor_label_path="$2"; shift 2 ;;
    --anchor_model_path) anchor_model_path="$2"; shift 2 ;;
    --AnchorDetector.*) detector_options+=("$1" "$2"); shift 2 ;;
    --overlap) overlap="$2"; shift 2 ;;
    --num_threads) num_threads="$2"; shift 2 ;;
    --overwrite) overwrite="$2"; shift 2 ;;
    *) fail "unknown option $1 (see -h)" ;;
  esac
done
[[ -n "$reference_image_path" ]] || fail "--reference_image_path is required (see -h)"
[[ -n "$query_image_path" ]] || fail "--query_image_path is required (see -h)"
[[ -n "$output_path" ]] || fail "--output_path is required (see -h)"
case "$anchors" in
  first)
    [[ -z "$anchor_label_path$anchor_model_path" ]] ||
      fail "--anchor_label_path and --anchor_model_path need --anchors detected"
    [[ ${#detector_options[@]} -eq 0 ]] || fail "--AnchorDetector.* options need --anchors detected" ;;
  detected)
    [[ -z "$anchor_list_path" ]] || fail "--anchors detected and --anchor_list_path exclude each other"
    [[ -n "$anchor_label_path$anchor_model_path" ]] ||
      fail "--anchors detected needs --anchor_label_path (to train) or --anchor_model_path"
    [[ -z "$anchor_label_path" || -f "$anchor_label_path" ]] ||
      fail "--anchor_label_path $anchor_label_path is not a file"
    [[ -z "$anchor_model_path" || -f "$anchor_model_path" ]] ||
      fail "--anchor_model_path $anchor_model_path is not a file" ;;
  *) fail "--anchors '$anchors': 'first' or 'detected' (or --anchor_list_path)" ;;
esac
# colmap 3.8's camera models (colmap/src/base/camera_models.h).
case "$camera_model" in
  SIMPLE_PINHOLE|PINHOLE|SIMPLE_RADIAL|RADIAL|OPENCV|OPENCV_FISHEYE|FULL_OPENCV|FOV|\
  SIMPLE_RADIAL_FISHEYE|RADIAL_FISHEYE|THIN_PRISM_FISHEYE) ;;
  *) fail "--camera_model '$camera_model' is not a colmap 3.8 camera model (SIMPLE_PINHOLE," \
          "PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, OPENCV_FISHEYE, FULL_OPENCV, FOV," \
          "SIMPLE_RADIAL_FISHEYE, RADIAL_FISHEYE, THIN_PRISM_FISHEYE)" ;;
esac
# Our commands: $ANCHORLOC_BIN, else the source tree's build, else PATH (installed).
bin_dir="${ANCHORLOC_BIN:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/build/commands}"
if [[ -z "${ANCHORLOC_BIN:-}" && ! -x "$bin_dir/anchor_register" ]] &&
   command -v anchor_register > /dev/null; then
  bin_dir="$(dirname "$(command -v anchor_register)")"
fi
commands=(anchor_register sequential_register)
[[ "$anchors" != "detected" ]] || commands+=(anchor_detect)
for command in "${commands[@]}"; do
  [[ -x "$bin_dir/$command" ]] || fail "$bin_dir/$command not found (build first, or set ANCHORLOC_BIN)"
done

# --anchors detected: each --AnchorDetector option goes to the subcommand(s)
# whose -h lists it (an option line starts with it).
train_options=()
predict_options=()
if [[ "$anchors" == "detected" ]]; then
  if [[ " ${detector_options[*]} " != *" --AnchorDetector.num_threads "* ]]; then
    train_options+=(--AnchorDetector.num_threads "$num_threads")
    predict_options+=(--AnchorDetector.num_threads "$num_threads")
  fi
  train_help="$("$bin_dir/anchor_detect" train -h 2>&1)"
  predict_help="$("$bin_dir/anchor_detect" predict -h 2>&1)"
  lists_option() { awk -v key="$1" '$1 == key { found = 1 } END { exit !found }' <<< "$2"; }
  for (( i = 0; i < ${#detector_options[@]}; i += 2 )); do
    key="${detector_options[i]}"
    known=0
    if lists_option "$key" "$train_help"; then
      train_options+=("$key" "${detector_options[i + 1]}"); known=1
    fi
    if lists_option "$key" "$predict_help"; then
      predict_options+=("$key" "${detector_options[i + 1]}"); known=1
    fi
    (( known )) || fail "$key is an option of neither 'anchor_detect train' nor 'anchor_detect predict'"
  done
fi

# Image names below a folder, relative to it, sorted (jpg, png, tif, any case).
list_images() {
  (cd "$1" && find -L . -type f \( -iname '*.jpg' -o -iname '*.jpeg' -o -iname '*.png' \
     -o -iname '*.tif' -o -iname '*.tiff' \) | sed 's|^\./||' | LC_ALL=C sort)
}
# Each folder is listed once; the image lists below are these.
images_of() {
  [[ -d "$1" ]] || fail "$1 is not a folder"
  local names
  names="$(list_images "$1")"
  [[ -n "$names" ]] || fail "$1 holds no image (.jpg, .png, .tif)"
  echo "$names"
}
reference_names="$(images_of "$reference_image_path")" || exit 1
query_names="$(images_of "$query_image_path")" || exit 1
[[ -d "$(dirname "$output_path")" ]] || fail "the folder of --output_path $output_path does not exist"
if [[ -n "$anchor_label_path" ]]; then
  # As anchor_detect reads them: blank lines and '#' comments aside.
  unknown=$(awk 'NF && $1 !~ /^#/ { print $1 }' "$anchor_label_path" | LC_ALL=C sort -u |
            LC_ALL=C comm -23 - <(echo "$reference_names") | head -n 3 | paste -sd ' ' -)
  [[ -z "$unknown" ]] || fail "--anchor_label_path $anchor_label_path names images that are not in $reference_image_path: $unknown"
  awk 'NF && $1 !~ /^#/ && $2 == 1 { n++ } END { exit !n }' "$anchor_label_path" ||
    fail "--anchor_label_path $anchor_label_path labels no image 1 (seeing the place)"
fi
if [[ -e "$output_path" && "$overwrite" != "1" ]]; then
  fail "output path $output_path exists; remove it or pass --overwrite 1"
fi

export QT_QPA_PLATFORM=offscreen
colmap_bin="${COLMAP:-colmap}"
source "$(dirname "${BASH_SOURCE[0]}")/colmap_functions.sh"
final="$(cd "$(dirname "$output_path")" && pwd)/$(basename "$output_path")"
out="$final.tmp-$$"
rm -rf "$out"
mkdir -p "$out/images" "$out/logs"
ln -s "$(cd "$reference_image_path" && pwd)" "$out/images/reference"
ln -s "$(cd "$query_image_path" && pwd)" "$out/images/query"
sed 's|^|reference/|' <<< "$reference_names" > "$out/reference_images.txt"
sed 's|^|query/|' <<< "$query_names" > "$out/query_images.txt"
num_reference=$(wc -l < "$out/reference_images.txt")
num_query=$(wc -l < "$out/query_images.txt")
timings="$out/timings.txt"
: > "$timings"
database="$out/database.db"

# Runs one named step into logs/NAME.log and times it; on failure says which
# step, shows the end of its log and the command to run it again.
step() {
  local name="$1"
  shift
  local start
  start=$(date +%s.%N)
  if ! "$@" > "$out/logs/$name.log" 2>&1; then
    {
      echo "localize_images.sh: step '$name' failed; the end of $out/logs/$name.log:"
      tail -n 15 "$out/logs/$name.log"
      echo "localize_images.sh: to run it again: $(printf '%q ' "$@")"
    } >&2
    exit 1
  fi
  awk -v name="$name" -v start="$start" -v end="$(date +%s.%N)" \
    'BEGIN { printf "%s %.1f\n", name, end - start }' >> "$timings"
  echo "localize_images.sh: $name done" >&2
}

camera_options=(--ImageReader.single_camera_per_folder 1 --ImageReader.camera_model "$camera_model")
if [[ -n "$camera_params" ]]; then camera_options+=(--ImageReader.camera_params "$camera_params"); fi
extract() {
  "$colmap_bin" feature_extractor --database_path "$database" --image_path "$out/images" \
    --image_list_path "$1" "${camera_options[@]}" --SiftExtraction.use_gpu 0 \
    --SiftExtraction.num_threads "$num_threads"
}
matching=(--SiftMatching.use_gpu 0 --SiftMatching.num_threads "$num_threads")

step extract_reference extract "$out/reference_images.txt"
cp "$database" "$out/reference_only.db"
step extract_query extract "$out/query_images.txt"

# At least 8 descriptors a word (colmap aborts below 1), a power of 4 up to 4096.
num_descriptors=$(sqlite3 "$out/reference_only.db" "SELECT COALESCE(SUM(rows), 0) FROM descriptors")
num_words=4096
while (( num_words > 16 && num_words * 8 > num_descriptors )); do num_words=$(( num_words / 4 )); done
(( num_descriptors >= num_words )) || fail "the reference images have $num_descriptors SIFT features in all; too few to localize against"
step vocab_tree_builder "$colmap_bin" vocab_tree_builder --database_path "$out/reference_only.db" \
  --vocab_tree_path "$out/vocab_tree.bin" --num_visual_words "$num_words" \
  --max_num_images "$(( num_reference < 300 ? num_reference : 300 ))"
rm -f "$out/reference_only.db"

step sequential_matcher "$colmap_bin" sequential_matcher --database_path "$database" \
  "${matching[@]}" --SequentialMatching.overlap "$overlap" \
  --SequentialMatching.quadratic_overlap 0 --SequentialMatching.loop_detection 0
num_retrieved=$(( num_reference / 2 < 20 ? num_reference / 2 : 20 ))
(( num_retrieved >= 1 )) || num_retrieved=1
step vocab_tree_retriever retrieve_pairs "$database" "$out/vocab_tree.bin" \
  "$out/reference_images.txt" "$out/query_images.txt" "$num_retrieved" "$out/retrieval.txt" \
  "$out/query_pairs.txt"
step query_matching "$colmap_bin" matches_importer --database_path "$database" \
  --match_list_path "$out/query_pairs.txt" --match_type pairs "${matching[@]}"

mapper() {
  rm -rf "$out/sparse"
  mkdir -p "$out/sparse"
  "$colmap_bin" mapper --database_path "$database" --image_path "$out/images" \
    --image_list_path "$out/reference_images.txt" --output_path "$out/sparse" \
    --Mapper.num_threads "$num_threads" "$@"
}
step mapper mapper
read -r num_in_model model <<< "$(largest_model "$out/sparse")"
if [[ -z "$model" ]]; then
  echo "localize_images.sh: the mapper built no model; again with relaxed initialisation" >&2
  step mapper_relaxed mapper --Mapper.init_min_num_inliers 30 --Mapper.init_max_error 8 \
    --Mapper.abs_pose_min_num_inliers 15
  read -r num_in_model model <<< "$(largest_model "$out/sparse")"
fi
[[ -n "$model" ]] || fail "colmap mapper built no model of the $num_reference reference images (see $out/logs/mapper*.log): do they overlap?"
num_models=$(find "$out/sparse" -mindepth 1 -maxdepth 1 -type d | wc -l)
if (( num_in_model < num_reference )); then
  echo "localize_images.sh: WARNING: the reference model holds $num_in_model of the $num_reference reference images ($num_models models; the largest kept): the others are no reference" >&2
fi
mv "$model" "$out/reference"
rm -rf "$out/sparse"

place_options=()
if [[ -n "$anchor_list_path" ]]; then
  cp "$anchor_list_path" "$out/anchors.txt"
elif [[ "$anchors" == "detected" ]]; then
  model="$anchor_model_path"
  if [[ -n "$anchor_label_path" ]]; then
    # Labels name reference images relative to R; the database has reference/NAME.
    awk 'NF && $1 !~ /^#/ { print "reference/" $1, $2 }' "$anchor_label_path" > "$out/anchor_labels.txt"
    awk '$2 == 1 { print $1 }' "$out/anchor_labels.txt" > "$out/place_images.txt"
    place_options=(--place_image_list_path "$out/place_images.txt")
    model="$out/anchor_model.pt"
    step anchor_train "$bin_dir/anchor_detect" train --image_path "$out/images" \
      --annotation_path "$out/anchor_labels.txt" --output_path "$model" "${train_options[@]}"
  fi
  step anchor_detect "$bin_dir/anchor_detect" predict --image_path "$out/images" \
    --model_path "$model" --image_list_path "$out/query_images.txt" \
    --output_path "$out/anchor_detection" "${predict_options[@]}"
  cp "$out/anchor_detection/anchors.txt" "$out/anchors.txt"
else
  head -n 1 "$out/query_images.txt" > "$out/anchors.txt"
fi
step anchor_register "$bin_dir/anchor_register" --database_path "$database" \
  --reference_path "$out/reference" --anchor_list_path "$out/anchors.txt" \
  --output_path "$out/augmented" --AnchorRegistration.num_threads "$num_threads" \
  "${place_options[@]}"
step sequential_register "$bin_dir/sequential_register" --database_path "$database" \
  --input_path "$out/augmented" --image_list_path "$out/query_images.txt" \
  --retrieval_list_path "$out/retrieval.txt" --output_path "$out/registered" \
  --SequentialRegistration.num_threads "$num_threads"

num_registered=$(awk -F, 'NR > 1 && $2 == 1' "$out/registered/registration_log.csv" | wc -l)
{
  echo "reference: $num_in_model of $num_reference images in the model ($num_models models built)"
  echo "anchors: $(wc -l < "$out/anchors.txt") listed, $(wc -l < "$out/augmented/anchors.txt") registered"
  echo "query: $num_registered of $num_query images registered"
  echo "vocabulary: $num_words words on $num_descriptors reference descriptors; $num_retrieved retrieved a query image"
  awk '{ s += $2; printf "step %s: %s s\n", $1, $2 } END { printf "total: %.1f s\n", s }' "$timings"
} > "$out/report.txt"
rm -rf "$final"
mv "$out" "$final"
cat "$final/report.txt" >&2
echo "localize_images.sh: wrote $final" >&2
