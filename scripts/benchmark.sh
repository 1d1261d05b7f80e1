#!/usr/bin/env bash
# The paper's comparison (Taira et al., Table 1 and Fig. 4, extended) on a
# rendered inspection, every method on the same database and reference:
#
#   1. synthesize_inspection --preset P (unless --data_dir holds a dataset),
#      scripts/build_reference.sh (unless DATA_DIR/reference exists);
#   2. anchors: anchor_detect train on the labels of every Nth reference
#      frame (--label_stride N: default 10, i.e. 10% of db1 and db2 as in the
#      paper; 2 for the test preset, whose passes are 80 frames) and predict on
#      the query frames (--anchors detected), or the generator's labels
#      (--anchors labels, an oracle). With --label_fill 1 (default) the frames
#      between two annotated frames of a pass with the same label train with
#      that label too (scripts/reference_labels.sh --fill 1, from the
#      annotated labels alone). With --unlabelled 1 (default) the query frames
#      train as unlabelled frames (positive-unlabelled training; their labels
#      are not read);
#   3. ours: anchor_register, then sequential_register over the query frames.
#      The anchors' location knowledge (--place_images labels, the paper's
#      setting): the annotated reference frames that see the insert point are
#      the images anchor_register matches them with; --place_images none
#      matches each anchor with its verified partners in the database instead;
#   4. single_image_register on the reference (the paper's baseline);
#   5. scripts/baseline_colmap.sh: colmap mapper on the query frames alone
#      (on-the-fly SfM), image_registrator, mapper continued from the
#      reference with its images fixed;
#   6. evaluate_trajectory: every estimate registered to the reference with
#      --alignment none into OUTPUT/report (plots), the query-only mapper with
#      --alignment sim3 into OUTPUT/report_sim3 (its own scale and frame).
# Prints one table (the paper's columns, the threshold shares, and the wall
# and CPU time of each method) and writes it with the timings to OUTPUT/benchmark.md.
# Wall time of ours: anchor prediction + anchor_register + sequential_register
# (training is listed apart). Timings: OUTPUT/timings.txt ("step wall_s cpu_s").
#
# Usage: scripts/benchmark.sh [--preset test|default] [--data_dir DIR]
#          [--output_path DIR] [--anchors detected|labels] [--build_dir DIR]
#          [--num_threads N] [--num_anchors N] [--label_stride N]
#          [--place_images labels|none] [--label_fill 0|1] [--unlabelled 0|1]
#          [--max_label_anchors N]
# Defaults: --preset test, --data_dir OUTPUT/data, --output_path
# ./benchmark_<preset> (replaced, except a --data_dir inside it), --anchors
# detected, --build_dir build (built beforehand: scripts/build.sh), 2 threads,
# --num_anchors 8 for the test preset, else anchor_detect's default (32)
# (detected anchors); --anchors labels takes every labelled query frame, or
# the first --max_label_anchors of them.
# DATA_DIR is written only when it must be rendered or its reference built;
# the commands read its database and never modify it.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
preset=test
data_dir=""
output=""
anchors_from=detected
build_dir="$root/build"
num_threads=2
num_anchors=""
max_label_anchors=""
label_stride=""
place_images=labels
label_fill=1
unlabelled=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --preset) preset="$2"; shift 2 ;;
    --data_dir) data_dir="$2"; shift 2 ;;
    --output_path) output="$2"; shift 2 ;;
    --anchors) anchors_from="$2"; shift 2 ;;
    --build_dir) build_dir="$2"; shift 2 ;;
    --num_threads) num_threads="$2"; shift 2 ;;
    --num_anchors) num_anchors="$2"; shift 2 ;;
    --max_label_anchors) max_label_anchors="$2"; shift 2 ;;
    --label_stride) label_stride="$2"; shift 2 ;;
    --place_images) place_images="$2"; shift 2 ;;
    --label_fill) label_fill="$2"; shift 2 ;;
    --unlabelled) unlabelled="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "benchmark.sh: unknown argument $1 (see -h)" >&2; exit 2 ;;
  esac
