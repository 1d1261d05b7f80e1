#!/usr/bin/env bash
# The stock-colmap baselines of the benchmark (colmap 3.8, CPU only), on a
# synthesize_inspection dataset after scripts/build_reference.sh:
#
#   (a) mapper_query_only: `colmap mapper` on the query frames alone
#       (--image_list_path), the paper's on-the-fly SfM; the model with the
#       most registered images is kept. Its scale and frame are arbitrary:
#       evaluate it with `evaluate_trajectory --alignment sim3`.
#   (b) image_registrator: `colmap image_registrator` into the reference.
#       colmap 3.8 loads every database image connected by verified matches
#       into the model (Reconstruction::Load) and tries each unregistered one
#       (PnP on the reference points, pose refinement; no triangulation, no
#       bundle adjustment), so the query frames need not be in the input
#       model. Reference images the mapper left out are tried as well.
#   (c) mapper_fix_existing: `colmap mapper --input_path REF
#       --Mapper.fix_existing_images 1`: incremental SfM continued from the
#       reference with its poses fixed (its points may move); the query frames
#       register and triangulate new points. No --image_list_path: colmap
#       needs the reference images in its database cache too. colmap 3.8
#       normalizes the model after every global bundle adjustment (a
#       similarity: centroid to the origin, extent to 10) even with fixed
#       images, so the result is mapped back into the reference frame by
#       model_aligner on the reference images' input camera centres (exact up
#       to rounding: their poses were held fixed before each normalization).
#
# The matches are the database's (build_reference.sh: sequential matching,
# overlap in name order, and each query frame with its retrieved reference
# images). Each step works on OUT_DIR/work/database.db, a copy: DATA_DIR is
# never modified. Intrinsics stay at the calibration (as for the reference).
# Result: OUT_DIR/{mapper_query_only,image_registrator,mapper_fix_existing}/
# (COLMAP binary models; an empty text model if a step registered nothing),
# OUT_DIR/timings.txt ("name wall_s cpu_s" a line), OUT_DIR/colmap.log.
#
# Usage: scripts/baseline_colmap.sh DATA_DIR OUT_DIR [--num_threads N]
#          [--only a,b,c] [--keep_work 1] [--query_image_list_path FILE]
# (default 2 threads, all three baselines; the database copy is removed; the
# query frames are DATA_DIR/images/query/*.png unless FILE lists them, one
# name relative to DATA_DIR/images a line.)
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
if [[ $# -lt 2 || "$1" == "-h" || "$1" == "--help" ]]; then usage; exit 0; fi
data_dir="$(cd "$1" && pwd)"
mkdir -p "$2"
out_dir="$(cd "$2" && pwd)"
shift 2
num_threads=2
only="a,b,c"
keep_work=0
query_list=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --num_threads) num_threads="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    --keep_work) keep_work="$2"; shift 2 ;;
    --query_image_list_path) query_list="$(cd "$(dirname "$2")" && pwd)/$(basename "$2")"; shift 2 ;;
    *) echo "baseline_colmap.sh: unknown option $1 (see -h)" >&2; exit 2 ;;
  esac
done
query_required=images/query
if [[ -n "$query_list" ]]; then query_required=""; fi
for required in database.db reference $query_required; do
  if [[ ! -e "$data_dir/$required" ]]; then
    echo "baseline_colmap.sh: $data_dir/$required is missing (run scripts/build_reference.sh first)" >&2
    exit 1
  fi
done
if [[ "$out_dir" == "$data_dir" ]]; then
  echo "baseline_colmap.sh: OUT_DIR must differ from DATA_DIR" >&2
  exit 2
fi

export QT_QPA_PLATFORM=offscreen
colmap_bin="${COLMAP:-colmap}"
work="$out_dir/work"
rm -rf "$work"
mkdir -p "$work"
log="$out_dir/colmap.log"
: > "$log"
timings="$out_dir/timings.txt"
touch "$timings"

# Runs one named step and records "name wall_s cpu_s" (cpu: user + system of
# the step's processes); on failure prints the end of the log and returns 1.
step() {
  local name="$1"
  shift
  local times
  echo "== $name: $*" >> "$log"
  if ! times=$( { TIMEFORMAT='%R %U %S'; time "$@" >> "$log" 2>&1; } 2>&1 ); then
    echo "baseline_colmap.sh: step '$name' failed; end of $log:" >&2
    tail -n 20 "$log" >&2
    return 1
  fi
  read -r wall user system <<< "$times"
  # A rerun of one step replaces its line.
  sed -i "/^$name /d" "$timings"
  printf '%s %.1f %.1f\n' "$name" "$wall" "$(echo "$user + $system" | bc)" >> "$timings"
  echo "baseline_colmap.sh: $name done ($wall s)" >&2
}

# Writes an empty COLMAP text model (nothing registered) into $1.
empty_model() {
  mkdir -p "$1"
  : > "$1/cameras.txt"
  : > "$1/images.txt"
  : > "$1/points3D.txt"
}

