#!/usr/bin/env bash
# Makes the REF_DIR that localize_images.sh --reference_dir and
# batch_localize.sh take (docs/batch.md) from a synthesize_inspection dataset
# that scripts/build_reference.sh has built: built once, then read by every
# video localized against it.
#
#   1. reference/, database.db, feature_extractor_options.txt from DATA_DIR,
#      vocab_tree.bin from DATA_DIR/build_reference_work.
#   2. anchor_labels.txt: the labels of every --label_stride-th reference
#      frame (scripts/reference_labels.sh; 10 gives the paper's tenth), as a
#      user would annotate them; place_images.txt: those labelled 1.
#   3. anchor_model.pt: anchor_detect train on those labels
#      (--AnchorDetector.* options passed on).
# Written in REF_DIR.tmp-PID, renamed into place when complete. For a user's
# own images, a localize_images.sh --anchors detected output is a REF_DIR.
#
# Usage: scripts/make_reference_dir.sh DATA_DIR REF_DIR [--label_stride 10]
#          [--num_threads 2] [--AnchorDetector.<option> V ...]
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
fail() { echo "make_reference_dir.sh: $*" >&2; exit 1; }
if [[ $# -lt 1 || "$1" == "-h" || "$1" == "--help" ]]; then usage; exit 0; fi
[[ $# -ge 2 ]] || fail "DATA_DIR and REF_DIR are required (see -h)"
data_dir="$1"
ref_dir="$2"
shift 2
label_stride=10
num_threads=2
detector_options=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --label_stride) label_stride="$2"; shift 2 ;;
    --num_threads) num_threads="$2"; shift 2 ;;
    --AnchorDetector.*) detector_options+=("$1" "$2"); shift 2 ;;
    *) fail "unknown option $1 (see -h)" ;;
  esac
done
for file in reference/images.bin database.db build_reference_work/vocab_tree.bin \
            anchor_labels.txt feature_extractor_options.txt; do
  [[ -f "$data_dir/$file" ]] ||
    fail "$data_dir has no $file: is it a synthesize_inspection dataset built by scripts/build_reference.sh?"
done
[[ ! -e "$ref_dir" ]] || fail "$ref_dir exists; remove it first"
[[ -d "$(dirname "$ref_dir")" ]] || fail "the folder of $ref_dir does not exist"
scripts="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bin_dir="${ANCHORLOC_BIN:-$scripts/../build/commands}"
if [[ -z "${ANCHORLOC_BIN:-}" && ! -x "$bin_dir/anchor_detect" ]] &&
   command -v anchor_detect > /dev/null; then
  bin_dir="$(dirname "$(command -v anchor_detect)")"
fi
[[ -x "$bin_dir/anchor_detect" ]] || fail "$bin_dir/anchor_detect not found (build first, or set ANCHORLOC_BIN)"

final="$(cd "$(dirname "$ref_dir")" && pwd)/$(basename "$ref_dir")"
work="$final.tmp-$$"
rm -rf "$work"
mkdir -p "$work"
cp -r "$data_dir/reference" "$work/reference"
cp "$data_dir/database.db" "$data_dir/feature_extractor_options.txt" "$work/"
cp "$data_dir/build_reference_work/vocab_tree.bin" "$work/"
bash "$scripts/reference_labels.sh" "$data_dir/anchor_labels.txt" "$label_stride" \
  > "$work/anchor_labels.txt"
awk '$2 == 1 { print $1 }' "$work/anchor_labels.txt" > "$work/place_images.txt"
[[ -s "$work/place_images.txt" ]] ||
  fail "no reference frame of every ${label_stride}th is labelled 1 in $data_dir/anchor_labels.txt"
if [[ " ${detector_options[*]} " != *" --AnchorDetector.num_threads "* ]]; then
  detector_options+=(--AnchorDetector.num_threads "$num_threads")
fi
if ! "$bin_dir/anchor_detect" train --image_path "$data_dir/images" \
       --annotation_path "$work/anchor_labels.txt" --output_path "$work/anchor_model.pt" \
       "${detector_options[@]}" \
       > "$work/anchor_train.log" 2>&1; then
  tail -n 15 "$work/anchor_train.log" >&2
  fail "anchor_detect train failed (log: $work/anchor_train.log)"
fi
mv "$work" "$final"
echo "make_reference_dir.sh: wrote $final ($(wc -l < "$final/anchor_labels.txt") frames labelled, $(wc -l < "$final/place_images.txt") place images)" >&2