done
case "$preset" in test|default) ;; *) echo "benchmark.sh: --preset test|default" >&2; exit 2 ;; esac
case "$anchors_from" in detected|labels) ;; *) echo "benchmark.sh: --anchors detected|labels" >&2; exit 2 ;; esac
case "$place_images" in labels|none) ;; *) echo "benchmark.sh: --place_images labels|none" >&2; exit 2 ;; esac
case "$label_fill" in 0|1) ;; *) echo "benchmark.sh: --label_fill 0|1" >&2; exit 2 ;; esac
case "$unlabelled" in 0|1) ;; *) echo "benchmark.sh: --unlabelled 0|1" >&2; exit 2 ;; esac
if [[ -z "$num_anchors" && "$preset" == test ]]; then num_anchors=8; fi
if [[ -z "$label_stride" ]]; then
  if [[ "$preset" == test ]]; then label_stride=2; else label_stride=10; fi
fi
if ! [[ "$label_stride" =~ ^[1-9][0-9]*$ ]]; then
  echo "benchmark.sh: --label_stride must be a positive integer" >&2; exit 2
fi
bin="$build_dir/commands"
for command in synthesize_inspection anchor_detect anchor_register sequential_register \
               single_image_register evaluate_trajectory; do
  if [[ ! -x "$bin/$command" ]]; then
    echo "benchmark.sh: $bin/$command is missing; build first (scripts/build.sh $build_dir)" >&2
    exit 1
  fi
done
[[ -n "$output" ]] || output="$PWD/benchmark_$preset"
mkdir -p "$output"
output="$(cd "$output" && pwd)"
[[ -n "$data_dir" ]] || data_dir="$output/data"
if [[ -d "$data_dir" ]]; then data_dir="$(cd "$data_dir" && pwd)"; fi
# Replace earlier results, never the dataset.
find "$output" -mindepth 1 -maxdepth 1 ! -path "$data_dir" ! -path "$output/data" -exec rm -rf {} +
export QT_QPA_PLATFORM=offscreen

start=$(date +%s)
say() { echo "== [$(( $(date +%s) - start )) s] $*" >&2; }
timings="$output/timings.txt"
: > "$timings"
logs="$output/logs"
mkdir -p "$logs"
# Runs one named step with its output in logs/<name>.log, appending
# "name wall_s cpu_s"; on failure prints the log's end and exits.
step() {
  local name="$1"
  shift
  local times
  say "$name"
  if ! times=$( { TIMEFORMAT='%R %U %S'; time "$@" > "$logs/$name.log" 2>&1; } 2>&1 ); then
    echo "benchmark.sh: step '$name' failed; end of $logs/$name.log:" >&2
    tail -n 30 "$logs/$name.log" >&2
    exit 1
  fi
  read -r wall user system <<< "$times"
  printf '%s %.1f %.1f\n' "$name" "$wall" "$(echo "$user + $system" | bc)" >> "$timings"
}
# Sum of the wall (cpu_of: CPU) times (s) of the named steps.
wall_of() {
  awk -v names=" $* " 'index(names, " " $1 " ") { s += $2 } END { printf "%.1f", s }' "$timings"
}
cpu_of() {
  awk -v names=" $* " 'index(names, " " $1 " ") { s += $3 } END { printf "%.1f", s }' "$timings"
}

# 1. Dataset and reference.
if [[ ! -e "$data_dir/scene.txt" ]]; then
  step render "$bin/synthesize_inspection" --preset "$preset" --output_path "$data_dir"
fi
data_dir="$(cd "$data_dir" && pwd)"
if [[ ! -d "$data_dir/reference" || ! -e "$data_dir/database.db" ]]; then
  step build_reference "$root/scripts/build_reference.sh" "$data_dir" --num_threads "$num_threads"
fi
database="$data_dir/database.db"
ls "$data_dir/images/query" | sed 's|^|query/|' > "$output/frames.txt"

# 2. Anchors. The annotated reference frames: the detector's training labels
# and the anchors' location knowledge.
"$root/scripts/reference_labels.sh" "$data_dir/anchor_labels.txt" "$label_stride" \
  > "$output/reference_labels.txt"
