#!/usr/bin/env bash
# Every method on real image sequences with independent ground truth, one
# table a sequence (the paper's columns) and the registration speed.
#
# DATA_DIR holds one folder a sequence (scripts/prepare_real_data.sh writes
# them from public datasets):
#   SEQ/images/        the images; name order is time order
#   SEQ/camera.txt     "MODEL WIDTH HEIGHT PARAMS..." (COLMAP camera syntax)
#   SEQ/ground_truth.txt  "name tx ty tz qx qy qz qw" a line: camera centre (mm)
#                      and world_from_cam quaternion (evaluate_trajectory's
#                      TUM format)
#   SEQ/benchmark.txt  optional "reference_step = K" (the split's default)
# For each sequence, in OUTPUT/SEQ/:
#   1. split: every K-th image (--reference_step, else SEQ/benchmark.txt,
#      else 3; from the first) is the reference, the rest the query, in time
#      order; with --reference_gap F1:F2 (fractions of the sequence's length)
#      the images from F1 to F2 are all query frames, a stretch the
#      reference does not cover (only points other reference images see);
#   2. colmap feature_extractor (one camera, the given intrinsics) and
#      matches_importer on the pairs: reference x reference, query x reference
#      (each query frame with every reference image: retrieval is not what is
#      measured here) and query x query within --overlap frames of the query;
#   3. the reference: colmap point_triangulator at the true reference poses
#      (a copy of the database), then scripts/refine_reference_intrinsics.sh:
#      colmap bundle_adjuster with those poses constant refines the focal
#      lengths, kept if they lower the reference's RMS reprojection error by
#      a tenth or more against its points alone adjusted
#      (--reference_intrinsics auto, the default; "refined" keeps them
#      always, "given" never: camera.txt's). Every method uses the
#      reference's camera. With --reference_model mapper instead colmap
#      mapper on the reference images alone (refining the focal lengths
#      unless "given"; its largest model), aligned to their true centres by
#      colmap model_aligner (a robust similarity; inliers within
#      --alignment_max_error_mm, by default 5% of the median distance between
#      consecutive reference centres), as a user builds a reference from
#      earlier footage and a few known positions; the report names the
#      aligned images beyond that bound of their true centres (the mapper
#      can place one on a copy of a repeated part);
#   4. ours: anchor_register on the first query frame (matched with its
#      verified partners), then sequential_register over the query;
#      single_image_register; scripts/baseline_colmap.sh's image_registrator
#      and mapper --Mapper.fix_existing_images 1;
#   5. evaluate_trajectory --alignment none on the query frames (report in
#      OUTPUT/SEQ/report; the truth checked against the database's verified
#      matches: the frames whose true pose disagrees with their images are
#      listed under the table, and each method's poses are checked against
#      the same matches), and each method's median over the frames every
#      method registered, with ours against each of them frame by frame
#      (evaluate_trajectory's paired comparison: the frames ours is closer
#      on, the error ratio, how often a bootstrap over the frames keeps the
#      medians' order); then ours again on every 2nd and 3rd query frame
#      (the single-image methods are evaluated on the same frames;
#      OUTPUT/SEQ/report_every_K), and on each of the K ways to take every
#      K-th frame (from the 1st, 2nd, ... query frame; the anchor, the first
#      query frame, leads each): each frame evaluated from the run that held
#      it, so that every query frame counts once (OUTPUT/SEQ/report_phases_K;
#      K times the frames of one subsampling, a steadier median).
# Prints the tables and writes them to OUTPUT/benchmark_real.md. Frames/s of
# ours is the query frames over sequential_register's wall time (registration
# with the matches in the database; anchor_register apart).
#
# Usage: scripts/benchmark_real.sh DATA_DIR [--output_path DIR]
#          [--sequences a,b,...] [--reference_step K] [--overlap N]
#          [--max_num_features N] [--num_threads N] [--build_dir DIR]
#          [--thresholds T1,T2,T3] [--ours_options "--SequentialRegistration.x v ..."]
#          [--reference_gap F1:F2] [--reuse 1]
#          [--reference_model true_poses|mapper] [--alignment_max_error_mm E]
#          [--reference_intrinsics auto|refined|given]
# Defaults: every sequence folder of DATA_DIR, --output_path
# ./benchmark_real, --overlap 10, colmap's 8192
# features, 2 threads, --build_dir build, error thresholds 10,100,1000 mm.
# DATA_DIR is only read. With --reuse 1 a sequence whose steps 1-3 completed
# in OUTPUT for the same split (OUTPUT/SEQ/prepared holds its reference list)
# keeps its database and reference, and its baselines if they completed
# (OUTPUT/SEQ/baselines_done); ours and the evaluation run again.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
if [[ $# -lt 1 || "$1" == "-h" || "$1" == "--help" ]]; then usage; exit 0; fi
if [[ ! -d "$1" ]]; then
  echo "benchmark_real.sh: DATA_DIR '$1' is not a folder (see -h)" >&2
  exit 1
fi
data_dir="$(cd "$1" && pwd)"
shift
output="$PWD/benchmark_real"
sequences=""
reference_step=""
overlap=10
max_num_features=8192
num_threads=2
build_dir="$root/build"
ours_options=""
thresholds=10,100,1000
reuse=0
reference_gap=""
reference_model=true_poses
reference_intrinsics=auto
alignment_max_error_mm=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --output_path) output="$2"; shift 2 ;;
    --sequences) sequences="$2"; shift 2 ;;
    --reference_step) reference_step="$2"; shift 2 ;;
    --overlap) overlap="$2"; shift 2 ;;
    --max_num_features) max_num_features="$2"; shift 2 ;;
    --num_threads) num_threads="$2"; shift 2 ;;
    --build_dir) build_dir="$2"; shift 2 ;;
    --ours_options) ours_options="$2"; shift 2 ;;
    --thresholds) thresholds="$2"; shift 2 ;;
    --reuse) reuse="$2"; shift 2 ;;
    --reference_gap) reference_gap="$2"; shift 2 ;;
    --reference_model) reference_model="$2"; shift 2 ;;
    --reference_intrinsics) reference_intrinsics="$2"; shift 2 ;;
    --alignment_max_error_mm) alignment_max_error_mm="$2"; shift 2 ;;
    *) echo "benchmark_real.sh: unknown option $1 (see -h)" >&2; exit 2 ;;
  esac
