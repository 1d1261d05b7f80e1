#!/usr/bin/env bash
# The whole chain of docs/usage.md in one command, for a user's own images
# (as colmap automatic_reconstructor is for a reconstruction): the reference
# images become a colmap model, and every query image (a video's frames, in
# name order) is localized against it by anchor_register and
# sequential_register. With --reference_dir, a reference built before is
# used instead (steps 1, 2 and 4 are skipped for it; see docs/batch.md).
#
#   0. --video_path: the video's frames decoded by ffmpeg (every
#      --frame_step-th) into query/frame_%06d.png, their times (s) in
#      frame_times.txt.
#   1. feature_extractor: SIFT for the reference, then the query (one camera
#      per folder; --camera_model, --camera_params as colmap takes them;
#      --SiftExtraction.* options passed on; --SiftMatching.* to the
#      matchers).
#   2. vocab_tree_builder on the reference's features alone, its number of
#      words sized to them (at most 4096, at least 8 descriptors a word).
#   3. sequential_matcher (overlap --overlap in name order; with
#      --reference_dir, matches_importer on the query's own such pairs), then
#      each query image matched with its best reference images by
#      vocab_tree_retriever and matches_importer (--num_retrieved, at most
#      half of the reference).
#   4. mapper on the reference images. If it builds no model, once more with
#      relaxed initialisation (--Mapper.init_min_num_inliers 30,
#      --Mapper.init_max_error 8, --Mapper.abs_pose_min_num_inliers 15); of
#      several models, those that share images with the largest are joined
#      to it (model_merger, then bundle_adjuster), and a warning names how
#      many reference images the result lacks.
#   5. Anchors: --anchor_list_path, or the first query image (--anchors
#      first, the default), registered against its verified partners; or
#      (--anchors detected) the query images anchor_detect predict scores
#      highest, with a model from --anchor_model_path (REF_DIR/anchor_model.pt
#      by default with --reference_dir) or one anchor_detect train fits on
#      --anchor_label_path (reference images 'NAME 0|1', NAME relative to R:
#      1 where the image sees the distinctive place, as in the paper about a
#      tenth of them labelled). The reference images labelled 1 (or those of
#      --place_image_list_path, REF_DIR/place_images.txt by default) are the
#      place images the anchors are matched with. --AnchorDetector.* options
#      go to train or predict, whichever has them.
#   6. anchor_register, sequential_register (with the retrieval lists).
# Result in OUTPUT_PATH: reference/ (the colmap model), database.db,
# augmented/ (anchor_register), anchor_detection/ and anchor_model.pt
# (--anchors detected), registered/ (sequential_register: model,
# trajectory.txt, registration_log.csv), logs/ (one log a step),
# timings.txt ("step wall_s" lines), feature_extractor_options.txt (the
# options the query was extracted with) and report.txt. Without
# --reference_dir, an output of --anchors detected is itself a REF_DIR. The
# chain runs in OUTPUT_PATH.tmp-PID, renamed into place when it is complete;
# a failed step says which, why (the end of its log) and the command to run
# it again, and leaves that folder with its logs.
#
# Usage: scripts/localize_images.sh
#          (--reference_image_path R | --reference_dir REF_DIR)
#          (--query_image_path Q | --video_path V [--frame_step 1])
#          --output_path OUT [--camera_model SIMPLE_RADIAL] [--camera_params P]
#          [--SiftExtraction.<option> V ...] [--SiftMatching.<option> V ...]
#          [--anchor_list_path A | --anchors first |
#           --anchors detected (--anchor_label_path L | --anchor_model_path M)
#           [--AnchorDetector.<option> V ...]] [--place_image_list_path P]
#          [--query_name query] [--overlap 10] [--num_retrieved 20]
#          [--num_threads 2] [--overwrite 1]
# Image names are relative to R and Q; they are registered as reference/NAME
# and QUERY_NAME/NAME (query/NAME by default). Anchor lists name query images
# so. With --reference_dir, the query is extracted with
# REF_DIR/feature_extractor_options.txt if there is one (a "--key value" a
# line, as this script writes it; the command line's options win).
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
fail() { echo "localize_images.sh: $*" >&2; exit 1; }

