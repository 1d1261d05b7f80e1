# colmap 3.8 steps that build_reference.sh and localize_images.sh share;
# sourced, with $colmap_bin set by the caller.

# retrieve_pairs DATABASE TREE REFERENCE_LIST QUERY_LIST NUM_IMAGES RETRIEVAL PAIRS
# ranks the reference images for each query image with vocab_tree_retriever
# (its output kept in RETRIEVAL, which sequential_register reads) and writes
# the NUM_IMAGES best of each as "query reference" lines (matches_importer's
# pairs) into PAIRS.
retrieve_pairs() {
  "$colmap_bin" vocab_tree_retriever --database_path "$1" --vocab_tree_path "$2" \
    --database_image_list_path "$3" --query_image_list_path "$4" --num_images "$5" > "$6" ||
    return
  # "Querying for image query/000001.png [2/80] in 0.01s" then
  # "  image_id=3, image_name=db1/..., score=...".
  awk '/^Querying for image /{query=$4} /image_name=/{sub(/.*image_name=/, ""); sub(/,.*/, ""); print query, $0}' \
    "$6" > "$7"
}

# largest_model SPARSE_DIR prints "COUNT FOLDER" for the model of SPARSE_DIR
# (a mapper's output) with the most registered images; "-1 " if there is none.
largest_model() {
  local best="" best_count=-1 model count
  for model in "$1"/*/; do
    [[ -f "$model/images.bin" ]] || continue
    count=$("$colmap_bin" model_analyzer --path "$model" 2>&1 | sed -n 's/.*Registered images: *//p')
    if [[ -n "$count" && "$count" -gt "$best_count" ]]; then best_count=$count; best=$model; fi
  done
  echo "$best_count $best"
}
