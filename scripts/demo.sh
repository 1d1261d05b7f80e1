#!/usr/bin/env bash
# The main job on the embedded small scene, end to end, on a fresh machine:
#   installs what is missing, builds, then runs scripts/benchmark.sh --preset
#   test: renders the test scene, builds the reference with stock colmap,
#   detects anchors with the CNN (or takes them from the labels), registers
#   the anchors and every query frame (ours), runs the single-image and the
#   stock-colmap baselines, and prints the evaluation table against the
#   ground truth with the path of the report (plots in WORK_DIR/report/);
#   then writes the inspector's report of our registration (inspection_report:
#   WORK_DIR/inspection/index.html) and prints its path.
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
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) work="$1"; shift ;;
  esac
done
case "$anchors_from" in detected|labels) ;; *) echo "--anchors detected|labels" >&2; exit 2 ;; esac

start=$(date +%s)
echo "== [0 s] install and build (log: $root/build.log)" >&2
"$root/scripts/build.sh" "$root/build" > "$root/build.log" 2>&1 || {
  tail -40 "$root/build.log" >&2; exit 1; }
echo "== [$(( $(date +%s) - start )) s] build done" >&2

rm -rf "$work"
"$root/scripts/benchmark.sh" --preset test --output_path "$work" --anchors "$anchors_from" \
  --build_dir "$root/build"

# The inspector's report of our registration (the chamber is a ring about z).
marks=()
[[ -s "$work/data/marks.txt" ]] && marks=(--point_list_path "$work/data/marks.txt")
report_index=$("$root/build/commands/inspection_report" --input_path "$work/ours" \
  --reference_path "$work/data/reference" --image_path "$work/data/images" \
  --output_path "$work/inspection" --Coverage.map ring --Coverage.axis 0,0,1 "${marks[@]}" \
  2> "$work/inspection_report.log") || { tail -20 "$work/inspection_report.log" >&2; exit 1; }
echo "== [$(( $(date +%s) - start )) s] demo done: $work/benchmark.md (evaluation:" \
  "$work/report/report.md)" >&2
echo "Inspection report: $report_index"