say "anchor labels: $(wc -l < "$output/reference_labels.txt") reference frames (every" \
    "$label_stride), $(awk '$2 == 1' "$output/reference_labels.txt" | wc -l) see the insert point"
place_option=()
if [[ "$place_images" == labels ]]; then
  awk '$2 == 1 {print $1}' "$output/reference_labels.txt" > "$output/place_images.txt"
  place_option=(--place_image_list_path "$output/place_images.txt")
fi
if [[ "$anchors_from" == detected ]]; then
  "$root/scripts/reference_labels.sh" "$data_dir/anchor_labels.txt" "$label_stride" \
    --fill "$label_fill" > "$output/training_labels.txt"
  say "training labels: $(wc -l < "$output/training_labels.txt") reference frames (fill" \
      "$label_fill), $(awk '$2 == 1' "$output/training_labels.txt" | wc -l) see the insert point"
  unlabelled_options=()
  if [[ "$unlabelled" == 1 ]]; then
    unlabelled_options=(--unlabelled_image_list_path "$output/frames.txt")
  fi
  step anchor_train "$bin/anchor_detect" train --image_path "$data_dir/images" \
    --annotation_path "$output/training_labels.txt" --output_path "$output/anchor_model.pt" \
    "${unlabelled_options[@]}"
  step anchor_predict "$bin/anchor_detect" predict --image_path "$data_dir/images" \
    --model_path "$output/anchor_model.pt" --image_list_path "$output/frames.txt" \
    --output_path "$output/anchors" --annotation_path "$data_dir/anchor_labels.txt" \
    ${num_anchors:+--AnchorDetector.num_anchors "$num_anchors"}
  anchor_list="$output/anchors/anchors.txt"
else
  awk -v max="${max_label_anchors:-0}" '$1 ~ /^query\// && $2 == 1 && (max == 0 || n++ < max) {print $1}' \
    "$data_dir/anchor_labels.txt" > "$output/anchors.txt"
  anchor_list="$output/anchors.txt"
fi

# 3. Ours.
step anchor_register "$bin/anchor_register" --database_path "$database" \
  --reference_path "$data_dir/reference" --anchor_list_path "$anchor_list" \
  --output_path "$output/augmented" --AnchorRegistration.num_threads "$num_threads" \
  "${place_option[@]}"
step sequential_register "$bin/sequential_register" --database_path "$database" \
  --input_path "$output/augmented" --image_list_path "$output/frames.txt" \
  --output_path "$output/ours" --SequentialRegistration.num_threads "$num_threads"

# 4. The single-image baseline.
step single_image_register "$bin/single_image_register" --database_path "$database" \
  --input_path "$data_dir/reference" --image_list_path "$output/frames.txt" \
  --output_path "$output/single_image"

# 5. Stock colmap.
step baseline_colmap "$root/scripts/baseline_colmap.sh" "$data_dir" "$output/colmap" \
  --num_threads "$num_threads"
cat "$output/colmap/timings.txt" >> "$timings"

# 6. Evaluation.
step evaluate "$bin/evaluate_trajectory" --ground_truth_path "$data_dir/ground_truth" \
  --image_list_path "$output/frames.txt" --alignment none --output_path "$output/report" \
  --estimate_path "$output/ours" --label "Ours" \
  --estimate_path "$output/single_image" --label "Single image" \
  --estimate_path "$output/colmap/image_registrator" --label "COLMAP image_registrator" \
  --estimate_path "$output/colmap/mapper_fix_existing" --label "COLMAP mapper, fixed reference"
cp "$logs/evaluate.log" "$output/report_table_none.log"
step evaluate_sim3 "$bin/evaluate_trajectory" --ground_truth_path "$data_dir/ground_truth" \
  --image_list_path "$output/frames.txt" --alignment sim3 --output_path "$output/report_sim3" \
  --estimate_path "$output/colmap/mapper_query_only" --label "COLMAP mapper, query only (sim3)"

if [[ "$anchors_from" == detected ]]; then
  ours_steps="anchor_predict anchor_register sequential_register"
else
  ours_steps="anchor_register sequential_register"
