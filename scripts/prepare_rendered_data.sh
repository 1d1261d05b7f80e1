#!/usr/bin/env bash
# Renders image sequences whose ground truth is exact, as benchmark data
# folders (scripts/benchmark_real.sh's layout), one per seed:
# DATA_DIR/rendered-s<SEED>/.
#
# The public sequences' true poses are measured, and on the Strecha scenes
# they are off by about what every method's error against them is
# (docs/benchmark.md section 4, session 33), so there the truth decides the
# order of close methods. Here it cannot: synthesize_inspection renders the
# query pass of a chamber (textured metal, a probe moving round the ring
# without stops, turning as it goes) at known poses, a photo series of
# --num_frames frames over --sweep_deg degrees of the ring. The other passes
# are rendered with 3 frames and dropped.
#
# Output, DATA_DIR/rendered-s<SEED>/:
#   images/            the query pass's frames (000000.png, ...)
#   camera.txt         "SIMPLE_RADIAL WIDTH HEIGHT f cx cy k", the rendered
#                      camera (COLMAP model syntax)
#   ground_truth.txt   "name tx ty tz qx qy qz qw" a line: the camera centre
#                      (mm) and the world_from_cam quaternion (qw >= 0), from
#                      the render's ground_truth/images.txt
#   benchmark.txt      "reference_step = K" (--reference_step)
#   scene.txt          the render's parameters (synthesize_inspection
#                      --scene_path renders it again, byte for byte)
# Each sequence is written into DATA_DIR/.tmp.<seq>.<pid> and renamed into
# place when complete; a sequence already present is skipped unless
# --overwrite 1.
#
# Usage: scripts/prepare_rendered_data.sh --output_path DATA_DIR
#          [--seeds 1,2,3,4,5] [--num_frames 30] [--sweep_deg 60]
#          [--width 1024] [--height 768] [--texture_contrast 0.4]
#          [--reference_step 3] [--overwrite 0|1] [--build_dir DIR]
# (the defaults: five sequences of 30 frames about 4.5 mm apart, 2,400 SIFT
# features a frame; --build_dir build.)
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
fail_usage() { echo "prepare_rendered_data.sh: $*" >&2; exit 2; }

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
output_path=""
seeds=1,2,3,4,5
num_frames=30
sweep_deg=60
width=1024
height=768
texture_contrast=0.4
reference_step=3
overwrite=0
build_dir="$root/build"
while [[ $# -gt 0 ]]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --output_path|--seeds|--num_frames|--sweep_deg|--width|--height|--texture_contrast|--reference_step|--overwrite|--build_dir)
      [[ $# -ge 2 ]] || fail_usage "$1 needs a value"
      declare "${1#--}=$2"; shift 2 ;;
    *) fail_usage "unknown argument $1 (see -h)" ;;
  esac
done
[[ -n "$output_path" ]] || fail_usage "--output_path DATA_DIR is required (see -h)"
[[ "$seeds" =~ ^[0-9]+(,[0-9]+)*$ ]] || fail_usage "--seeds takes a comma-separated list of non-negative integers, got '$seeds'"
for name in num_frames width height reference_step; do
  [[ "${!name}" =~ ^[1-9][0-9]*$ ]] || fail_usage "--$name takes a positive integer, got '${!name}'"
done
[[ "$overwrite" == 0 || "$overwrite" == 1 ]] || fail_usage "--overwrite takes 0 or 1"
(( num_frames > reference_step )) || fail_usage "--num_frames $num_frames leaves no query frame with --reference_step $reference_step"
synthesize="$build_dir/commands/synthesize_inspection"
[[ -x "$synthesize" ]] || { echo "prepare_rendered_data.sh: $synthesize is missing (scripts/build.sh, or set --build_dir)" >&2; exit 1; }

mkdir -p "$output_path"
for seed in ${seeds//,/ }; do
  seq="rendered-s$seed"
  final="$output_path/$seq"
  if [[ -e "$final" && "$overwrite" == 0 ]]; then
    echo "prepare_rendered_data.sh: $final exists, skipped (--overwrite 1 replaces it)" >&2
    continue
  fi
  tmp="$output_path/.tmp.$seq.$$"
  rm -rf "$tmp"
  mkdir -p "$tmp"
  trap 'rm -rf "$tmp"' EXIT
  # The query pass only matters: the reference passes get 3 frames. The
  # frame rate keeps the pass's length (its default: 80 frames at 15 Hz).
  # synthesize_inspection checks the values (a bad one exits non-zero).
  "$synthesize" --output_path "$tmp/render" --preset test --seed "$seed" \
    --Camera.width "$width" --Camera.height "$height" \
    --Combustor.texture_contrast "$texture_contrast" \
    --Query.num_frames "$num_frames" \
    --Query.frame_rate_hz "$(awk -v n="$num_frames" 'BEGIN { printf "%.9g", n * 15 / 80 }')" \
    --Query.sweep_deg "$sweep_deg" --Query.out_and_back 0 --Query.num_pauses 0 \
    --Db1.num_frames 3 --Db1.num_pauses 0 --Db2.num_frames 3 --Db2.num_pauses 0 \
    > "$tmp/render.log" 2>&1 || { cat "$tmp/render.log" >&2; exit 1; }
  rm -f "$tmp/render.log"
  mkdir -p "$tmp/images"
  cp "$tmp"/render/images/query/*.png "$tmp/images/"
  # COLMAP text model -> camera.txt and ground_truth.txt. images.txt: a line
  # "IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME" (cam_from_world), then
  # a line of points2D (empty here).
  awk -v dir="$tmp" -v seed="$seed" '
    FNR == 1 { file++ }
    /^#/ || NF == 0 { next }
    file == 1 { camera[$1] = $0; next }
    file == 2 && NF >= 10 && $10 ~ /^query\// {
      w = $2; x = $3; y = $4; z = $5; t1 = $6; t2 = $7; t3 = $8
      # Rotation matrix of the cam_from_world quaternion; centre -R^T t.
      r11 = 1 - 2*(y*y + z*z); r12 = 2*(x*y - w*z);     r13 = 2*(x*z + w*y)
      r21 = 2*(x*y + w*z);     r22 = 1 - 2*(x*x + z*z); r23 = 2*(y*z - w*x)
      r31 = 2*(x*z - w*y);     r32 = 2*(y*z + w*x);     r33 = 1 - 2*(x*x + y*y)
      c1 = -(r11*t1 + r21*t2 + r31*t3)
      c2 = -(r12*t1 + r22*t2 + r32*t3)
      c3 = -(r13*t1 + r23*t2 + r33*t3)
      # world_from_cam is the conjugate; the sign that makes qw >= 0.
      s = w < 0 ? -1 : 1
      name = substr($10, 7)
      line[name] = sprintf("%s %.9f %.9f %.9f %.12f %.12f %.12f %.12f", name, c1, c2, c3,
                           -s*x, -s*y, -s*z, s*w)
      if (query_camera == "") query_camera = $9
      names[++n] = name
    }
    END {
      if (n == 0 || !(query_camera in camera)) { print "prepare_rendered_data.sh: no query pass in the render" > "/dev/stderr"; exit 1 }
      split(camera[query_camera], c, " ")
      out = c[2]; for (i = 3; i <= length(c); i++) out = out " " c[i]
      print out > (dir "/camera.txt")
      print "# name tx ty tz qx qy qz qw: camera centre (mm), unit quaternion of the world_from_cam rotation; source: synthesize_inspection --seed " seed " (scene.txt), the exact rendered poses" > (dir "/ground_truth.txt")
      # Name order is time order (zero-padded frame numbers).
      for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (names[j] < names[i]) { t = names[i]; names[i] = names[j]; names[j] = t }
      for (i = 1; i <= n; i++) print line[names[i]] > (dir "/ground_truth.txt")
    }' "$tmp/render/ground_truth/cameras.txt" "$tmp/render/ground_truth/images.txt"
  num_images=$(find "$tmp/images" -name '*.png' | wc -l)
  num_poses=$(grep -vc '^#' "$tmp/ground_truth.txt")
  [[ "$num_images" == "$num_frames" && "$num_poses" == "$num_frames" ]] \
    || { echo "prepare_rendered_data.sh: $seq: $num_images images and $num_poses poses, expected $num_frames" >&2; exit 1; }
  echo "reference_step = $reference_step" > "$tmp/benchmark.txt"
  mv "$tmp/render/scene.txt" "$tmp/scene.txt"
  rm -rf "$tmp/render"
  rm -rf "$final"
  mv "$tmp" "$final"
  trap - EXIT
  echo "prepare_rendered_data.sh: $final: $num_frames frames ($(cat "$final/camera.txt"))" >&2
done