reference_image_path=""
reference_dir=""
query_image_path=""
video_path=""
frame_step=1
output_path=""
camera_model=""
camera_params=""
sift_options=()
matching_options=()
anchor_list_path=""
anchors="first"
anchor_label_path=""
anchor_model_path=""
place_image_list_path=""
detector_options=()
query_name="query"
overlap=10
num_retrieved=20
num_threads=2
overwrite=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --reference_image_path) reference_image_path="$2"; shift 2 ;;
    --reference_dir) reference_dir="$2"; shift 2 ;;
    --query_image_path) query_image_path="$2"; shift 2 ;;
    --video_path) video_path="$2"; shift 2 ;;
    --frame_step) frame_step="$2"; shift 2 ;;
    --output_path) output_path="$2"; shift 2 ;;
    --camera_model) camera_model="$2"; shift 2 ;;
    --camera_params) camera_params="$2"; shift 2 ;;
    --SiftExtraction.*) sift_options+=("$1" "$2"); shift 2 ;;
    --SiftMatching.*) matching_options+=("$1" "$2"); shift 2 ;;
    --anchor_list_path) anchor_list_path="$2"; shift 2 ;;
    --anchors) anchors="$2"; shift 2 ;;
    --anchor_label_path) anchor_label_path="$2"; shift 2 ;;
    --anchor_model_path) anchor_model_path="$2"; shift 2 ;;
    --place_image_list_path) place_image_list_path="$2"; shift 2 ;;
    --AnchorDetector.*) detector_options+=("$1" "$2"); shift 2 ;;
    --query_name) query_name="$2"; shift 2 ;;
    --overlap) overlap="$2"; shift 2 ;;
    --num_retrieved) num_retrieved="$2"; shift 2 ;;
    --num_threads) num_threads="$2"; shift 2 ;;
    --overwrite) overwrite="$2"; shift 2 ;;
    *) fail "unknown option $1 (see -h)" ;;
  esac
done
[[ -n "$reference_image_path$reference_dir" ]] ||
  fail "--reference_image_path (or --reference_dir) is required (see -h)"
[[ -z "$reference_image_path" || -z "$reference_dir" ]] ||
  fail "--reference_image_path and --reference_dir exclude each other"
[[ -n "$query_image_path$video_path" ]] ||
  fail "--query_image_path (or --video_path) is required (see -h)"
[[ -z "$query_image_path" || -z "$video_path" ]] ||
  fail "--query_image_path and --video_path exclude each other"
[[ -n "$output_path" ]] || fail "--output_path is required (see -h)"
[[ "$frame_step" =~ ^[1-9][0-9]*$ ]] || fail "--frame_step '$frame_step': a positive integer"
[[ "$num_retrieved" =~ ^[1-9][0-9]*$ ]] ||
  fail "--num_retrieved '$num_retrieved': a positive integer"
[[ -z "$video_path" || -f "$video_path" ]] || fail "--video_path $video_path is not a file"
[[ "$query_name" =~ ^[A-Za-z0-9._-]+$ ]] ||
  fail "--query_name '$query_name': letters, digits, '.', '_' or '-' only"
[[ -z "$place_image_list_path" || -f "$place_image_list_path" ]] ||
  fail "--place_image_list_path $place_image_list_path is not a file"
if [[ -n "$reference_dir" ]]; then
  [[ -d "$reference_dir" ]] || fail "--reference_dir $reference_dir is not a folder"
  reference_dir="$(cd "$reference_dir" && pwd)"
  for file in database.db vocab_tree.bin reference/cameras.bin reference/images.bin \
              reference/points3D.bin; do
    [[ -f "$reference_dir/$file" ]] ||
      fail "--reference_dir $reference_dir has no $file (see docs/batch.md for what it holds)"
  done
  [[ -z "$anchor_label_path" ]] ||
    fail "--anchor_label_path needs --reference_image_path (with --reference_dir the model is REF_DIR/anchor_model.pt or --anchor_model_path)"
  if [[ "$anchors" == "detected" && -z "$anchor_model_path" ]]; then
    [[ -f "$reference_dir/anchor_model.pt" ]] ||
      fail "--anchors detected: $reference_dir has no anchor_model.pt; pass --anchor_model_path"
    anchor_model_path="$reference_dir/anchor_model.pt"
  fi
  if [[ -z "$place_image_list_path" && -f "$reference_dir/place_images.txt" ]]; then
    place_image_list_path="$reference_dir/place_images.txt"
  fi
