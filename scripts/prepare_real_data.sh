#!/usr/bin/env bash
# Converts public real-image datasets with ground-truth poses into benchmark
# data folders, one per sequence: DATA_DIR/<seq>/.
#
# Sources (git mirrors on this machine, read with `git --git-dir=... cat-file`,
# no work tree needed):
#   * Strecha et al., "On Benchmarking Camera Calibration and Multi-View Stereo
#     for High Resolution Imagery", CVPR 2008, as redistributed by the GitHub
#     repository openMVG/SfM_quality_evaluation (default git dir
#     /work/.mirror/openMVG+SfM_quality_evaluation/repo), folder
#     Benchmarking_Camera_Calibration_2008/<seq>/: images/*.jpg (baseline
#     JPEG, 3072x2048) and gt_dense_cameras/<name>.jpg.camera.
#     Sequences: fountain-P11, Herz-Jesus-P25, entry-P10, Herz-Jesus-P8,
#     castle-P30, castle-P19.
#   * KITTI odometry excerpts from the GitHub repository
#     niconielsen32/ComputerVision (default git dir
#     /work/.mirror/niconielsen32+ComputerVision/repo), folder
#     VisualOdometry/<seq>/: image_l/*.png (rectified left grey camera,
#     1241x376), calib.txt (first line: P0, the 3x4 projection matrix of the
#     left camera, row-major), poses.txt (one row-major 3x4 [R|t] a line, in
#     image name order, the world_from_cam pose of the left camera, metres).
#     Sequences: KITTI_sequence_1, KITTI_sequence_2.
#   * Middlebury multi-view stereo (Seitz et al., "A Comparison and
#     Evaluation of Multi-View Stereo Reconstruction Algorithms", CVPR 2006),
#     objects on a turntable-like gantry, 640x480 PNG, <prefix>_par.txt:
#     a count, then "name k11..k33 r11..r33 t1 t2 t3" a line, the projection
#     K [R | t] (R, t: cam_from_world, metres). templeRing (47 views of a
#     plaster temple on a ring) from the GitHub repository
#     sreeharipremkumar/Structure-From-Motion, folder templeRing/ (default
#     git dir /work/.mirror/sreeharipremkumar+Structure-From-Motion/repo),
#     whose images are turned a quarter counter-clockwise to 480x640 (pixel
#     for pixel the 640x480 originals that ma-mehralian/EKFPnP_matlab_toolbox
#     holds for views 13 to 31: portrait pixel (x, y) is original pixel
#     (639 - y, x)); the calibration is turned with them (below);
#     dino-ring48, the first 48 views of the full untextured dino set (one
#     ring, 7.7 degrees apart; the par file lists all 363) from the GitHub
#     repository ma-mehralian/EKFPnP_matlab_toolbox, folder data/dino/
#     (default git dir /work/.mirror/ma-mehralian+EKFPnP_matlab_toolbox/repo).
#     Sequences: templeRing, dino-ring48.
#
# Conventions of the sources (checked with stock colmap 3.8: SIFT features,
# exhaustive matching, `colmap point_triangulator` at these poses and
# intrinsics; fountain-P11: 14878 points, mean reprojection error 0.47 px,
# mean track length 4.7; KITTI_sequence_2: 11115 points, 0.63 px, 6.7):
#   * Strecha .camera file: 3 lines K, 1 line radial distortion (all zero),
#     3 lines R, 1 line t, 1 line "width height". R is the world_from_cam
#     rotation (its columns are the camera axes in world coordinates) and t
#     the camera centre in world coordinates (metres): x_cam = R^T (X - t),
#     i.e. the projection is K [R^T | -R^T t]. (Read the other way round,
#     x_cam = R (X - t), fountain-P11 triangulates 322 points at 1.9 px.)
#   * Middlebury par file: R and t map world to camera coordinates
#     (x_cam = R X + t), so the world_from_cam rotation is R^T and the camera
#     centre -R^T t. Images turned a quarter counter-clockwise from width W:
#     a point at (u, v) of the original (COLMAP's pixel convention) is at
#     (v, W - u), so the turned camera has fx' = fy, fy' = fx, cx' = cy,
#     cy' = W - cx and axes (y, -x, z) of the original's; the centre stays.
#   * KITTI poses.txt: [R|t] maps camera to world coordinates, so R is the
#     world_from_cam rotation and t the camera centre (metres), as for Strecha;
#     the camera moves along its own +z (forward).
#   * Pixel coordinates: COLMAP puts the centre of the top-left pixel at
#     (0.5, 0.5); both sources are taken to put it at (0, 0) (the usual
#     convention of C/OpenCV-style calibrations), so the principal point is
#     shifted by +0.5 px in x and y (PIXEL_OFFSET below). The data cannot
#     settle this half pixel: refining the principal point at the fixed
#     fountain-P11 poses gives offsets of +0.2..+0.4 px in x and -0.1..+0.1 px
#     in y, and the mean reprojection error differs by under 0.001 px between
#     offsets 0 and 0.5; the KITTI poses (GPS/INS) are too coarse for it.
#
# Output, DATA_DIR/<seq>/:
#   images/            the source images, original file names
#   camera.txt         "PINHOLE WIDTH HEIGHT fx fy cx cy" (COLMAP model syntax)
#   ground_truth.txt   "name tx ty tz qx qy qz qw" a line (TUM-like): t the
#                      camera centre in world coordinates in MILLIMETRES, q the
#                      unit quaternion of the world_from_cam rotation (qw >= 0)
#   cameras.txt, images.txt, points3D.txt
#                      a COLMAP text model of the ground truth (mm) without
#                      points, for `colmap point_triangulator --input_path`:
#                      camera 1, IMAGE_ID 1..N in name order (the order in
#                      which `colmap feature_extractor` numbers them),
#                      cam_from_world quaternion and translation.
#   benchmark.txt      "reference_step = K", the reference split of
#                      scripts/benchmark_real.sh (5 for KITTI, 3 for Strecha
#                      and Middlebury)
# Each sequence is written into DATA_DIR/.tmp.<seq>.<pid> and renamed into
# place when complete; a sequence already present is skipped unless
# --overwrite 1.
#
# Usage: scripts/prepare_real_data.sh --output_path DATA_DIR [SEQ ...]
#          [--overwrite 0|1] [--strecha_git_dir DIR] [--kitti_git_dir DIR]
#          [--temple_git_dir DIR] [--dino_git_dir DIR]
# (default sequences: fountain-P11 Herz-Jesus-P25 entry-P10 Herz-Jesus-P8
#  KITTI_sequence_2; castle-P30, castle-P19, KITTI_sequence_1, templeRing and
#  dino-ring48 are kept aside for an independent check and are produced only
#  when named.)
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
die() { echo "prepare_real_data.sh: $*" >&2; exit 1; }

