#!/usr/bin/env bash
# Recall of video_register's retrieval in process (a vocabulary tree trained
# on the reference images' own descriptors, tf-idf; features/
# visual_vocabulary.h) against colmap's vocab_tree_retriever, on the same
# database and the same frames, judged by the ground truth: a reference
# image is relevant to a frame if its centre lies within --radius_steps
# median reference steps of the frame's true centre, its axis within 30
# degrees.
#
#   scripts/benchmark_retrieval.sh DATA_DIR [--output_path DIR] [--num_images N]
#       [--radius_steps S] [--build_dir DIR]
#     DATA_DIR from scripts/build_reference.sh: database.db (reference and
#     query/ features by colmap), ground_truth/, build_reference_work/
#     vocab_tree.bin.
#   scripts/benchmark_retrieval.sh --database_path DB --ground_truth_path GT
#       --reference_list_path R --query_list_path Q [--vocab_tree_path T] ...
#     Any data (a real sequence): without T, colmap vocab_tree_builder builds
#     one on DB (1024 words).
# Defaults: --num_images 20, --radius_steps 10, --output_path
# ./benchmark_retrieval, build/. The inputs are only read.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
if [[ $# -lt 1 || "$1" == "-h" || "$1" == "--help" ]]; then usage; exit 0; fi
database="" truth="" reference_list="" query_list="" tree=""
output="$PWD/benchmark_retrieval"
num_images=20
radius_steps=10
build_dir="$root/build"
if [[ "$1" != --* ]]; then
  [[ -d "$1" ]] || { echo "benchmark_retrieval.sh: DATA_DIR '$1' is not a folder (see -h)" >&2; exit 1; }
  data="$(cd "$1" && pwd)"
  shift
  database="$data/database.db"
  truth="$data/ground_truth"
  tree="$data/build_reference_work/vocab_tree.bin"
fi
while [[ $# -gt 0 ]]; do
  case "$1" in
    --database_path) database="$2"; shift 2 ;;
    --ground_truth_path) truth="$2"; shift 2 ;;
    --reference_list_path) reference_list="$2"; shift 2 ;;
    --query_list_path) query_list="$2"; shift 2 ;;
    --vocab_tree_path) tree="$2"; shift 2 ;;
    --output_path) output="$2"; shift 2 ;;
    --num_images) num_images="$2"; shift 2 ;;
    --radius_steps) radius_steps="$2"; shift 2 ;;
    --build_dir) build_dir="$(cd "$2" && pwd)"; shift 2 ;;
    *) echo "benchmark_retrieval.sh: unknown option $1 (see -h)" >&2; exit 2 ;;
  esac
done
[[ -f "$database" && -e "$truth" ]] ||
  { echo "benchmark_retrieval.sh: give DATA_DIR or --database_path and --ground_truth_path" >&2; exit 1; }
colmap_bin="${COLMAP:-colmap}"
export QT_QPA_PLATFORM=offscreen
mkdir -p "$output"
output="$(cd "$output" && pwd)"
log="$output/log.txt"
: > "$log"
# Lists from the database's names if not given: query/ frames and the rest.
if [[ -z "$query_list" ]]; then
  query_list="$output/query_images.txt"
  sqlite3 "$database" "select name from images where name like 'query/%' order by name" > "$query_list"
fi
if [[ -z "$reference_list" ]]; then
  reference_list="$output/reference_images.txt"
  sqlite3 "$database" "select name from images where name not like 'query/%' order by name" \
    > "$reference_list"
fi
# colmap's vocab_tree_retriever writes nothing but reads the database; a copy
# keeps the input untouched even so.
cp "$database" "$output/database.db"
if [[ -z "$tree" ]]; then
  tree="$output/vocab_tree.bin"
  "$colmap_bin" vocab_tree_builder --database_path "$output/database.db" \
    --vocab_tree_path "$tree" --num_visual_words 1024 >> "$log" 2>&1
fi
start=$(date +%s.%N)
"$colmap_bin" vocab_tree_retriever --database_path "$output/database.db" --vocab_tree_path "$tree" \
  --database_image_list_path "$reference_list" --query_image_list_path "$query_list" \
  --num_images "$num_images" > "$output/colmap_retrieval.txt" 2>> "$log"
end=$(date +%s.%N)
"$build_dir/test/features/features_retrieval_recall" "$output/database.db" "$truth" "$query_list" \
  "$output/colmap_retrieval.txt" "$num_images" "$radius_steps" > "$output/recall.txt"
value() { awk -v k="$1" '$1 == k { print $2 }' "$output/recall.txt"; }
{
  echo "# Retrieval recall: $database"
  echo
  echo "$(value queries) query frames, $(value answerable) of them with a relevant reference image"
  echo "(within $radius_steps median steps = $(value radius) model units, 30 degrees), over which the"
  echo "first $num_images reference images of each are scored."
  echo
  echo "| method | recall@$num_images | first relevant | relevant among them |"
  echo "| --- | ---: | ---: | ---: |"
  printf '| ours (%s words, trained in %.1f s, indexed in %.1f s, %.1f ms a frame) | %.3f | %.3f | %.2f |\n' \
    "$(value words)" "$(value train_s)" "$(value index_s)" "$(value query_ms)" \
    "$(value ours_recall)" "$(value ours_top1)" "$(value ours_relevant)"
  printf '| colmap vocab_tree_retriever (%.1f s in all) | %.3f | %.3f | %.2f |\n' \
    "$(echo "$end - $start" | bc)" "$(value colmap_recall)" "$(value colmap_top1)" \
    "$(value colmap_relevant)"
} > "$output/benchmark_retrieval.md"
cat "$output/benchmark_retrieval.md"
