#!/usr/bin/env bash
# The main job on the embedded small scene, end to end, on a fresh machine:
#   installs what is missing, builds, renders `synthesize_inspection --preset
#   test`, builds the reference with stock colmap, detects anchors with the CNN
#   (or takes them from the labels), registers the anchors and then every
#   query frame, and evaluates the result against the ground truth.
# Usage: scripts/demo.sh [WORK_DIR] [--anchors detected|labels]
#   WORK_DIR defaults to ./demo (replaced if it exists). Nothing is downloaded
#   but Debian packages.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="$root/demo"
anchors_from=detected
while [[ $# -gt 0 ]]; do
  case "$1" in
    --anchors) anchors_from="$2"; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) work="$1"; shift ;;
  esac
done
case "$anchors_from" in detected|labels) ;; *) echo "--anchors detected|labels" >&2; exit 2 ;; esac

start=$(date +%s)
step() { echo "== [$(( $(date +%s) - start )) s] $*" >&2; }
export QT_QPA_PLATFORM=offscreen

step "install and build"
"$root/scripts/build.sh" "$root/build" > "$root/build.log" 2>&1 || {
  tail -40 "$root/build.log" >&2; exit 1; }
bin="$root/build/commands"

rm -rf "$work"
mkdir -p "$work"
data="$work/data"

step "render the test scene"
"$bin/synthesize_inspection" --preset test --output_path "$data"

step "reference model with stock colmap"
"$root/scripts/build_reference.sh" "$data" > "$work/build_reference.log" 2>&1 || {
  tail -40 "$work/build_reference.log" >&2; exit 1; }

ls "$data/images/query" | sed 's|^|query/|' > "$work/frames.txt"

if [[ "$anchors_from" == detected ]]; then
  step "train the anchor detector on the reference passes' labels"
  grep -E '^(db1|db2)/' "$data/anchor_labels.txt" > "$work/reference_labels.txt"
  "$bin/anchor_detect" train --image_path "$data/images" \
    --annotation_path "$work/reference_labels.txt" --output_path "$work/anchor_model.pt"
  step "detect anchors in the query video"
  "$bin/anchor_detect" predict --image_path "$data/images" --model_path "$work/anchor_model.pt" \
    --image_list_path "$work/frames.txt" --output_path "$work/anchors" \
    --AnchorDetector.num_anchors 8 --annotation_path "$data/anchor_labels.txt"
  anchor_list="$work/anchors/anchors.txt"
else
  step "anchors from the generator's labels (oracle)"
  awk '$1 ~ /^query\// && $2 == 1 {print $1}' "$data/anchor_labels.txt" > "$work/anchors.txt"
  anchor_list="$work/anchors.txt"
fi

step "anchor_register"
"$bin/anchor_register" --database_path "$data/database.db" --reference_path "$data/reference" \
  --anchor_list_path "$anchor_list" --output_path "$work/augmented"

step "sequential_register"
"$bin/sequential_register" --database_path "$data/database.db" --input_path "$work/augmented" \
  --image_list_path "$work/frames.txt" --output_path "$work/registered"

step "evaluate against the ground truth"
"$bin/evaluate_trajectory" --ground_truth_path "$data/ground_truth" \
  --estimate_path "$work/registered" --label "anchorloc (ours)" \
  --image_list_path "$work/frames.txt" --alignment none --output_path "$work/report"

step "done: report in $work/report/report.md, plots in $work/report/"
