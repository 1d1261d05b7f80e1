#!/usr/bin/env bash
# Benchmarks anchor_detect on a synthesize_inspection dataset as the paper
# uses it (issue 7): train on labels for about 10% of the reference frames,
# score every query frame, keep 32 anchors, compare with the generator's labels.
#
# Usage: scripts/benchmark_anchors.sh DATA_DIR OUT_DIR [--build_dir DIR]
#          [--stride N] [--fill 0|1] [--unlabelled 0|1] [--num_anchors K] [--threads T]
#          [-- TRAIN_OPTIONS...]
#   DATA_DIR  a synthesize_inspection output: images/{db1,db2,query}/, anchor_labels.txt
#             (only read).
#   OUT_DIR   created (must not exist or be empty): train_labels.txt, query_list.txt,
#             model.pt, anchors/ (scores.csv, anchors.txt), train.log, predict.log,
#             summary.txt.
#   --build_dir  folder holding commands/anchor_detect (default: <repo>/build).
#   --stride     training labels: the db1 and db2 frames whose number is a multiple
#                of N (default 10: 000000, 000010, ... = 10% of each reference pass).
#   --fill       1 (default): the frames between two annotated frames of a pass with
#                the same label train with that label too (scripts/reference_labels.sh
#                --fill 1: from the annotated labels alone); 0: the annotated frames only.
#   --unlabelled 1 (default): train with the query frames as unlabelled frames
#                (positive-unlabelled training, --unlabelled_image_list_path; their
#                labels are not read); 0: the labelled reference frames only.
#   --num_anchors  anchors kept by predict (default 32, the paper's).
#   --threads    --AnchorDetector.num_threads for train and predict (default 0 = all).
#   TRAIN_OPTIONS are passed to `anchor_detect train` (e.g. --AnchorDetector.epochs 20).
#
# The query labels are used only to score the result, never for training or
# for choosing the model. Timing: wall and CPU (user + system) of each command,
# the load average before and after, and the CPU other processes used meanwhile
# (from /proc/stat), since a shared machine inflates wall times.
# Targets (issue 7): precision >= 0.95, training < 600 s, scoring >= 50 frames/s.
# Exit status: 0 if the commands ran (whether or not the targets are met).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="$root/build"
stride=10
fill=1
unlabelled=1
num_anchors=32
threads=0
positional=()
train_options=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build_dir) build_dir="$2"; shift 2 ;;
    --stride) stride="$2"; shift 2 ;;
    --fill) fill="$2"; shift 2 ;;
    --unlabelled) unlabelled="$2"; shift 2 ;;
    --num_anchors) num_anchors="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --) shift; train_options=("$@"); break ;;
    -h|--help) sed -n '2,32p' "$0"; exit 0 ;;
    -*) echo "benchmark_anchors.sh: unknown option $1" >&2; exit 2 ;;
    *) positional+=("$1"); shift ;;
  esac