done
if [[ -n "$reference_gap" ]] &&
   ! awk -v g="$reference_gap" 'BEGIN { n = split(g, f, ":"); exit !(n == 2 && f[1] ~ /^[0-9.]+$/ && f[2] ~ /^[0-9.]+$/ && f[1] + 0 < f[2] + 0 && f[2] + 0 <= 1) }'; then
  echo "benchmark_real.sh: --reference_gap '$reference_gap' is not F1:F2 with 0 <= F1 < F2 <= 1" >&2
  exit 2
fi
if [[ "$reference_model" != true_poses && "$reference_model" != mapper ]]; then
  echo "benchmark_real.sh: --reference_model '$reference_model' is neither true_poses nor mapper" >&2
  exit 2
fi
if [[ "$reference_intrinsics" != auto && "$reference_intrinsics" != refined &&
      "$reference_intrinsics" != given ]]; then
  echo "benchmark_real.sh: --reference_intrinsics '$reference_intrinsics' is not auto, refined or given" >&2
  exit 2
fi
if [[ -n "$alignment_max_error_mm" ]] &&
   ! awk -v e="$alignment_max_error_mm" 'BEGIN { exit !(e ~ /^[0-9.]+$/ && e + 0 > 0) }'; then
  echo "benchmark_real.sh: --alignment_max_error_mm '$alignment_max_error_mm' is not a positive number" >&2
  exit 2
fi
bin="$build_dir/commands"
for command in anchor_register sequential_register single_image_register evaluate_trajectory; do
  if [[ ! -x "$bin/$command" ]]; then
    echo "benchmark_real.sh: $bin/$command is missing (run scripts/build.sh first)" >&2
    exit 1
  fi
done
if [[ -z "$sequences" ]]; then
  sequences=$(cd "$data_dir" && for d in */; do [[ -f "$d/ground_truth.txt" ]] && echo "${d%/}"; done | paste -sd, -)
fi
if [[ -z "$sequences" ]]; then
  echo "benchmark_real.sh: no sequence folder (with ground_truth.txt) in $data_dir" >&2
  exit 1
