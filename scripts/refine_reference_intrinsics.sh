#!/usr/bin/env bash
# Checks a reference model built at known poses (colmap point_triangulator's)
# for a calibration that disagrees with those poses, and refines its focal
# lengths if it does. With stock colmap 3.8:
#   1. bundle_adjuster with every pose and intrinsic constant, the points
#      free: the reference's RMS reprojection error at its calibration;
#   2. the same with the focal lengths free too (principal points and
#      distortion constant).
# --mode auto (default) keeps the refined focal lengths if they lower the RMS
# error by --min_gain (a tenth) or more. That marks a calibration at odds
# with the poses (KITTI_sequence_2's stated calibration: 0.569 -> 0.376 px,
# and half its registration error, docs/benchmark.md section 4, session 32),
# not the noise of a good one (the Strecha scenes gain 0.1 to 3.2%). With
# --mode refined they are kept always, with given never.
# Prints one line: the choice, both RMS errors and each changed camera's focal
# lengths ("camera 1: 718.86 718.86 -> 713.52 679.71 px"). The same goes to
# --report_path if given. The input model is only read. OUTPUT gets the chosen
# model (colmap binary files); it is written under a temporary name and
# renamed into place, and must not exist.
#
# Usage: scripts/refine_reference_intrinsics.sh --input_path MODEL --output_path OUTPUT
#          [--mode auto|refined|given] [--min_gain 0.1] [--report_path FILE]
# colmap is $COLMAP if set, else colmap on the PATH. Exit status: 0 done, 1 a
# colmap step failed (its log's end is printed), 2 bad arguments.
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
fail() { echo "refine_reference_intrinsics.sh: $*" >&2; exit 2; }
if [[ $# -eq 0 || "$1" == "-h" || "$1" == "--help" ]]; then usage; exit 0; fi
input=""
output=""
mode=auto
min_gain=0.1
report=""
while [[ $# -gt 0 ]]; do
  [[ $# -ge 2 ]] || fail "$1 needs a value (see -h)"
  case "$1" in
    --input_path) input="$2"; shift 2 ;;
    --output_path) output="$2"; shift 2 ;;
    --mode) mode="$2"; shift 2 ;;
    --min_gain) min_gain="$2"; shift 2 ;;
    --report_path) report="$2"; shift 2 ;;
    *) fail "unknown option $1 (see -h)" ;;
  esac
done
[[ -n "$input" && -n "$output" ]] || fail "--input_path and --output_path are required (see -h)"
for file in cameras.bin images.bin points3D.bin; do
  [[ -f "$input/$file" ]] || fail "$input has no $file: expected a colmap binary model folder"
done
[[ "$mode" == auto || "$mode" == refined || "$mode" == given ]] ||
  fail "--mode '$mode' is not auto, refined or given"
awk -v g="$min_gain" 'BEGIN { exit !(g ~ /^[0-9.]+$/ && g + 0 >= 0 && g + 0 < 1) }' ||
  fail "--min_gain '$min_gain' is not a number in [0, 1)"
[[ ! -e "$output" ]] || fail "$output exists; remove it first"
[[ -d "$(dirname "$output")" ]] || fail "the folder of $output does not exist"
colmap_bin="${COLMAP:-colmap}"

final="$(cd "$(dirname "$output")" && pwd)/$(basename "$output")"
work="$final.tmp-$$"
rm -rf "$work"
mkdir -p "$work/points_only" "$work/refined" "$work/text_input" "$work/text_refined"
trap 'rm -rf "$work"' EXIT

# adjust NAME REFINE_FOCAL: bundle_adjuster on the input into $work/NAME, the
# poses constant; prints its final RMS reprojection error (px).
adjust() {
  if ! "$colmap_bin" bundle_adjuster --input_path "$input" --output_path "$work/$1" \
      --BundleAdjustment.refine_extrinsics 0 --BundleAdjustment.refine_focal_length "$2" \
      --BundleAdjustment.refine_principal_point 0 --BundleAdjustment.refine_extra_params 0 \
      > "$work/$1.log" 2>&1; then
    echo "refine_reference_intrinsics.sh: colmap bundle_adjuster failed; end of its log:" >&2
    tail -n 20 "$work/$1.log" >&2
    return 1
  fi
  local cost
  cost=$(sed -n 's/^ *Final cost *: *\([0-9.e+-]*\) \[px\].*/\1/p' "$work/$1.log" | tail -1)
  if [[ -z "$cost" ]]; then
    echo "refine_reference_intrinsics.sh: no final cost in colmap bundle_adjuster's log:" >&2
    tail -n 20 "$work/$1.log" >&2
    return 1
  fi
  echo "$cost"
}

points_px=$(adjust points_only 0) || exit 1
refined_px=$(adjust refined 1) || exit 1
keep=given
if [[ "$mode" == refined ]] ||
   { [[ "$mode" == auto ]] &&
     awk -v a="$refined_px" -v b="$points_px" -v g="$min_gain" 'BEGIN { exit !(a <= (1 - g) * b) }'; }; then
  keep=refined
fi

if [[ "$keep" == refined ]]; then
  # The focal lengths that changed, from the text form of both models.
  # to_text MODEL NAME: MODEL as text into $work/text_NAME.
  to_text() {
    "$colmap_bin" model_converter --input_path "$1" --output_path "$work/text_$2" \
      --output_type TXT > "$work/convert_$2.log" 2>&1 || {
      echo "refine_reference_intrinsics.sh: colmap model_converter failed:" >&2
      tail -n 20 "$work/convert_$2.log" >&2
      exit 1
    }
  }
  to_text "$input" input
  to_text "$work/refined" refined
  # A camera line: ID MODEL WIDTH HEIGHT PARAMS; the focal lengths lead the
  # parameters (one for SIMPLE_* and RADIAL models, two for the others).
  focal_changes=$(awk '
      function focal(model, p) {
        if (model ~ /^(SIMPLE_PINHOLE|SIMPLE_RADIAL|SIMPLE_RADIAL_FISHEYE|RADIAL|RADIAL_FISHEYE)$/) {
          return sprintf("%.2f", p[5])
        }
        return sprintf("%.2f %.2f", p[5], p[6])
      }
      /^#/ || NF < 5 { next }
      { n = split($0, p, " "); f = focal($2, p) }
      NR == FNR { before[$1] = f; next }
      before[$1] != f { printf "%scamera %s: %s -> %s px", sep, $1, before[$1], f; sep = "; " }' \
    "$work/text_input/cameras.txt" "$work/text_refined/cameras.txt")
  line="focal lengths refined: RMS reprojection error $refined_px px (the points alone adjusted: $points_px px); ${focal_changes:-no focal length changed}"
  mv "$work/refined" "$final"
else
  line="as given: refined focal lengths give $refined_px px, the points alone adjusted $points_px px"
  mkdir -p "$work/given"
  cp "$input/cameras.bin" "$input/images.bin" "$input/points3D.bin" "$work/given/"
  mv "$work/given" "$final"
fi
echo "$line"
if [[ -n "$report" ]]; then echo "$line" > "$report"; fi