fi

# The query's feature_extractor options: REF_DIR's, then the command line's
# over them (one value a key, in first-seen order).
declare -A extractor_values=()
extractor_keys=()
set_extractor_option() {
  [[ -v "extractor_values[$1]" ]] || extractor_keys+=("$1")
  extractor_values["$1"]="$2"
}
options_file="${reference_dir:+$reference_dir/feature_extractor_options.txt}"
if [[ -n "$options_file" && -f "$options_file" ]]; then
  line_number=0
  while read -r key value rest || [[ -n "$key" ]]; do
    line_number=$(( line_number + 1 ))
    [[ -n "$key" && "$key" != \#* ]] || continue
    [[ -n "$value" && -z "$rest" ]] ||
      fail "$options_file:$line_number: expected '--key value', got '$key $value $rest'"
    # Another camera model on the command line: not this one's parameters.
    if [[ "$key" == --ImageReader.camera_params && -n "$camera_model" && -z "$camera_params" ]]; then
      continue
    fi
    set_extractor_option "$key" "$value"
  done < "$options_file"
fi
[[ -z "$camera_model" ]] || set_extractor_option --ImageReader.camera_model "$camera_model"
[[ -z "$camera_params" ]] || set_extractor_option --ImageReader.camera_params "$camera_params"
for (( i = 0; i < ${#sift_options[@]}; i += 2 )); do
  set_extractor_option "${sift_options[i]}" "${sift_options[i + 1]}"
done
[[ -v "extractor_values[--ImageReader.camera_model]" ]] ||
  set_extractor_option --ImageReader.camera_model SIMPLE_RADIAL
for key in "${extractor_keys[@]}"; do
  case "$key" in
    --SiftExtraction.use_gpu|--SiftExtraction.num_threads)
      fail "$key is set by this script (CPU, --num_threads)" ;;
    --ImageReader.camera_model|--ImageReader.camera_params|--SiftExtraction.*) ;;
    *) fail "$key: only --ImageReader.camera_model, --ImageReader.camera_params and --SiftExtraction.* options are taken${options_file:+ (in $options_file too)}" ;;
  esac
done
camera_model="${extractor_values[--ImageReader.camera_model]}"
lists_option() { awk -v key="$1" '$1 == key { found = 1 } END { exit !found }' <<< "$2"; }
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
if [[ -n "$reference_image_path" ]]; then
  reference_names="$(images_of "$reference_image_path")" || exit 1
fi
if [[ -n "$query_image_path" ]]; then
  query_names="$(images_of "$query_image_path")" || exit 1
fi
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
if [[ -n "$video_path" ]]; then
  command -v ffmpeg > /dev/null || fail "--video_path needs ffmpeg (Debian's ffmpeg package)"
fi

export QT_QPA_PLATFORM=offscreen
colmap_bin="${COLMAP:-colmap}"
source "$(dirname "${BASH_SOURCE[0]}")/colmap_functions.sh"
extractor_help="$("$colmap_bin" feature_extractor -h 2>&1)" ||
  fail "$colmap_bin feature_extractor -h failed: is colmap 3.8 installed?"
for key in "${extractor_keys[@]}"; do
  lists_option "$key" "$extractor_help" || fail "$key is not an option of colmap feature_extractor"
done
matcher_help="$("$colmap_bin" matches_importer -h 2>&1)" || true
for (( i = 0; i < ${#matching_options[@]}; i += 2 )); do
  case "${matching_options[i]}" in
    --SiftMatching.use_gpu|--SiftMatching.num_threads)
      fail "${matching_options[i]} is set by this script (CPU, --num_threads)" ;;
  esac
  lists_option "${matching_options[i]}" "$matcher_help" ||
    fail "${matching_options[i]} is not an option of colmap's matchers"
done
final="$(cd "$(dirname "$output_path")" && pwd)/$(basename "$output_path")"
out="$final.tmp-$$"
rm -rf "$out"
mkdir -p "$out/images" "$out/logs"
if [[ -n "$query_image_path" ]]; then
  ln -s "$(cd "$query_image_path" && pwd)" "$out/images/$query_name"
fi
timings="$out/timings.txt"
: > "$timings"
database="$out/database.db"
for key in "${extractor_keys[@]}"; do
  echo "$key ${extractor_values[$key]}"
done > "$out/feature_extractor_options.txt"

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

if [[ -n "$video_path" ]]; then
  # showinfo logs each frame the selection keeps: its output index n and its
  # time in the video (pts_time, s).
  mkdir -p "$out/images/$query_name"
  step decode_video ffmpeg -nostdin -hide_banner -i "$video_path" -an \
    -vf "select=not(mod(n\\,$frame_step)),showinfo" -fps_mode passthrough \
    -start_number 0 "$out/images/$query_name/frame_%06d.png"
  sed -n 's/.*Parsed_showinfo.* n: *\([0-9]*\) .* pts_time:\([-0-9.e]*\).*/\1 \2/p' \
    "$out/logs/decode_video.log" |
    awk -v folder="$query_name" '{ printf "%s/frame_%06d.png %s\n", folder, $1, $2 }' \
    > "$out/frame_times.txt"
  query_names="$(list_images "$out/images/$query_name")"
  [[ -n "$query_names" ]] || fail "ffmpeg decoded no frame from $video_path (see $out/logs/decode_video.log)"
fi
sed "s|^|$query_name/|" <<< "$query_names" > "$out/query_images.txt"
num_query=$(wc -l < "$out/query_images.txt")

camera_options=(--ImageReader.single_camera_per_folder 1)
for key in "${extractor_keys[@]}"; do camera_options+=("$key" "${extractor_values[$key]}"); done
extract() {
  "$colmap_bin" feature_extractor --database_path "$database" --image_path "$out/images" \
    --image_list_path "$1" "${camera_options[@]}" --SiftExtraction.use_gpu 0 \
    --SiftExtraction.num_threads "$num_threads"
}
matching=(--SiftMatching.use_gpu 0 --SiftMatching.num_threads "$num_threads"
          "${matching_options[@]}")

if [[ -n "$reference_dir" ]]; then
  step reference_database cp "$reference_dir/database.db" "$database"
  clash=$(sqlite3 "$database" "SELECT name FROM images" | LC_ALL=C sort |
          LC_ALL=C comm -12 - <(LC_ALL=C sort "$out/query_images.txt") | head -n 3 | paste -sd ' ' -)
  [[ -z "$clash" ]] ||
    fail "$reference_dir/database.db already holds images named as the query ($clash); pass another --query_name"
  cp -r "$reference_dir/reference" "$out/reference"
  # The reference images are those of the model (images.txt: an image's line
  # with its name 10th, then its points' line, which may be empty).
  mkdir -p "$out/reference_txt"
  step reference_model "$colmap_bin" model_converter --input_path "$out/reference" \
    --output_path "$out/reference_txt" --output_type TXT
  awk '!/^#/ && (n++ % 2 == 0) { print $10 }' "$out/reference_txt/images.txt" |
    LC_ALL=C sort > "$out/reference_images.txt"
  rm -rf "$out/reference_txt"
  num_reference=$(wc -l < "$out/reference_images.txt")
  (( num_reference > 0 )) || fail "$reference_dir/reference holds no image"
  cp "$reference_dir/vocab_tree.bin" "$out/vocab_tree.bin"
  step extract_query extract "$out/query_images.txt"
  # Each query image with the next --overlap ones, as sequential_matcher pairs them.
  awk -v overlap="$overlap" '{ names[NR] = $0 }
    END { for (i = 1; i <= NR; ++i) for (j = i + 1; j <= i + overlap && j <= NR; ++j)
            print names[i], names[j] }' "$out/query_images.txt" > "$out/temporal_pairs.txt"
  step temporal_matching "$colmap_bin" matches_importer --database_path "$database" \
    --match_list_path "$out/temporal_pairs.txt" --match_type pairs "${matching[@]}"
else
  ln -s "$(cd "$reference_image_path" && pwd)" "$out/images/reference"
  sed 's|^|reference/|' <<< "$reference_names" > "$out/reference_images.txt"
  num_reference=$(wc -l < "$out/reference_images.txt")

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
fi
(( num_retrieved <= num_reference / 2 )) || num_retrieved=$(( num_reference / 2 ))
(( num_retrieved >= 1 )) || num_retrieved=1
step vocab_tree_retriever retrieve_pairs "$database" "$out/vocab_tree.bin" \
  "$out/reference_images.txt" "$out/query_images.txt" "$num_retrieved" "$out/retrieval.txt" \
  "$out/query_pairs.txt"
step query_matching "$colmap_bin" matches_importer --database_path "$database" \
  --match_list_path "$out/query_pairs.txt" --match_type pairs "${matching[@]}"

if [[ -z "$reference_dir" ]]; then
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
  if (( num_models > 1 )); then
    # Models that share images (a pass broken in two) are joined, then
    # adjusted once more as a whole.
    step model_merger merge_models "$out/sparse" "$out/merged" "$out/logs/model_merger_runs.log" \
      "$out/merged.txt"
    read -r num_merged_images num_merged < "$out/merged.txt"
    if (( num_merged > 0 )); then
      mkdir -p "$out/sparse/merged_adjusted"
      step bundle_adjuster "$colmap_bin" bundle_adjuster --input_path "$out/merged" \
        --output_path "$out/sparse/merged_adjusted"
      echo "localize_images.sh: joined $num_merged more of the mapper's $num_models models" >&2
      num_in_model=$num_merged_images
      model="$out/sparse/merged_adjusted"
    fi
    rm -rf "$out/merged" "$out/merged.txt"
  fi
  if (( num_in_model < num_reference )); then
    echo "localize_images.sh: WARNING: the reference model holds $num_in_model of the $num_reference reference images ($num_models models; the largest kept, with those sharing images joined to it): the others are no reference" >&2
  fi
  mv "$model" "$out/reference"
  rm -rf "$out/sparse"
fi

if [[ -n "$anchor_list_path" ]]; then
  cp "$anchor_list_path" "$out/anchors.txt"
elif [[ "$anchors" == "detected" ]]; then
  model="$anchor_model_path"
  if [[ -n "$anchor_label_path" ]]; then
    # Labels name reference images relative to R; the database has reference/NAME.
    awk 'NF && $1 !~ /^#/ { print "reference/" $1, $2 }' "$anchor_label_path" > "$out/anchor_labels.txt"
    awk '$2 == 1 { print $1 }' "$out/anchor_labels.txt" > "$out/place_images.txt"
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
[[ -z "$place_image_list_path" ]] || cp "$place_image_list_path" "$out/place_images.txt"
place_options=()
if [[ -f "$out/place_images.txt" ]]; then
  place_options=(--place_image_list_path "$out/place_images.txt")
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
  if [[ -n "$reference_dir" ]]; then
    echo "reference: $num_reference images in $reference_dir/reference"
  else
    echo "reference: $num_in_model of $num_reference images in the model ($num_models models built)"
  fi
  echo "anchors: $(wc -l < "$out/anchors.txt") listed, $(wc -l < "$out/augmented/anchors.txt") registered"
  echo "query: $num_registered of $num_query images registered"
  if [[ -z "$reference_dir" ]]; then
    echo "vocabulary: $num_words words on $num_descriptors reference descriptors; $num_retrieved retrieved a query image"
  fi
  awk '{ s += $2; printf "step %s: %s s\n", $1, $2 } END { printf "total: %.1f s\n", s }' "$timings"
} > "$out/report.txt"
rm -rf "$final"
mv "$out" "$final"
cat "$final/report.txt" >&2
echo "localize_images.sh: wrote $final" >&2
