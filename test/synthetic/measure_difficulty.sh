#!/usr/bin/env bash
# Measures how hard a synthesize_inspection dataset is, with stock colmap
# only, after scripts/build_reference.sh (docs/benchmark.md, "Scene generator
# and reference model"):
#   1. single-image localization: colmap image_registrator of every query
#      frame into DATA_DIR/reference, each frame on its own: on a copy of
#      database.db without query-query matches, so no query frame borrows
#      another's observations; no new points are triangulated;
#   2. on-the-fly SfM: colmap mapper on the query frames alone;
#   3. inspection_metrics: reference registration and error, consecutive
#      query pairs with >= 50 verified matches, the share of query frames
#      unregistered or more than 5 mm wrong in (1), the largest model of (2).
# Writes DATA_DIR/difficulty/{registered,query_sparse,metrics.txt,timings.txt}.
#
# Usage: test/synthetic/measure_difficulty.sh DATA_DIR
#          [--metrics BUILD/test/synthetic/inspection_metrics] [--num_threads N]
#          [--check_matches 1]
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
if [[ $# -lt 1 || "$1" == "-h" || "$1" == "--help" ]]; then
  sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'
  exit 0
fi
data_dir="$(cd "$1" && pwd)"
shift
metrics="$root/build/test/synthetic/inspection_metrics"
num_threads=2
check_matches=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --metrics) metrics="$2"; shift 2 ;;
    --num_threads) num_threads="$2"; shift 2 ;;
    --check_matches) check_matches="$2"; shift 2 ;;
    *) echo "measure_difficulty.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for required in reference database.db ground_truth; do
  [[ -e "$data_dir/$required" ]] || { echo "measure_difficulty.sh: $data_dir/$required missing (run scripts/build_reference.sh first)" >&2; exit 1; }
done
[[ -x "$metrics" ]] || { echo "measure_difficulty.sh: no inspection_metrics at $metrics (--metrics)" >&2; exit 1; }

export QT_QPA_PLATFORM=offscreen
out="$data_dir/difficulty"
rm -rf "$out"
mkdir -p "$out/registered" "$out/query_sparse"
log="$out/colmap.log"
timings="$out/timings.txt"
: > "$timings"
step() {
  local name="$1"
  shift
  local times
  if ! times=$( { TIMEFORMAT='%R %U %S'; time "$@" >> "$log" 2>&1; } 2>&1 ); then
    echo "measure_difficulty.sh: step '$name' failed; end of $log:" >&2
    tail -n 30 "$log" >&2
    exit 1
  fi
  read -r wall user system <<< "$times"
  printf '%s %.1f %.1f\n' "$name" "$wall" "$(echo "$user + $system" | bc)" >> "$timings"
  echo "measure_difficulty.sh: $name done ($wall s)" >&2
}

# (1) Pair ids are image_id1 * 2147483647 + image_id2 (colmap 3.8).
cp "$data_dir/database.db" "$out/single_image.db"
sqlite3 "$out/single_image.db" "
  CREATE TEMP TABLE query_ids AS SELECT image_id FROM images WHERE name LIKE 'query/%';
  DELETE FROM matches WHERE pair_id / 2147483647 IN query_ids AND pair_id % 2147483647 IN query_ids;
  DELETE FROM two_view_geometries
    WHERE pair_id / 2147483647 IN query_ids AND pair_id % 2147483647 IN query_ids;"
step image_registrator colmap image_registrator --database_path "$out/single_image.db" \
  --input_path "$data_dir/reference" --output_path "$out/registered" \
  --Mapper.num_threads "$num_threads" --Mapper.ba_refine_focal_length 0 \
  --Mapper.ba_refine_extra_params 0
rm -f "$out/single_image.db"

# (2) The query alone, with its sequential matches.
(cd "$data_dir/images" && ls query/*.png) > "$out/query_images.txt"
step query_mapper colmap mapper --database_path "$data_dir/database.db" \
  --image_path "$data_dir/images" --image_list_path "$out/query_images.txt" \
  --output_path "$out/query_sparse" --Mapper.num_threads "$num_threads" \
  --Mapper.ba_refine_focal_length 0 --Mapper.ba_refine_extra_params 0

# (3)
"$metrics" --data_dir "$data_dir" --registered_path "$out/registered" \
  --query_models_path "$out/query_sparse" --check_matches "$check_matches" | tee "$out/metrics.txt"