fi
export QT_QPA_PLATFORM=offscreen
colmap_bin="${COLMAP:-colmap}"
# shellcheck source=scripts/colmap_functions.sh
source "$root/scripts/colmap_functions.sh"
mkdir -p "$output"
output="$(cd "$output" && pwd)"
report="$output/benchmark_real.md"
: > "$report"

# Runs a named step of sequence work dir $work, appending "name wall_s cpu_s"
# to $work/timings.txt and the output to $work/logs/name.log; on failure
# prints the log's end and returns 1.
step() {
  local name="$1"
  shift
  local times
  if ! times=$( { TIMEFORMAT='%R %U %S'; time "$@" > "$work/logs/$name.log" 2>&1; } 2>&1 ); then
    echo "benchmark_real.sh: $sequence: step '$name' failed; end of $work/logs/$name.log:" >&2
    tail -n 20 "$work/logs/$name.log" >&2
    return 1
  fi
  read -r wall user system <<< "$times"
  sed -i "/^$name /d" "$work/timings.txt"
  printf '%s %.2f %.2f\n' "$name" "$wall" "$(echo "$user + $system" | bc)" >> "$work/timings.txt"
}
wall_of() { awk -v n="$1" '$1 == n { print $2 }' "$work/timings.txt"; }
cpu_of() { awk -v n="$1" '$1 == n { print $3 }' "$work/timings.txt"; }

# COLMAP images.txt lines (cam_from_world) from ground_truth.txt ($1) for the
# images of "image_id name" list $2, all with camera 1: R_cw = R_wc^T and
# t = -R_cw C, with R_wc from the quaternion (qx qy qz qw).
truth_images_txt() {
  awk 'NR == FNR { if ($0 !~ /^#/ && NF >= 8) { c[$1] = $2 " " $3 " " $4; q[$1] = $5 " " $6 " " $7 " " $8 }; next }
    {
      id = $1; name = $2
      if (!(name in c)) { printf "no ground truth for %s\n", name > "/dev/stderr"; exit 1 }
      split(c[name], C, " "); split(q[name], Q, " ")
      x = Q[1]; y = Q[2]; z = Q[3]; w = Q[4]
      n = sqrt(x*x + y*y + z*z + w*w); x /= n; y /= n; z /= n; w /= n
      # Rows of R_wc; R_cw is its transpose, so t_i = -sum_j R_wc[j][i] C_j.
      r11 = 1 - 2*(y*y + z*z); r12 = 2*(x*y - w*z); r13 = 2*(x*z + w*y)
      r21 = 2*(x*y + w*z); r22 = 1 - 2*(x*x + z*z); r23 = 2*(y*z - w*x)
      r31 = 2*(x*z - w*y); r32 = 2*(y*z + w*x); r33 = 1 - 2*(x*x + y*y)
      tx = -(r11*C[1] + r21*C[2] + r31*C[3])
      ty = -(r12*C[1] + r22*C[2] + r32*C[3])
      tz = -(r13*C[1] + r23*C[2] + r33*C[3])
      printf "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g 1 %s\n\n", id, w, -x, -y, -z, tx, ty, tz, name
    }' "$1" "$2"
}

# The evaluate_trajectory table rows ('|' lines) of log $1.
table_of() { grep '^|' "$1"; }

