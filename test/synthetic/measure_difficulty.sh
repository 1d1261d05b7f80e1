#!/usr/bin/env bash
# Measures how hard a synthesize_inspection dataset is, with stock colmap
# only, after scripts/build_reference.sh (docs/benchmark.md, "Scene generator
# and reference model"):
#   1. single-image localization: colmap image_registrator of every query
#      frame into DATA_DIR/reference (scripts/baseline_colmap.sh (b): PnP on
#      the reference points only, no new points, so each frame on its own);
#   2. on-the-fly SfM: colmap mapper on the query frames alone
#      (scripts/baseline_colmap.sh (a));
#   3. inspection_metrics: reference registration and error, consecutive
#      query pairs with >= 50 verified matches, the share of query frames
#      unregistered or more than 5 mm wrong in (1), the largest model of (2).
# Writes DATA_DIR/difficulty/{image_registrator,mapper_query_only,query_sparse,metrics.txt,timings.txt}.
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

out="$data_dir/difficulty"
rm -rf "$out"
# (1) and (2): the stock-colmap baselines of the benchmark.
"$root/scripts/baseline_colmap.sh" "$data_dir" "$out" --only a,b --keep_work 1 \
  --num_threads "$num_threads" ||
  echo "measure_difficulty.sh: a baseline built no model (counted as nothing registered)" >&2
mkdir -p "$out/query_sparse"
cp -r "$out/work/sparse_query/." "$out/query_sparse/" 2>/dev/null || true
rm -rf "$out/work"

# (3)
"$metrics" --data_dir "$data_dir" --registered_path "$out/image_registrator" \
  --query_models_path "$out/query_sparse" --check_matches "$check_matches" | tee "$out/metrics.txt"