fi
# The table rows of both evaluations (stdout lines starting with '|'), with
# the wall time of each method appended and every column re-padded.
{
  grep '^|' "$logs/evaluate.log"
  grep '^|' "$logs/evaluate_sim3.log" | tail -n +3
} | awk -v t_ours="$(wall_of $ours_steps) $(cpu_of $ours_steps)" \
        -v t_single="$(wall_of single_image_register) $(cpu_of single_image_register)" \
        -v t_reg="$(wall_of image_registrator) $(cpu_of image_registrator)" \
        -v t_fix="$(wall_of mapper_fix_existing mapper_fix_existing_realign) $(cpu_of mapper_fix_existing mapper_fix_existing_realign)" \
        -v t_query="$(wall_of mapper_query_only) $(cpu_of mapper_query_only)" '
  function trim(s) { gsub(/^ +| +$/, "", s); return s }
  {
    n = split($0, f, "|")
    row = NR
    cols = 0
    for (i = 2; i < n; ++i) cell[row, ++cols] = trim(f[i])
    if (row == 1) extra = "Wall time [s] CPU time [s]"
    else if (row == 2) extra = "- -"
    else {
      name = cell[row, 1]
      extra = "n/a n/a"
      if (name == "Ours") extra = t_ours
      else if (name == "Single image") extra = t_single
      else if (name ~ /image_registrator/) extra = t_reg
      else if (name ~ /fixed reference/) extra = t_fix
      else if (name ~ /query only/) extra = t_query
    }
    # "wall cpu": two columns (the headers split after "[s]").
    if (row == 1) { cell[row, ++cols] = "Wall time [s]"; cell[row, ++cols] = "CPU time [s]" }
    else { split(extra, two, " "); cell[row, ++cols] = two[1]; cell[row, ++cols] = two[2] }
    ncols = cols
    nrows = row
  }
  END {
    for (c = 1; c <= ncols; ++c) {
      w[c] = 3
      for (r = 1; r <= nrows; ++r) if (r != 2 && length(cell[r, c]) > w[c]) w[c] = length(cell[r, c])
    }
    for (r = 1; r <= nrows; ++r) {
      line = "|"
      for (c = 1; c <= ncols; ++c) {
        if (r == 2) {
          dashes = sprintf("%*s", w[c], ""); gsub(/ /, "-", dashes)
          line = line " " (c == 1 ? dashes : substr(dashes, 2) ":") " |"
        } else if (c == 1) {
          line = line " " sprintf("%-*s", w[c], cell[r, c]) " |"
        } else {
          line = line " " sprintf("%*s", w[c], cell[r, c]) " |"
        }
      }
      print line
    }
  }' > "$output/table.md"

total=$(( $(date +%s) - start ))
{
  echo "# Benchmark: preset $preset, anchors $anchors_from, place images $place_images, label fill $label_fill"
  echo
  echo "Dataset: \`$data_dir\`; commit $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$root" diff --quiet HEAD 2>/dev/null || echo ' (with local changes)'); $(date -u '+%Y-%m-%d %H:%M UTC'); $(nproc) cores."
  echo
  echo "$(grep -c . "$output/frames.txt") query frames; errors against the rendered truth, in mm."
  echo "Registered to the reference (no alignment): Ours, Single image and the colmap"
  echo "registrations; the query-only mapper has its own frame and scale (sim3 alignment)."
  echo "Wall and CPU (user + system) time: the method's own steps on this machine (ours: $ours_steps)."
  echo
  cat "$output/table.md"
  echo
  echo "Plots and per-frame errors: [report/report.md](report/report.md) (registered to the"
  echo "reference) and [report_sim3/report.md](report_sim3/report.md) (query-only mapper)."
  echo
  echo "![trajectories](report/trajectory_top.png)"
  echo
  echo "## Timings (wall s, cpu s)"
  echo
  echo '```'
  cat "$timings"
  echo "total wall $total s"
  echo '```'
} > "$output/benchmark.md"

echo
cat "$output/table.md"
echo
say "done in $total s: $output/benchmark.md (plots: $output/report/, $output/report_sim3/)"