# Two lines: each method's median position error over the frames that every
# method registering any frame registered (from evaluate_trajectory's
# errors.csv $1), then on how many of them the first method (ours) has the
# lower error than each other, with both means. A method that registers a
# hard frame the others leave out has a higher median over its own frames;
# this compares like with like.
common_medians() {
  awk -F, 'NR > 1 {
      n = NF
      label = $1
      for (i = 2; i <= n - 7; ++i) label = label "," $i
      gsub(/^"|"$/, "", label)
      if (!(label in seen)) { seen[label] = 1; order[++num_labels] = label }
      if ($(n - 3) == 1) {
        if (!((label, $(n - 5)) in error)) ++count[$(n - 5)]
        error[label, $(n - 5)] = $(n - 1)
        if (!(label in any)) { any[label] = 1; ++num_methods }
      }
    }
    END {
      num_common = 0
      for (frame in count) if (count[frame] == num_methods) common[++num_common] = frame
      line = "On the " num_common " frames every method that registered any registered, median error (mm):"
      for (l = 1; l <= num_labels; ++l) {
        label = order[l]
        if (!(label in any)) { line = line " " label " none;"; continue }
        for (c = 1; c <= num_common; ++c) {
          v = error[label, common[c]] + 0
          for (j = c - 1; j >= 1 && sorted[j] > v; --j) sorted[j + 1] = sorted[j]
          sorted[j + 1] = v
        }
        if (num_common == 0) { line = line " " label " n/a;"; continue }
        m = num_common % 2 ? sorted[(num_common + 1) / 2] \
                           : (sorted[num_common / 2] + sorted[num_common / 2 + 1]) / 2
        line = line sprintf(" %s %.2f;", label, m)
      }
      print line
      # A median of a few frames can hide which method is better frame by
      # frame: the first method (ours) against each other, on the same frames.
      first = order[1]
      if (num_common == 0 || !(first in any)) exit
      line = "On those frames " first " has the lower error on:"
      for (l = 2; l <= num_labels; ++l) {
        label = order[l]
        if (!(label in any)) continue
        wins = 0; sum_first = 0; sum_other = 0
        for (c = 1; c <= num_common; ++c) {
          a = error[first, common[c]] + 0; b = error[label, common[c]] + 0
          wins += a < b; sum_first += a; sum_other += b
        }
        line = line sprintf(" %d of %d against %s (mean %.2f against %.2f mm);", wins, num_common,
                            label, sum_first / num_common, sum_other / num_common)
      }
      print line
    }' "$1"
}

# The lines of section $2 of evaluate_trajectory's report.md $1 (its
# heading left out; nothing if the report has no such section).
section_of() {
  awk -v title="## $2" '$0 == title { on = 1; getline; next } /^## / { on = 0 } on' "$1"
}

# The lines of TRAJECTORY for the query frames of one phase of 1 in STRIDE
# (those whose index in QUERY_LIST is PHASE modulo STRIDE), and its comment
# header if HEADER is 1.
phase_poses() {
  local query_list="$1" stride="$2" phase="$3" trajectory="$4" header="$5"
  awk -v k="$stride" -v p="$phase" '(NR - 1) % k == p { print $1 }' "$query_list" \
    | awk -v header="$header" 'NR == FNR { keep[$1] = 1; next }
        /^#/ { if (header) print; next } ($1 in keep)' - "$trajectory"
}

# Ours (sequential_register from the anchor's model) on the frames of list $2
# into $3, as step $1.
ours_on() {
  # shellcheck disable=SC2086  # ours_options is a list of options
  step "$1" "$bin/sequential_register" --database_path "$work/database.db" \
    --input_path "$work/augmented" --image_list_path "$2" --output_path "$3" \
    --SequentialRegistration.num_threads "$num_threads" $ours_options
}

# Evaluates estimate $3 (labelled $4) and the single-image methods on the
# frames of list $2 as step evaluate_$1 (report in $work/report_$1, with the
# checks against the matches), and adds the table, headed $5, and how far
# the methods lie apart to the report.
evaluate_with_single_images() {
  step "evaluate_$1" "$bin/evaluate_trajectory" --ground_truth_path "$seq_dir/ground_truth.txt" \
    --image_list_path "$2" --alignment none --Evaluation.thresholds "$thresholds" \
    --output_path "$work/report_$1" --overwrite 1 --database_path "$work/database.db" \
    --reference_path "$work/reference" --estimate_path "$3" --label "$4" \
    --estimate_path "$work/single_image" --label "single_image_register" \
    --estimate_path "$work/colmap/image_registrator" --label "colmap image_registrator" || return 1
  {
    echo "$5"
    echo
    table_of "$work/logs/evaluate_$1.log"
    echo
    common_medians "$work/report_$1/errors.csv"
    echo
    section_of "$work/report_$1/report.md" "Agreement between the estimates"
    section_of "$work/report_$1/report.md" "Paired comparison"
  } >> "$report"
}