done
if [[ ${#positional[@]} -ne 2 ]]; then
  echo "usage: benchmark_anchors.sh DATA_DIR OUT_DIR [options] [-- TRAIN_OPTIONS...] (-h)" >&2
  exit 2
fi
case "$unlabelled" in 0|1) ;; *) echo "benchmark_anchors.sh: --unlabelled 0|1" >&2; exit 2 ;; esac
data_dir="$(cd "${positional[0]}" && pwd)"
out_dir="${positional[1]}"
tool="$build_dir/commands/anchor_detect"
labels="$data_dir/anchor_labels.txt"
[[ -x "$tool" ]] || { echo "benchmark_anchors.sh: $tool missing (build anchor_detect)" >&2; exit 1; }
[[ -f "$labels" ]] || { echo "benchmark_anchors.sh: $labels missing" >&2; exit 1; }
[[ -d "$data_dir/images/query" ]] || { echo "benchmark_anchors.sh: $data_dir/images/query missing" >&2; exit 1; }
if [[ -e "$out_dir" && -n "$(ls -A "$out_dir")" ]]; then
  echo "benchmark_anchors.sh: $out_dir exists and is not empty" >&2
  exit 1
fi
mkdir -p "$out_dir"
out_dir="$(cd "$out_dir" && pwd)"
summary="$out_dir/summary.txt"
: > "$summary"
say() { echo "$*" | tee -a "$summary"; }

# Training labels: db1/db2 frames numbered 0, N, 2N, ... (and with --fill 1
# the frames between two of them with the same label).
"$root/scripts/reference_labels.sh" "$labels" "$stride" --fill "$fill" > "$out_dir/train_labels.txt"
num_annotated=$("$root/scripts/reference_labels.sh" "$labels" "$stride" | wc -l)
# Query frames: every PNG of images/query, in name order (independent of the labels).
(cd "$data_dir/images" && ls query | grep '\.png$' | LC_ALL=C sort | sed 's|^|query/|') \
  > "$out_dir/query_list.txt"
num_train=$(wc -l < "$out_dir/train_labels.txt")
num_train_anchors=$(awk '$2 == 1' "$out_dir/train_labels.txt" | wc -l)
num_reference=$(awk '$1 ~ /^db[12]\//' "$labels" | wc -l)
num_query=$(wc -l < "$out_dir/query_list.txt")

# CPU jiffies busy on the whole machine (user+nice+system+irq+softirq+steal).
busy_jiffies() { awk '/^cpu / { print $2 + $3 + $4 + $7 + $8 + $9 }' /proc/stat; }
ticks=$(getconf CLK_TCK)
# Runs a command under /usr/bin/time; sets wall, cpu (user+sys, s), others (CPU s
# other processes used meanwhile) and load_before / load_after.
timed() {
  local log="$1"; shift
  local times; times="$(mktemp)"
  load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
  local busy_before; busy_before=$(busy_jiffies)
  /usr/bin/time -f '%e %U %S' -o "$times" "$@" > "$log" 2>&1 || {
    echo "benchmark_anchors.sh: command failed, see $log" >&2; tail -5 "$log" >&2; exit 1; }
  local busy_after; busy_after=$(busy_jiffies)
  load_after="$(cut -d' ' -f1-3 /proc/loadavg)"
  read -r wall user sys < <(tail -1 "$times")
  rm -f "$times"
  cpu=$(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.1f", u + s }')
  others=$(awk -v b="$busy_before" -v a="$busy_after" -v t="$ticks" -v c="$cpu" \
    'BEGIN { o = (a - b) / t - c; printf "%.1f", (o < 0 ? 0 : o) }')
}

say "dataset $data_dir; commit $(git -C "$root" rev-parse --short HEAD)$(git -C "$root" diff --quiet HEAD -- lib/anchors lib/exe/anchor_detect.cc || echo ' (+ local changes in lib/anchors or lib/exe/anchor_detect.cc)'); $(nproc) cores"
say "training labels: $num_train frames ($num_train_anchors see the insert point) of $num_reference reference frames (db1/db2 frames numbered 0 mod $stride: $num_annotated annotated; fill $fill)"
if [[ "$unlabelled" == 1 ]]; then
  train_options=(--unlabelled_image_list_path "$out_dir/query_list.txt" "${train_options[@]}")
fi
say "train options: --AnchorDetector.num_threads $threads ${train_options[*]:-}"

timed "$out_dir/train.log" "$tool" train --image_path "$data_dir/images" \
  --annotation_path "$out_dir/train_labels.txt" --output_path "$out_dir/model.pt" \
  --AnchorDetector.num_threads "$threads" "${train_options[@]}"
train_wall=$wall; train_cpu=$cpu
say "train:   wall $train_wall s, CPU $train_cpu s; load $load_before -> $load_after; other processes used $others CPU s meanwhile ($(awk -v o="$others" -v w="$wall" 'BEGIN { printf "%.2f", o / w }') cores)"
grep -E '^(averaged|trained on)' "$out_dir/train.log" | sed 's/^/         /' | tee -a "$summary"

timed "$out_dir/predict.log" "$tool" predict --image_path "$data_dir/images" \
  --model_path "$out_dir/model.pt" --image_list_path "$out_dir/query_list.txt" \
  --output_path "$out_dir/anchors" --AnchorDetector.num_anchors "$num_anchors" \
  --AnchorDetector.num_threads "$threads"
rate=$(awk -v n="$num_query" -v w="$wall" 'BEGIN { printf "%.1f", n / w }')
cpu_rate=$(awk -v n="$num_query" -v c="$cpu" 'BEGIN { printf "%.1f", n / c }')
say "predict: $num_query frames, wall $wall s ($rate frames/s, model load included), CPU $cpu s ($cpu_rate frames per CPU s); load $load_before -> $load_after; other processes used $others CPU s meanwhile"
grep -E '^scored' "$out_dir/predict.log" | sed 's/^/         /' | tee -a "$summary"

# Precision of the anchors and recall / R-precision against the query labels.
awk -v k="$num_anchors" '
  FNR == 1 { file++ }
  file == 1 { if ($1 ~ /^query\// && NF >= 2) { label[$1] = $2; if ($2 == 1) positives++ } next }
  file == 2 { if (NF) { anchors++; if (label[$1] == 1) hits++; if (!($1 in label)) unlabelled++ } next }
  file == 3 && FNR > 1 { split($0, f, ","); n++; name[n] = f[1]; score[n] = f[2] + 0 }
  END {
    # R-precision: precision of the best `positives` scores (= recall at that cut).
    for (i = 1; i <= n; i++) order[i] = i
    for (i = 2; i <= n; i++) { j = i; while (j > 1 && score[order[j]] > score[order[j-1]]) {
      t = order[j]; order[j] = order[j-1]; order[j-1] = t; j-- } }
    r = 0; for (i = 1; i <= positives && i <= n; i++) if (label[name[order[i]]] == 1) r++
    printf "precision of the %d anchors: %d/%d = %.3f (%d unlabelled)\n", anchors, hits, anchors, \
      anchors ? hits / anchors : 0, unlabelled
    printf "recall in the top %d: %d/%d = %.3f (at most %.3f); R-precision (top %d): %.3f\n", \
      anchors, hits, positives, positives ? hits / positives : 0, \
      positives ? (anchors < positives ? anchors : positives) / positives : 0, positives, \
      positives ? r / positives : 0
  }' "$labels" "$out_dir/anchors/anchors.txt" "$out_dir/anchors/scores.csv" | tee -a "$summary"
say "targets: precision >= 0.95, training < 600 s, scoring >= 50 frames/s"
