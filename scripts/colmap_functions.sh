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

# merge_models SPARSE_DIR OUT_DIR LOG RESULT joins the models of SPARSE_DIR (a
# mapper's output) that share registered images into one, with colmap's
# model_merger (a similarity from the common images, tracks joined where
# unambiguous): starting from the largest, each other model is tried in
# turn, passes repeating until none joins. Writes the model to OUT_DIR,
# colmap's output to LOG, and "COUNT MERGED" (registered images, how many
# models were joined into the largest) to RESULT; "-1 0" if SPARSE_DIR has
# no model. Models that share no image (or whose common images disagree)
# stay out.
merge_models() {
  local sparse="$1" out="$2" log="$3" result="$4" model count merged=0 joined
  local -a rest=()
  read -r count model <<< "$(largest_model "$sparse")"
  if [[ -z "$model" ]]; then echo "-1 0" > "$result"; return; fi
  rm -rf "$out" "$out.try"
  cp -r "$model" "$out"
  for other in "$sparse"/*/; do
    if [[ -f "$other/images.bin" && "${other%/}" != "${model%/}" ]]; then rest+=("$other"); fi
  done
  joined=1
  while (( joined > 0 && ${#rest[@]} > 0 )); do
    joined=0
    local -a left=()
    for other in "${rest[@]}"; do
      mkdir -p "$out.try"
      # model_merger writes its first input and exits 0 when the merge fails.
      if "$colmap_bin" model_merger --input_path1 "$out" --input_path2 "$other" \
           --output_path "$out.try" > "$out.try.log" 2>&1 &&
         grep -q '=> Merge succeeded' "$out.try.log"; then
        rm -rf "$out"
        mv "$out.try" "$out"
        merged=$((merged + 1))
        joined=1
      else
        rm -rf "$out.try"
        left+=("$other")
      fi
      cat "$out.try.log" >> "$log"
      rm -f "$out.try.log"
    done
    rest=("${left[@]+"${left[@]}"}")
  done
  count=$("$colmap_bin" model_analyzer --path "$out" 2>&1 | sed -n 's/.*Registered images: *//p')
  echo "$count $merged" > "$result"
}