# The true-pose reference in $work/reference from point_triangulator's in
# $work/reference_work/triangulated, its focal lengths refined or not as
# --reference_intrinsics says (scripts/refine_reference_intrinsics.sh: with
# auto if refining them at the true poses lowers the reference's RMS
# reprojection error by a tenth, a calibration that disagrees with the poses,
# KITTI_sequence_2: 0.57 -> 0.38 px, not noise, the Strecha scenes: 0.1 to
# 3.2%). The choice and both errors go to $work/reference_intrinsics.txt.
refine_reference_intrinsics() {
  description="true poses, point_triangulator"
  step reference_intrinsics env COLMAP="$colmap_bin" "$root/scripts/refine_reference_intrinsics.sh" \
    --input_path "$work/reference_work/triangulated" --output_path "$work/reference_work/chosen" \
    --mode "$reference_intrinsics" --report_path "$work/reference_intrinsics.txt" || return 1
  cp "$work/reference_work/chosen"/* "$work/reference/"
  if grep -q '^focal lengths refined' "$work/reference_intrinsics.txt"; then
    description="$description, focal lengths refined"
  fi
}

# The reference of --reference_model mapper in $work/reference: colmap mapper
# on the reference images of $work/reference_work/database.db, its largest
# model aligned to the images' true centres ($1/ground_truth.txt).
mapper_reference() {
  mkdir -p "$work/reference_work/sparse"
  description="colmap mapper, aligned to the true centres"
  local refine_focal=0
  if [[ "$reference_intrinsics" != given ]]; then
    refine_focal=1
    description="$description, focal lengths refined"
  fi
  step reference_mapper "$colmap_bin" mapper --database_path "$work/reference_work/database.db" \
    --image_path "$work/images" --image_list_path "$work/reference_images.txt" \
    --output_path "$work/reference_work/sparse" --Mapper.num_threads "$num_threads" \
    --Mapper.ba_refine_focal_length "$refine_focal" --Mapper.ba_refine_principal_point 0 \
    --Mapper.ba_refine_extra_params 0 || return 1
  local count model
  read -r count model <<< "$(largest_model "$work/reference_work/sparse")"
  [[ -n "$model" ]] || count=0
  if (( count < 3 )); then
    early_failure="colmap mapper registered $count of the reference images in one model; model_aligner needs 3"
    echo "benchmark_real.sh: $sequence: $early_failure" >&2
    return 1
  fi
  awk 'NR == FNR { keep[$1] = 1; next } !/^#/ && ($1 in keep) { print $1, $2, $3, $4 }' \
    "$work/reference_images.txt" "$1/ground_truth.txt" > "$work/reference_positions.txt"
  local max_error="$alignment_max_error_mm"
  if [[ -z "$max_error" ]]; then
    # 5% of the median step between consecutive reference centres.
    max_error=$(awk 'NR > 1 { print sqrt(($2 - x) ^ 2 + ($3 - y) ^ 2 + ($4 - z) ^ 2) }
                     { x = $2; y = $3; z = $4 }' "$work/reference_positions.txt" | sort -g \
      | awk '{ d[NR] = $1 } END { m = NR % 2 ? d[(NR + 1) / 2] : (d[NR / 2] + d[NR / 2 + 1]) / 2
                                  printf "%.6g", 0.05 * m }')
  fi
  echo "$count images in colmap mapper's largest model; alignment inliers within $max_error mm" \
    > "$work/reference_model.txt"
  step model_aligner "$colmap_bin" model_aligner --input_path "$model" \
    --output_path "$work/reference" --ref_images_path "$work/reference_positions.txt" \
    --ref_is_gps 0 --alignment_type custom --robust_alignment 1 \
    --robust_alignment_max_error "$max_error" || return 1
  # The aligned images against their true centres: colmap's mapper can place
  # one wrong (on a copy of a repeated part, say), and the alignment's robust
  # fit leaves it where it is. Such images are named in the report, as the
  # cells near them measure a wrong reference.
  step reference_check "$bin/evaluate_trajectory" --ground_truth_path "$1/ground_truth.txt" \
    --estimate_path "$work/reference" --label reference --alignment none \
    --output_path "$work/reference_work/check" || return 1
  # errors.csv: estimate, frame_index, image_name, has_truth, registered,
  # alignment_inlier, position_error_mm, rotation_error_deg.
  awk -F, -v bound="$max_error" '
    NR > 1 && $5 == 1 {
      ++n
      if ($7 > bound) { list = list (k++ ? ", " : ": ") sprintf("%s %.3g mm, %.3g deg", $3, $7, $8) }
    }
    END { printf "%d of the %d aligned reference images lie beyond %s mm of their true centres%s\n", k, n, bound, list }' \
    "$work/reference_work/check/errors.csv" >> "$work/reference_model.txt"
}

run_sequence() {
  local seq_dir="$data_dir/$sequence"
  for required in images camera.txt ground_truth.txt; do
    if [[ ! -e "$seq_dir/$required" ]]; then
      early_failure="$seq_dir/$required is missing"
      echo "benchmark_real.sh: $early_failure" >&2
      return 1
    fi
  done
  work="$output/$sequence"
  local all_images reference_images query_images
  all_images=$(cd "$seq_dir/images" && ls | sort)
  local k="$reference_step"
  if [[ -z "$k" ]]; then
    k=$(sed -n 's/^reference_step *= *//p' "$seq_dir/benchmark.txt" 2>/dev/null | head -1)
  fi
  k="${k:-3}"
  local gap_from=0 gap_to=0
  if [[ -n "$reference_gap" ]]; then
    gap_from="${reference_gap%%:*}"
    gap_to="${reference_gap##*:}"
  fi
  # Every k-th image outside the gap is a reference image; the rest are the query.
  local num_images num_reference
  num_images=$(grep -c . <<< "$all_images")
  local split='{
      i = NR - 1
      reference = i % k == 0 && !(i >= from * n && i < to * n)
      if (reference == want) print
    }'
  reference_images=$(awk -v k="$k" -v n="$num_images" -v from="$gap_from" -v to="$gap_to" \
    -v want=1 "$split" <<< "$all_images")
  query_images=$(awk -v k="$k" -v n="$num_images" -v from="$gap_from" -v to="$gap_to" \
    -v want=0 "$split" <<< "$all_images")
  num_reference=$(grep -c . <<< "$reference_images")
  if [[ "$num_reference" -lt 2 ]]; then
    early_failure="the split leaves $num_reference reference image(s); the reference needs 2 (a smaller --reference_gap or --reference_step)"
    echo "benchmark_real.sh: $sequence: $early_failure" >&2
    return 1
  fi
  # The marker holds the reference list it was built from (another split
  # needs other matches) and the kind of reference (another kind keeps the
  # matches and builds the reference again).
  local reusing=0 reusing_matches=0
  local prepared_as="$reference_images