# Registered images of a model folder (0 if colmap cannot read it).
num_registered() {
  "$colmap_bin" model_analyzer --path "$1" 2>&1 | sed -n 's/.*Registered images: *//p' | head -1
}

if [[ -n "$query_list" ]]; then
  if [[ ! -s "$query_list" ]]; then
    echo "baseline_colmap.sh: $query_list is missing or empty" >&2
    exit 1
  fi
  cp "$query_list" "$work/query_images.txt"
else
  (cd "$data_dir/images" && ls query/*.png) > "$work/query_images.txt"
fi
database="$work/database.db"
cp "$data_dir/database.db" "$database"
# Intrinsics at the calibration, as build_reference.sh's mapper keeps them.
mapper_options=(--Mapper.num_threads "$num_threads" --Mapper.ba_refine_focal_length 0
                --Mapper.ba_refine_extra_params 0)
status=0

if [[ ",$only," == *",a,"* ]]; then
  rm -rf "$out_dir/mapper_query_only" "$work/sparse_query"
  mkdir -p "$work/sparse_query"
  if step mapper_query_only "$colmap_bin" mapper --database_path "$database" \
      --image_path "$data_dir/images" --image_list_path "$work/query_images.txt" \
      --output_path "$work/sparse_query" "${mapper_options[@]}"; then
    best_model=""
    best_count=-1
    for model in "$work"/sparse_query/*/; do
      [[ -f "$model/images.bin" ]] || continue
      count=$(num_registered "$model")
      if [[ -n "$count" && "$count" -gt "$best_count" ]]; then best_count=$count; best_model=$model; fi
    done
    if [[ -n "$best_model" ]]; then
      cp -r "$best_model" "$out_dir/mapper_query_only"
      echo "baseline_colmap.sh: mapper_query_only: largest of $(ls -d "$work"/sparse_query/*/ | wc -l) models, $best_count images" >&2
    else
      empty_model "$out_dir/mapper_query_only"
    fi
  else
    # colmap's mapper exits non-zero when it builds no model at all.
    empty_model "$out_dir/mapper_query_only"
    status=1
  fi
fi

if [[ ",$only," == *",b,"* ]]; then
  rm -rf "$out_dir/image_registrator"
  mkdir -p "$out_dir/image_registrator"
  step image_registrator "$colmap_bin" image_registrator --database_path "$database" \
    --input_path "$data_dir/reference" --output_path "$out_dir/image_registrator" \
    "${mapper_options[@]}" || { empty_model "$out_dir/image_registrator"; status=1; }
fi

# Camera centres C = -R^T t of every image of a COLMAP images.txt ($1) as
# "name x y z" lines (the model_aligner --ref_images_path format).
camera_centres() {
  awk 'BEGIN { data = 0 }
    /^#/ { next }
    {
      if (data % 2 == 0) {
        w = $2; x = $3; y = $4; z = $5; tx = $6; ty = $7; tz = $8
        cx = -((1 - 2*(y*y + z*z)) * tx + (2*(x*y + w*z)) * ty + (2*(x*z - w*y)) * tz)
        cy = -((2*(x*y - w*z)) * tx + (1 - 2*(x*x + z*z)) * ty + (2*(y*z + w*x)) * tz)
        cz = -((2*(x*z + w*y)) * tx + (2*(y*z - w*x)) * ty + (1 - 2*(x*x + y*y)) * tz)
        printf "%s %.12g %.12g %.12g\n", $10, cx, cy, cz
      }
      data++
    }' "$1"
}

if [[ ",$only," == *",c,"* ]]; then
  rm -rf "$out_dir/mapper_fix_existing" "$work/fix_existing"
  mkdir -p "$out_dir/mapper_fix_existing" "$work/fix_existing" "$work/reference_txt"
  if step mapper_fix_existing "$colmap_bin" mapper --database_path "$database" \
      --image_path "$data_dir/images" --input_path "$data_dir/reference" \
      --output_path "$work/fix_existing" --Mapper.fix_existing_images 1 \
      "${mapper_options[@]}"; then
    "$colmap_bin" model_converter --input_path "$data_dir/reference" \
      --output_path "$work/reference_txt" --output_type TXT >> "$log" 2>&1
    camera_centres "$work/reference_txt/images.txt" > "$work/reference_centres.txt"
    step mapper_fix_existing_realign "$colmap_bin" model_aligner \
      --input_path "$work/fix_existing" --output_path "$out_dir/mapper_fix_existing" \
      --ref_images_path "$work/reference_centres.txt" --ref_is_gps 0 \
      --alignment_type custom --robust_alignment 1 --robust_alignment_max_error 0.1 \
      || { empty_model "$out_dir/mapper_fix_existing"; status=1; }
  else
    empty_model "$out_dir/mapper_fix_existing"
    status=1
  fi
fi

if [[ "$keep_work" == "0" ]]; then rm -rf "$work"; fi
echo "baseline_colmap.sh: models in $out_dir; timings in $timings" >&2
exit "$status"
