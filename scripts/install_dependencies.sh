#!/usr/bin/env bash
# Installs the Debian 12 packages anchorloc needs, only those that are missing.
# Usage: scripts/install_dependencies.sh
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git file  # file: cpack -G DEB
  colmap sqlite3 bc  # bc: scripts/build_reference.sh timings
  libceres-dev libeigen3-dev libboost-program-options-dev libsqlite3-dev
  libgoogle-glog-dev libgflags-dev libgtest-dev libpng-dev
  libnanoflann-dev libcairo2-dev libtorch-dev
  libvlfeat-dev libfreeimage-dev  # SIFT and pixels as colmap's CPU extraction has them
  libavformat-dev libavcodec-dev libswscale-dev libavutil-dev  # videos decoded in process
  clang-14 libclang-rt-14-dev  # sanitizer and libFuzzer builds (.ci/run, scripts/fuzz.sh)
  clang-format-14  # scripts/format.sh (checked by .ci/run)
  ffmpeg  # videos: localize_images.sh --video_path, the batch test encodes H.264
  slurm-wlm munge iproute2  # batch_localize.sh --slurm 1, its test's cluster (scripts/slurm_local.sh)
  libjs-three chromium  # inspection_report's 3D view, its test in headless Chromium
)

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "Installing: ${missing[*]}" >&2
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  sudo_cmd=(sudo)
fi
"${sudo_cmd[@]}" apt-get update
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