reference_model $reference_model ${alignment_max_error_mm:-auto} intrinsics $reference_intrinsics"
  if [[ "$reuse" == 1 && -f "$work/prepared" ]]; then
    if [[ "$(grep -v '^reference_model ' "$work/prepared")" == "$reference_images" ]]; then
      reusing_matches=1
      [[ "$(cat "$work/prepared")" == "$prepared_as" ]] && reusing=1
    fi
  fi
  if [[ "$reusing" == 1 ]]; then
    echo "benchmark_real.sh: $sequence: reusing the features, matches and reference in $work" >&2
  elif [[ "$reusing_matches" == 1 ]]; then
    echo "benchmark_real.sh: $sequence: reusing the features and matches in $work; building the reference again" >&2
    rm -rf "$work/reference" "$work/baselines_done" "$work/prepared" \
      "$work/reference_description.txt" "$work/reference_intrinsics.txt" "$work/reference_model.txt"
  else
    if [[ "$reuse" == 1 && -f "$work/prepared" ]]; then
      echo "benchmark_real.sh: $sequence: $work was prepared for another split; preparing again" >&2
    fi
    rm -rf "$work"
    mkdir -p "$work/logs"
    : > "$work/timings.txt"
    ln -s "$seq_dir/images" "$work/images"
  fi
  echo "$all_images" > "$work/all_images.txt"
  echo "$reference_images" > "$work/reference_images.txt"
  echo "$query_images" > "$work/query_images.txt"
  local num_query
  num_query=$(wc -l < "$work/query_images.txt")
  read -r model width height params <<< "$(grep -v '^#' "$seq_dir/camera.txt" | head -1)"
  params="$(echo "$params" | tr ' ' ',')"

  local database="$work/database.db"
  if [[ "$reusing_matches" == 0 ]]; then
    # 2. Features and matches.
    step feature_extractor "$colmap_bin" feature_extractor --database_path "$database" \
      --image_path "$work/images" --ImageReader.camera_model "$model" \
      --ImageReader.single_camera 1 --ImageReader.camera_params "$params" \
      --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads "$num_threads" \
      --SiftExtraction.max_num_features "$max_num_features" || return 1
    awk -v overlap="$overlap" '
      FILENAME == ARGV[1] { ref[++nr] = $1; next }
      { query[++nq] = $1 }
      END {
        for (i = 1; i <= nr; ++i) for (j = i + 1; j <= nr; ++j) print ref[i], ref[j]
        for (i = 1; i <= nq; ++i) {
          for (j = 1; j <= nr; ++j) print query[i], ref[j]
          for (j = i + 1; j <= nq && j <= i + overlap; ++j) print query[i], query[j]
        }
      }' "$work/reference_images.txt" "$work/query_images.txt" > "$work/pairs.txt"
    step matches_importer "$colmap_bin" matches_importer --database_path "$database" \
      --match_list_path "$work/pairs.txt" --match_type pairs --SiftMatching.use_gpu 0 \
      --SiftMatching.num_threads "$num_threads" || return 1
  fi
  # What the reference is, for the report (set by the functions building it).
  local description=""
  if [[ "$reusing" == 0 ]]; then
    # 3. The reference: at the true poses, or colmap mapper's aligned.
    mkdir -p "$work/truth_input" "$work/reference_work"
    echo "1 $model $width $height ${params//,/ }" > "$work/truth_input/cameras.txt"
    : > "$work/truth_input/points3D.txt"
    sqlite3 "$database" "SELECT image_id, name FROM images;" | tr '|' ' ' \
      | awk 'NR == FNR { keep[$1] = 1; next } ($2 in keep)' "$work/reference_images.txt" - \
      > "$work/reference_ids.txt"
    truth_images_txt "$seq_dir/ground_truth.txt" "$work/reference_ids.txt" \
      > "$work/truth_input/images.txt" || return 1
    cp "$database" "$work/reference_work/database.db"
    mkdir -p "$work/reference"
    if [[ "$reference_model" == true_poses ]]; then
      mkdir -p "$work/reference_work/triangulated"
      step point_triangulator "$colmap_bin" point_triangulator \
        --database_path "$work/reference_work/database.db" --image_path "$work/images" \
        --input_path "$work/truth_input" --output_path "$work/reference_work/triangulated" || return 1
      refine_reference_intrinsics || return 1
    else
      mapper_reference "$seq_dir" || return 1
    fi
    rm -rf "$work/reference_work"
    echo "$description" > "$work/reference_description.txt"
    echo "$prepared_as" > "$work/prepared"
  fi

  # 4. The methods.
  head -1 "$work/query_images.txt" > "$work/anchors.txt"
  rm -rf "$work/augmented" "$work/ours" "$work"/ours_every_* "$work"/ours_phases_*
  step anchor_register "$bin/anchor_register" --database_path "$database" \
    --reference_path "$work/reference" --anchor_list_path "$work/anchors.txt" \
    --output_path "$work/augmented" --AnchorRegistration.num_threads "$num_threads" || return 1
  ours_on sequential_register "$work/query_images.txt" "$work/ours" || return 1
  if [[ "$reusing" == 0 || ! -f "$work/baselines_done" ]]; then
    rm -rf "$work/single_image" "$work/colmap"
    step single_image_register "$bin/single_image_register" --database_path "$database" \
      --input_path "$work/reference" --image_list_path "$work/query_images.txt" \
      --output_path "$work/single_image" || return 1
    "$root/scripts/baseline_colmap.sh" "$work" "$work/colmap" --only b,c \
      --num_threads "$num_threads" --query_image_list_path "$work/query_images.txt" \
      > "$work/logs/baseline_colmap.log" 2>&1 || true
    cat "$work/colmap/timings.txt" >> "$work/timings.txt"
    touch "$work/baselines_done"
  fi

  # 5. Evaluation, all query frames and subsampled.
  local evaluated=("--estimate_path" "$work/ours" "--label" "Ours"
                   "--estimate_path" "$work/single_image" "--label" "single_image_register"
                   "--estimate_path" "$work/colmap/image_registrator" "--label" "colmap image_registrator"
                   "--estimate_path" "$work/colmap/mapper_fix_existing" "--label" "colmap mapper, fixed reference")
  step evaluate "$bin/evaluate_trajectory" --ground_truth_path "$seq_dir/ground_truth.txt" \
    --image_list_path "$work/query_images.txt" --alignment none --Evaluation.thresholds "$thresholds" \
    --output_path "$work/report" --overwrite 1 --database_path "$database" \
    --reference_path "$work/reference" "${evaluated[@]}" || return 1
  local seconds fps
  seconds=$(wall_of sequential_register)
  fps=$(awk -v n="$num_query" -v s="$seconds" 'BEGIN { printf "%.1f", n / s }')
  local single_fps
  single_fps=$(awk -v n="$num_query" -v s="$(wall_of single_image_register)" 'BEGIN { printf "%.1f", n / s }')
  {
    echo "## $sequence"
    echo
    echo "$(wc -l < "$work/reference_images.txt") reference images (1 in ${k}, $(cat "$work/reference_description.txt" 2>/dev/null || echo "$reference_model")), $num_query query frames; features a frame (mean): $(sqlite3 "$database" "SELECT CAST(AVG(rows) AS INT) FROM keypoints;"); ours: sequential_register $seconds s wall ($(cpu_of sequential_register) s CPU), $fps frames/s (single_image_register $single_fps frames/s); anchor_register $(wall_of anchor_register) s."
    echo
    # The mapper reference's images beyond the alignment's bound.
    if [[ "$reference_model" == mapper && -f "$work/reference_model.txt" ]]; then
      echo "Reference: $(sed -n 2p "$work/reference_model.txt")."
      echo
    fi
    table_of "$work/logs/evaluate.log"
    echo
    common_medians "$work/report/errors.csv"
    echo
    section_of "$work/report/report.md" "Agreement between the estimates"
    section_of "$work/report/report.md" "Paired comparison"
    section_of "$work/report/report.md" "Ground truth against the matches"
  } >> "$report"
  local stride
  for stride in 2 3; do
    awk -v k="$stride" '(NR - 1) % k == 0' "$work/query_images.txt" > "$work/query_every_$stride.txt"
    ours_on "sequential_register_every_$stride" "$work/query_every_$stride.txt" "$work/ours_every_$stride" || return 1
    evaluate_with_single_images "every_$stride" "$work/query_every_$stride.txt" \
      "$work/ours_every_$stride" "Ours, 1 frame in ${stride}" \
      "One query frame in ${stride} ($(wc -l < "$work/query_every_$stride.txt") frames):" || return 1
    # The other phases of the subsampling, each led by the anchor; the frames
    # of phase p (query index mod stride) taken from its own run.
    local phase pooled="$work/ours_phases_$stride.txt"
    phase_poses "$work/query_images.txt" "$stride" 0 "$work/ours_every_$stride/trajectory.txt" 1 \
      > "$pooled"
    for ((phase = 1; phase < stride; ++phase)); do
      local list="$work/query_every_${stride}_from_$phase.txt"
      awk -v k="$stride" -v p="$phase" 'NR == 1 || (NR - 1) % k == p' "$work/query_images.txt" \
        > "$list"
      ours_on "sequential_register_every_${stride}_from_$phase" "$list" "$work/ours_every_${stride}_from_$phase" ||
        return 1
      phase_poses "$work/query_images.txt" "$stride" "$phase" \
        "$work/ours_every_${stride}_from_$phase/trajectory.txt" 0 >> "$pooled"
    done
    evaluate_with_single_images "phases_$stride" "$work/query_images.txt" "$pooled" \
      "Ours, 1 frame in ${stride}, every phase" \
      "One query frame in ${stride}, each of the ${stride} phases ($num_query frames, each from the run of its phase):" ||
      return 1
  done
  # The registration log's "how" column: how each frame of ours was placed.
  {
    echo "Ours, how the frames were registered: $(awk -F, 'NR > 1 { ++n[$3] } END { for (k in n) printf "%s %d; ", (k == "" ? "none" : k), n[k] }' "$work/ours/registration_log.csv")"
    echo
  } >> "$report"
}

status=0
IFS=',' read -r -a sequence_list <<< "$sequences"
for sequence in "${sequence_list[@]}"; do
  echo "benchmark_real.sh: $sequence ..." >&2
  # Set by run_sequence when it stops before the sequence's work folder is
  # made (its logs, if any, are then another run's).
  early_failure=""
  if ! run_sequence; then
    if [[ -n "$early_failure" ]]; then
      echo "## $sequence: failed: $early_failure" >> "$report"
    else
      echo "## $sequence: failed (see $output/$sequence/logs)" >> "$report"
    fi
    status=1
  fi
done
cat "$report"
exit "$status"