output_path=""
overwrite=0
strecha_git_dir=/work/.mirror/openMVG+SfM_quality_evaluation/repo
kitti_git_dir=/work/.mirror/niconielsen32+ComputerVision/repo
temple_git_dir=/work/.mirror/sreeharipremkumar+Structure-From-Motion/repo
dino_git_dir=/work/.mirror/ma-mehralian+EKFPnP_matlab_toolbox/repo
sequences=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --output_path) output_path="$2"; shift 2 ;;
    --overwrite) overwrite="$2"; shift 2 ;;
    --strecha_git_dir) strecha_git_dir="$2"; shift 2 ;;
    --kitti_git_dir) kitti_git_dir="$2"; shift 2 ;;
    --temple_git_dir) temple_git_dir="$2"; shift 2 ;;
    --dino_git_dir) dino_git_dir="$2"; shift 2 ;;
    -*) echo "prepare_real_data.sh: unknown option $1 (see -h)" >&2; exit 2 ;;
    *) sequences+=("$1"); shift ;;
  esac
done
[[ -n "$output_path" ]] || { echo "prepare_real_data.sh: --output_path DATA_DIR is required (see -h)" >&2; exit 2; }
[[ "$overwrite" == 0 || "$overwrite" == 1 ]] || { echo "prepare_real_data.sh: --overwrite takes 0 or 1" >&2; exit 2; }
if [[ ${#sequences[@]} -eq 0 ]]; then
  sequences=(fountain-P11 Herz-Jesus-P25 entry-P10 Herz-Jesus-P8 KITTI_sequence_2)
fi

STRECHA_ROOT=Benchmarking_Camera_Calibration_2008
KITTI_ROOT=VisualOdometry
# COLMAP principal point = source principal point + PIXEL_OFFSET (both
# sources: centre of the top-left pixel at (0,0); COLMAP: at (0.5,0.5)).
PIXEL_OFFSET=0.5

# ---------------------------------------------------------------- helpers

# Checks that $1 is a git dir holding the tree $2 at HEAD.
require_tree() {
  local git_dir="$1" tree="$2" option="$3"
  [[ -d "$git_dir" ]] || die "git dir $git_dir does not exist (set $option)"
  git --git-dir="$git_dir" rev-parse --verify -q HEAD > /dev/null \
    || die "$git_dir is not a git dir with a HEAD commit (set $option)"
  [[ "$(git --git-dir="$git_dir" cat-file -t "HEAD:$tree" 2> /dev/null)" == tree ]] \
    || die "$git_dir has no folder $tree at HEAD"
}

# File names (no folder) in the tree $2 at HEAD of git dir $1 matching glob $3,
# sorted in the C locale (the order in which colmap reads them).
list_files() {
  local name
  git --git-dir="$1" ls-tree --name-only "HEAD:$2" | while read -r name; do
    # shellcheck disable=SC2254
    case "$name" in $3) echo "$name" ;; esac
  done | LC_ALL=C sort
}

# Prints the content of HEAD:$2 of git dir $1; fails if absent.
show_file() {
  git --git-dir="$1" cat-file blob "HEAD:$2" 2> /dev/null || die "$1 has no file $2 at HEAD"
}

# "width height" of a PNG file (IHDR), or fails.
png_size() {
  [[ "$(od -An -tx1 -N8 "$1" | tr -d ' \n')" == 89504e470d0a1a0a ]] || return 1
  od -An -tu1 -j16 -N8 "$1" | awk '{ print ($1*16777216 + $2*65536 + $3*256 + $4), ($5*16777216 + $6*65536 + $7*256 + $8) }'
}

# Copies the PNG images $3 (names, one a line) of tree $2 of git dir $1 into
# $4/images and prints their "width height"; fails (naming sequence $5) on a
# file that is not a PNG image or a size other than the first image's.
copy_png_images() {
  local git_dir="$1" tree="$2" names="$3" out="$4" seq="$5" name size first_size=""
  mkdir -p "$out/images"
  while read -r name; do
    show_file "$git_dir" "$tree/$name" > "$out/images/$name"
    size=$(png_size "$out/images/$name") || die "$tree/$name is not a PNG image (a Git LFS pointer?)"
    [[ -z "$first_size" || "$size" == "$first_size" ]] || die "$seq: $name is $size pixels, the first image $first_size"
    first_size="$size"
  done <<< "$names"
  echo "$first_size"
}

# "width height" of a JPEG file (walks the segments to the first SOFn
# marker), or fails.
jpeg_size() {
  local offset=2 b0 marker l1 l2 h1 h2 w1 w2
  [[ "$(od -An -tx1 -N2 "$1" | tr -d ' \n')" == ffd8 ]] || return 1
  while true; do
    read -r b0 marker l1 l2 < <(od -An -tu1 -j "$offset" -N4 "$1") || return 1
    [[ "$b0" == 255 && -n "$l2" ]] || return 1
    if (( marker >= 192 && marker <= 207 && marker != 196 && marker != 200 && marker != 204 )); then
      read -r _ h1 h2 w1 w2 < <(od -An -tu1 -j $((offset + 4)) -N5 "$1") || return 1
      echo "$((w1 * 256 + w2)) $((h1 * 256 + h2))"
      return 0
    fi
    offset=$((offset + 2 + l1 * 256 + l2))
  done
}

# Writes camera.txt, cameras.txt, ground_truth.txt, images.txt and
# points3D.txt into $1 from
#   $2: "width height fx fy cx cy" (principal point in COLMAP's convention)
#   $3: a file of "name r11 r12 r13 r21 r22 r23 r31 r32 r33 cx cy cz" lines in
#       name order: R the world_from_cam rotation, c the camera centre, metres
#   $4: a provenance note for the header of ground_truth.txt
write_model() {
  local dir="$1" camera="$2" poses="$3" source_note="$4"
  local width height fx fy cx cy
  read -r width height fx fy cx cy <<< "$camera"
  echo "PINHOLE $width $height $fx $fy $cx $cy" > "$dir/camera.txt"
  {
    echo "# Camera list with one line of data per camera:"
    echo "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]"
    echo "1 PINHOLE $width $height $fx $fy $cx $cy"
  } > "$dir/cameras.txt"
  : > "$dir/points3D.txt"
  awk -v dir="$dir" -v note="$source_note" '
    function fail(message) { print "prepare_real_data.sh: " FILENAME ":" FNR ": " message > "/dev/stderr"; failed = 1; exit 1 }
    function abs(x) { return x < 0 ? -x : x }
    # Unit quaternion (q[0] = w >= 0) of the rotation matrix m[1..3,1..3]
    # (Shepperd: the branch on the largest diagonal term is the stable one).
    function rotation_to_quaternion(m, q,    s, n, i) {
      if (m[1,1] + m[2,2] + m[3,3] > 0) {
        s = 2 * sqrt(1 + m[1,1] + m[2,2] + m[3,3])
        q[0] = s / 4; q[1] = (m[3,2] - m[2,3]) / s; q[2] = (m[1,3] - m[3,1]) / s; q[3] = (m[2,1] - m[1,2]) / s
      } else if (m[1,1] > m[2,2] && m[1,1] > m[3,3]) {
        s = 2 * sqrt(1 + m[1,1] - m[2,2] - m[3,3])
        q[0] = (m[3,2] - m[2,3]) / s; q[1] = s / 4; q[2] = (m[1,2] + m[2,1]) / s; q[3] = (m[1,3] + m[3,1]) / s
      } else if (m[2,2] > m[3,3]) {
        s = 2 * sqrt(1 + m[2,2] - m[1,1] - m[3,3])
        q[0] = (m[1,3] - m[3,1]) / s; q[1] = (m[1,2] + m[2,1]) / s; q[2] = s / 4; q[3] = (m[2,3] + m[3,2]) / s
      } else {
        s = 2 * sqrt(1 + m[3,3] - m[1,1] - m[2,2])
        q[0] = (m[2,1] - m[1,2]) / s; q[1] = (m[1,3] + m[3,1]) / s; q[2] = (m[2,3] + m[3,2]) / s; q[3] = s / 4
      }
      # One sign for all four terms: q and -q are the same rotation.
      n = (q[0] < 0 ? -1 : 1) * sqrt(q[0]^2 + q[1]^2 + q[2]^2 + q[3]^2)
      for (i = 0; i < 4; i++) q[i] /= n
    }
    # Rotation matrix m of the unit quaternion q (w = q[0]).
    function quaternion_to_rotation(q, m,    w, x, y, z) {
      w = q[0]; x = q[1]; y = q[2]; z = q[3]
      m[1,1] = 1 - 2*(y*y + z*z); m[1,2] = 2*(x*y - w*z);     m[1,3] = 2*(x*z + w*y)
      m[2,1] = 2*(x*y + w*z);     m[2,2] = 1 - 2*(x*x + z*z); m[2,3] = 2*(y*z - w*x)
      m[3,1] = 2*(x*z - w*y);     m[3,2] = 2*(y*z + w*x);     m[3,3] = 1 - 2*(x*x + y*y)
    }
    BEGIN {
      gt = dir "/ground_truth.txt"; model = dir "/images.txt"
      print "# name tx ty tz qx qy qz qw: camera centre in world coordinates (mm), unit quaternion of the world_from_cam rotation; " note > gt
      print "# Image list with two lines of data per image:" > model
      print "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME" > model
      print "#   POINTS2D[] as (X, Y, POINT3D_ID)" > model
      print "# Ground truth (cam_from_world, mm), no points." > model
    }
    {
      if (NF != 13) fail("expected 13 fields, got " NF)
      name = $1
      for (r = 1; r <= 3; r++) for (c = 1; c <= 3; c++) R[r,c] = $(1 + 3*(r-1) + c)
      # The rotation must be one (6 digits in the sources): R R^T = I, det 1.
      for (r = 1; r <= 3; r++) for (c = 1; c <= 3; c++) {
        d = R[r,1]*R[c,1] + R[r,2]*R[c,2] + R[r,3]*R[c,3] - (r == c)
        if (abs(d) > 1e-4) fail("the rotation of " name " is not orthonormal (R R^T - I = " d ")")
      }
      det = R[1,1]*(R[2,2]*R[3,3] - R[2,3]*R[3,2]) - R[1,2]*(R[2,1]*R[3,3] - R[2,3]*R[3,1]) + R[1,3]*(R[2,1]*R[3,2] - R[2,2]*R[3,1])
      if (abs(det - 1) > 1e-4) fail("the rotation of " name " has determinant " det)
      for (i = 1; i <= 3; i++) C[i] = 1000 * $(10 + i)  # metres -> mm
      rotation_to_quaternion(R, q)
      printf "%s %.6f %.6f %.6f %.12f %.12f %.12f %.12f\n", name, C[1], C[2], C[3], q[1], q[2], q[3], q[0] > gt
      # cam_from_world = inverse: q conjugate, t = -R^T C (R of the unit q).
      quaternion_to_rotation(q, U)
      for (r = 1; r <= 3; r++) for (c = 1; c <= 3; c++) {
        if (abs(U[r,c] - R[r,c]) > 1e-3) fail("the quaternion of " name " does not give back its rotation (element " r "," c ": " U[r,c] " against " R[r,c] ")")
      }
      for (i = 1; i <= 3; i++) t[i] = -(U[1,i]*C[1] + U[2,i]*C[2] + U[3,i]*C[3])
      printf "%d %.12f %.12f %.12f %.12f %.6f %.6f %.6f 1 %s\n\n", NR, q[0], -q[1], -q[2], -q[3], t[1], t[2], t[3], name > model
    }
    END { if (!failed && NR == 0) { print "prepare_real_data.sh: no poses" > "/dev/stderr"; exit 1 } }
  ' "$poses"
}

# ---------------------------------------------------------------- Strecha

# Writes Strecha sequence $1 into folder $2.
prepare_strecha() {
  local seq="$1" out="$2" git_dir="$strecha_git_dir"
  local images_tree="$STRECHA_ROOT/$seq/images" cameras_tree="$STRECHA_ROOT/$seq/gt_dense_cameras"
  require_tree "$git_dir" "$images_tree" --strecha_git_dir
  require_tree "$git_dir" "$cameras_tree" --strecha_git_dir
  local names camera_files
  names=$(list_files "$git_dir" "$images_tree" '*.jpg')
  camera_files=$(list_files "$git_dir" "$cameras_tree" '*.jpg.camera')
  [[ -n "$names" ]] || die "$git_dir: no *.jpg in $images_tree"
  [[ "$names" == "$(sed 's/\.camera$//' <<< "$camera_files")" ]] \
    || die "$git_dir: the images of $images_tree and the cameras of $cameras_tree differ"

  mkdir -p "$out/images"
  local name camera="" this_camera size poses="$out/poses.tmp"
  : > "$poses"
  while read -r name; do
    show_file "$git_dir" "$images_tree/$name" > "$out/images/$name"
    size=$(jpeg_size "$out/images/$name") || die "$images_tree/$name is not a JPEG image (a Git LFS pointer?)"
    # .camera: K (3 lines), distortion (1), R (3), t (1), "w h" (1).
    show_file "$git_dir" "$cameras_tree/$name.camera" | awk -v name="$name" -v pixel_offset="$PIXEL_OFFSET" \
        -v camera_out="$out/camera.tmp" -v pose_out="$poses" '
      function fail(message) { print "prepare_real_data.sh: " name ".camera: " message > "/dev/stderr"; exit 1 }
      NF > 0 { ++n; for (i = 1; i <= NF; i++) row[n, i] = $i; width[n] = NF }
      END {
        if (n != 9) fail("expected 9 lines, got " n)
        for (r = 1; r <= 3; r++) if (width[r] != 3 || width[4 + r] != 3) fail("K and R need 3 numbers a line")
        if (width[8] != 3 || width[9] != 2) fail("t needs 3 numbers, the image size 2")
        if (row[1,2] != 0 || row[2,1] != 0 || row[3,1] != 0 || row[3,2] != 0 || row[3,3] != 1) fail("K has skew or is not normalized")
        for (i = 1; i <= width[4]; i++) if (row[4, i] != 0) fail("non-zero distortion")
        printf "%d %d %.10g %.10g %.10g %.10g\n", row[9,1], row[9,2], row[1,1], row[2,2],
               row[1,3] + pixel_offset, row[2,3] + pixel_offset > camera_out
        line = name
        for (r = 1; r <= 3; r++) for (c = 1; c <= 3; c++) line = line " " row[4 + r, c]
        print line, row[8,1], row[8,2], row[8,3] >> pose_out
      }' || die "cannot read $cameras_tree/$name.camera"
    this_camera=$(cat "$out/camera.tmp")
    [[ -z "$camera" || "$this_camera" == "$camera" ]] || die "$seq: $name has other intrinsics ($this_camera) than the first image ($camera)"
    camera="$this_camera"
    [[ "$size" == "$(cut -d' ' -f1-2 <<< "$camera")" ]] || die "$seq: $name is $size pixels, its .camera says $(cut -d' ' -f1-2 <<< "$camera")"
  done <<< "$names"
  rm "$out/camera.tmp"
  write_model "$out" "$camera" "$poses" \
    "source: Strecha et al. CVPR 2008 via github openMVG/SfM_quality_evaluation@$(git --git-dir="$git_dir" rev-parse --short HEAD) $STRECHA_ROOT/$seq"
  rm "$poses"
}

# ---------------------------------------------------------------- KITTI

# Writes KITTI sequence $1 into folder $2.
prepare_kitti() {
  local seq="$1" out="$2" git_dir="$kitti_git_dir"
  local tree="$KITTI_ROOT/$seq"
  require_tree "$git_dir" "$tree/image_l" --kitti_git_dir
  local names num_images num_poses
  names=$(list_files "$git_dir" "$tree/image_l" '*.png')
  [[ -n "$names" ]] || die "$git_dir: no *.png in $tree/image_l"
  num_images=$(wc -l <<< "$names")
  show_file "$git_dir" "$tree/poses.txt" > "$out.poses.txt"
  show_file "$git_dir" "$tree/calib.txt" > "$out.calib.txt"
  num_poses=$(awk 'NF > 0' "$out.poses.txt" | wc -l)
  [[ "$num_poses" == "$num_images" ]] || die "$tree: $num_images images but $num_poses poses"

  local first_size
  first_size=$(copy_png_images "$git_dir" "$tree/image_l" "$names" "$out" "$seq") || exit 1

  # P0 = K [I | 0] for the rectified left camera: fx 0 cx 0 / 0 fy cy 0 / 0 0 1 0.
  local camera
  camera=$(awk -v size="$first_size" -v pixel_offset="$PIXEL_OFFSET" '
    function fail(message) { print "prepare_real_data.sh: calib.txt: " message > "/dev/stderr"; exit 1 }
    NR == 1 {
      if ($1 == "P0:") { for (i = 1; i < NF; i++) $i = $(i + 1); NF-- }
      if (NF != 12) fail("P0 needs 12 numbers, got " NF)
      if ($2 != 0 || $4 != 0 || $5 != 0 || $8 != 0 || $9 != 0 || $10 != 0 || $11 != 1 || $12 != 0)
        fail("P0 is not K [I | 0] with K without skew")
      printf "%s %.10g %.10g %.10g %.10g\n", size, $1, $6, $3 + pixel_offset, $7 + pixel_offset
    }' "$out.calib.txt") || die "cannot read $tree/calib.txt"
  [[ -n "$camera" ]] || die "$tree/calib.txt is empty"

  # Pose line i (world_from_cam [R|t]) belongs to image i in name order.
  paste -d' ' <(echo "$names") <(awk 'NF > 0' "$out.poses.txt") | awk '
    NF != 13 { print "prepare_real_data.sh: poses.txt line " NR ": expected 12 numbers" > "/dev/stderr"; exit 1 }
    { print $1, $2, $3, $4, $6, $7, $8, $10, $11, $12, $5, $9, $13 }' > "$out/poses.tmp" \
    || die "cannot read $tree/poses.txt"
  rm "$out.poses.txt" "$out.calib.txt"
  write_model "$out" "$camera" "$out/poses.tmp" \
    "source: KITTI odometry excerpt via github niconielsen32/ComputerVision@$(git --git-dir="$git_dir" rev-parse --short HEAD) $tree"
  rm "$out/poses.tmp"
}

# ---------------------------------------------------------------- Middlebury

# Writes Middlebury sequence $1 into folder $2: the images of tree $4 of git
# dir $3 named by glob $5, posed by the par file $6 in that tree ($7: the
# option naming the git dir); $8 is 1 if the images are the originals turned
# a quarter counter-clockwise.
prepare_middlebury() {
  local seq="$1" out="$2" git_dir="$3" tree="$4" glob="$5" par="$6" option="$7" turned="$8"
  require_tree "$git_dir" "$tree" "$option"
  local names
  names=$(list_files "$git_dir" "$tree" "$glob")
  [[ -n "$names" ]] || die "$git_dir: no $glob in $tree"
  show_file "$git_dir" "$tree/$par" > "$out.par.txt"
  local first_size
  first_size=$(copy_png_images "$git_dir" "$tree" "$names" "$out" "$seq") || exit 1
  # The par lines of the images present, in name order: the pose line
  # (world_from_cam R^T, centre -R^T t) and one intrinsics line for all.
  awk -v names="$names" -v size="$first_size" -v pixel_offset="$PIXEL_OFFSET" -v turned="$turned" \
      -v camera_out="$out/camera.tmp" -v pose_out="$out/poses.tmp" -v file="$tree/$par" '
    function fail(message) { print "prepare_real_data.sh: " file ":" FNR ": " message > "/dev/stderr"; failed = 1; exit 1 }
    BEGIN { n = split(names, list, "\n"); for (i = 1; i <= n; i++) wanted[list[i]] = i }
    FNR == 1 { if (NF != 1 || $1 !~ /^[0-9]+$/) fail("expected the number of views"); declared = $1; next }
    NF == 0 { next }
    {
      if (NF != 22) fail("expected a name and 21 numbers, got " NF " fields")
      ++num_lines
      if (!($1 in wanted)) next
      if ($1 in seen) fail($1 " is listed twice")
      seen[$1] = 1
      if ($3 != 0 || $5 != 0 || $8 != 0 || $9 != 0 || $10 != 1) fail("K of " $1 " has skew or is not normalized")
      fx = $2; fy = $6; cx = $4 + pixel_offset; cy = $7 + pixel_offset
      # R (cam_from_world), row-major from field 11; t from field 20.
      for (r = 1; r <= 3; r++) { t[r] = $(19 + r); for (c = 1; c <= 3; c++) R[r,c] = $(11 + 3 * (r - 1) + c - 1) }
      for (r = 1; r <= 3; r++) { centre[r] = 0; for (c = 1; c <= 3; c++) centre[r] -= R[c,r] * t[c] }
      if (turned) {
        split(size, wh, " ")  # the turned size: the original width is its height
        swap = fx; fx = fy; fy = swap; swap = cx; cx = cy; cy = wh[2] - swap
        for (c = 1; c <= 3; c++) { swap = R[1,c]; R[1,c] = R[2,c]; R[2,c] = -swap }
      }
      camera = sprintf("%s %.10g %.10g %.10g %.10g", size, fx, fy, cx, cy)
      if (first_camera == "") first_camera = camera
      else if (camera != first_camera) fail($1 " has other intrinsics (" camera ") than the first image (" first_camera ")")
      line = $1
      for (r = 1; r <= 3; r++) for (c = 1; c <= 3; c++) line = line " " R[c,r]
      for (r = 1; r <= 3; r++) line = line " " sprintf("%.12g", centre[r])
      pose[wanted[$1]] = line
    }
    END {
      if (failed) exit 1
      if (num_lines != declared) { print "prepare_real_data.sh: " file ": declares " declared " views, lists " num_lines > "/dev/stderr"; exit 1 }
      for (i = 1; i <= n; i++) {
        if (!(list[i] in seen)) { print "prepare_real_data.sh: " file ": no camera for " list[i] > "/dev/stderr"; exit 1 }
        print pose[i] > pose_out
      }
      print first_camera > camera_out
    }' "$out.par.txt" || die "cannot read $tree/$par"
  rm "$out.par.txt"
  write_model "$out" "$(cat "$out/camera.tmp")" "$out/poses.tmp" \
    "source: Middlebury multi-view stereo (Seitz et al. CVPR 2006) via github $(basename "$(dirname "$git_dir")" | tr + /)@$(git --git-dir="$git_dir" rev-parse --short HEAD) $tree"
  rm "$out/camera.tmp" "$out/poses.tmp"
}

# ---------------------------------------------------------------- main

mkdir -p "$output_path" || die "cannot create $output_path"
output_path="$(cd "$output_path" && pwd)"
tmp=""
old=""
cleanup() { if [[ -n "$tmp" ]]; then rm -rf "$tmp" "$tmp".*; fi; if [[ -n "$old" && -e "$old" && ! -e "$final" ]]; then mv "$old" "$final"; fi; }
trap cleanup EXIT

for seq in "${sequences[@]}"; do
  case "$seq" in
    fountain-P11|Herz-Jesus-P25|entry-P10|Herz-Jesus-P8|castle-P30|castle-P19) kind=strecha ;;
    KITTI_sequence_1|KITTI_sequence_2) kind=kitti ;;
    templeRing|dino-ring48) kind=middlebury ;;
    *) die "unknown sequence $seq (known: fountain-P11 Herz-Jesus-P25 entry-P10 Herz-Jesus-P8 castle-P30 castle-P19 KITTI_sequence_1 KITTI_sequence_2 templeRing dino-ring48)" ;;
  esac
  final="$output_path/$seq"
  if [[ -e "$final" && "$overwrite" == 0 ]]; then
    echo "prepare_real_data.sh: $seq: $final exists, skipped (--overwrite 1 to redo)" >&2
    continue
  fi
  tmp="$output_path/.tmp.$seq.$$"
  rm -rf "$tmp"
  mkdir -p "$tmp"
  case "$seq" in
    templeRing) prepare_middlebury "$seq" "$tmp" "$temple_git_dir" templeRing 'templeR[0-9]*.png' templeR_par.txt --temple_git_dir 1 ;;
    dino-ring48) prepare_middlebury "$seq" "$tmp" "$dino_git_dir" data/dino 'dino00[0-4][0-9].png' dino_par.txt --dino_git_dir 0 ;;
    *) "prepare_$kind" "$seq" "$tmp" ;;
  esac
  # scripts/benchmark_real.sh's split: every 5th KITTI frame (about 5 m
  # apart), every 3rd Strecha image (wide baselines) is a reference image.
  if [[ "$kind" == kitti ]]; then step=5; else step=3; fi
  echo "reference_step = $step" > "$tmp/benchmark.txt"
  if [[ -e "$final" ]]; then
    old="$output_path/.old.$seq.$$"
    mv "$final" "$old"
    mv "$tmp" "$final"
    rm -rf "$old"
  else
    mv "$tmp" "$final"
  fi
  tmp=""
  echo "prepare_real_data.sh: $seq: $(find "$final/images" -type f | wc -l) images, camera $(cat "$final/camera.txt") -> $final" >&2
done
